// The emulator's input: the light on every pixel as a function of time.
//
//   I_k(t) = B_k + Σ_j m_j(t) · F_j(x_k − c_j(t))        [lux at the sensor plane]
//
// B_k is the static background irradiance of pixel k, m_j ∈ [0, 1] the modulation of
// transmitter j (on-off keying with optional finite rise/fall), c_j(t) its centre on the array and
// F_j its footprint (PSF-blurred emitter as seen by the pixels), zero outside a bounding radius.
// Pixel (x, y) has its centre at coordinates (x, y) and covers [x − ½, x + ½] × [y − ½, y + ½];
// x grows to the right, y downwards (the Event convention).
//
// The source also lists the instants where m_j (or a footprint) changes non-smoothly: the
// emulator makes them boundaries of its time steps, so edges are resolved exactly. Between two
// consecutive instants everything must be continuous (motion always is); at an instant the source
// may jump, and `transmitter()` then reports the value on the requested side.
//
// The emulator samples each transmitter at step boundaries (finer than `max_motion_px` of motion)
// and treats each pixel's irradiance as linear in time between two samples; see docs/emulator.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "evlink/core/event.hpp"

namespace evlink::sim::emulator {

/// Elliptical Gaussian spot, tapered to exactly zero at `cutoff_sigmas` (continuous, so a pixel
/// leaving the footprint sees no jump):
///   F(d) = peak · (exp(−q²/2) − exp(−q_c²/2)) / (1 − exp(−q_c²/2))  for q < q_c, else 0,
///   q² = (d·e_major / σ_major)² + (d·e_minor / σ_minor)²,  e_major = (cos angle, sin angle).
/// Sampled at the pixel centre (for σ ≳ 1 px this equals the pixel-area average to < 3 %; give a
/// pixel-integrated StencilFootprint for smaller spots).
struct GaussianFootprint {
  double peak_lux = 0.0;        ///< irradiance at the centre when m = 1 (lux)
  double sigma_major_px = 1.0;  ///< standard deviation along the major axis (px)
  double sigma_minor_px = 1.0;  ///< standard deviation along the minor axis (px)
  double angle_rad = 0.0;       ///< major axis direction, from +x towards +y (rad)
  double cutoff_sigmas = 4.0;   ///< support radius in units of σ (q_c)
};

/// A rendered footprint: a small row-major grid of irradiances (lux at m = 1) with 1-px pitch,
/// shifted to the sub-pixel centre and interpolated bilinearly. Cell (i, j) of the grid lies at
/// offset (i − origin_x, j − origin_y) px from the centre. Values outside the grid are zero, so
/// the grid should end with a zero border. The data must outlive the sample.
struct StencilFootprint {
  std::span<const float> values;  ///< width × height irradiances, row-major (lux)
  std::uint16_t width = 0;
  std::uint16_t height = 0;
  double origin_x = 0.0;          ///< grid column of the footprint centre
  double origin_y = 0.0;          ///< grid row of the footprint centre
  double scale = 1.0;             ///< multiplies every value
};

/// One transmitter at one instant.
struct TransmitterSample {
  enum class Shape : std::uint8_t { kGaussian, kStencil };
  double x_px = 0.0;        ///< centre, array coordinates (px)
  double y_px = 0.0;        ///< centre (px)
  double modulation = 0.0;  ///< m ∈ [0, 1]: 0 = off, 1 = fully on
  Shape shape = Shape::kGaussian;
  GaussianFootprint gaussian{};
  StencilFootprint stencil{};

  /// Radius (px) outside which the footprint is exactly zero.
  [[nodiscard]] double radius_px() const noexcept;
  /// Footprint irradiance at offset (dx, dy) px from the centre, for m = 1 (lux).
  [[nodiscard]] double footprint(double dx, double dy) const noexcept;
  /// Contribution m · F at pixel (x, y) (lux).
  [[nodiscard]] double irradiance_at(double x, double y) const noexcept {
    return modulation > 0.0 ? modulation * footprint(x - x_px, y - y_px) : 0.0;
  }
};

/// Which one-sided value to report at an instant where the source jumps.
enum class Side : std::uint8_t { kBefore, kAfter };

/// Abstract irradiance source (implemented by synthetic sources in tests and by the adapter to
/// the scene/renderer). Times are µs since the start of the simulation, as double.
class IrradianceSource {
 public:
  virtual ~IrradianceSource() = default;
  /// Array size; the emulator simulates this many pixels.
  [[nodiscard]] virtual Geometry geometry() const = 0;
  /// Writes the static background irradiance (lux ≥ 0) of every pixel, row-major
  /// (out.size() == width · height). Called once, at construction of the emulator.
  virtual void background(std::span<float> out) const = 0;
  /// Number of transmitters (constant over the run).
  [[nodiscard]] virtual std::size_t transmitter_count() const = 0;
  /// Transmitter i at time t_us; at an instant listed by breakpoints(), `side` selects the
  /// value just before or just after it.
  [[nodiscard]] virtual TransmitterSample transmitter(std::size_t i, double t_us, Side side) const = 0;
  /// Appends to `out` every instant in the open interval (t0_us, t1_us) where some transmitter's
  /// modulation or footprint is not smooth (edge start/end), in any order; duplicates allowed.
  virtual void breakpoints(double t0_us, double t1_us, std::vector<double>& out) const = 0;

  // ---- moving background (camera ego-motion); see keyframe_emulator.hpp ----
  /// True when B changes with time. The sparse emulator refuses such a source (its B is
  /// static); KeyframeEmulator takes B(t) at key frames and interpolates linearly between them.
  [[nodiscard]] virtual bool background_dynamic() const { return false; }
  /// B of every pixel at t_us (lux, row-major); a static source writes background().
  virtual void background_at(double t_us, std::span<float> out) const {
    (void)t_us;
    background(out);
  }
  /// Upper bound of how fast the background's image moves anywhere on the array (px/s); sets
  /// the key-frame spacing. 0 for a static background.
  [[nodiscard]] virtual double background_speed_px_s() const { return 0.0; }
};

}  // namespace evlink::sim::emulator
