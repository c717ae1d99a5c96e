// The image of an emitter (LED) on the sensor — its footprint — and its closed-form evaluation
// over pixels.
//
// Geometry. The emitter of radius r (m) at camera-frame point p_c (depth z, distance d = |p_c|)
// images to an ellipse centred at the projection of p_c, with semi-axes
//   a = f_px r / z,   b = a |cos(tilt)|,   major axis along the tilt axis.
// A piecewise-constant radial profile (rings) is written as a sum of uniform concentric disks:
// ring i (outer radius ρ_i, radiance L_i, L_{n+1} = 0) → disk of radius ρ_i with radiance
// L_i − L_{i+1} and flux fraction w_i ∝ (L_i − L_{i+1}) ρ_i².
//
// Blur. The footprint is emitter ⊛ defocus pillbox (radius R_d) ⊛ Gaussian (σ), integrated over
// each pixel's area. In closed form each emitter disk ⊛ pillbox is replaced by the uniform
// ellipse with the same second moments, semi-axes sqrt((ρ_i a)² + R_d²), sqrt((ρ_i b)² + R_d²)
// (exact when either term vanishes; variance of a uniform disk of radius R is R²/4 per axis).
// The Gaussian and the pixel box are then exact:
//   F_ij = Φ Σ_k w_k / (π a_k b_k) ∫_{ellipse k} X_i(y_x) Y_j(y_y) dy,
//   X_i(u) = Φn((x_{i+1} − u)/σ) − Φn((x_i − u)/σ),  (Φn: standard normal CDF)
// the inner integral along each horizontal chord of the ellipse in closed form through
// ∫Φn(z) dz = z Φn(z) + φn(z), the outer one by the midpoint rule in θ with y = c_y + Y sin θ
// (which removes the chord's square-root end points). Σ_ij F_ij = Φ (lux·px²) exactly up to
// the quadrature normalisation, which is applied.
//
// Second moments of the continuous footprint (for the ground-truth ellipse):
//   Σ = Σ_k w_k R(φ) diag(a_k², b_k²)/4 R(φ)ᵀ + σ² I;  truth semi-axes = 2 sqrt(eig Σ)
// (so a uniform disk of radius R reports R). A pixel-integrated stencil's discrete moments are
// Σ + I/12 (pixel box).
#pragma once

#include <Eigen/Core>
#include <span>
#include <vector>

#include "evlink/render/camera.hpp"
#include "evlink/render/scene_instant.hpp"

namespace evlink::render {

/// One uniform elliptical disk of a footprint (after the defocus moment combination).
struct FootprintDisk {
  double semi_major_px = 0.0;
  double semi_minor_px = 0.0;
  double flux_fraction = 1.0;   ///< may be negative for rings brighter outside than inside
};

/// The footprint of one emitter at one instant.
struct FootprintShape {
  bool visible = false;                         ///< in front of the camera (z > 1 cm)
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();  ///< projection of the emitter centre (px)
  double depth_m = 0.0;                         ///< z in the camera frame (m)
  double distance_m = 0.0;                      ///< |p_c| (m), for the inverse-square law
  double emitter_semi_major_px = 0.0;           ///< emitter image semi-axes before blur (px)
  double emitter_semi_minor_px = 0.0;
  double orientation_rad = 0.0;                 ///< major-axis direction (rad from +x towards +y)
  double defocus_radius_px = 0.0;               ///< R_d (px)
  double psf_sigma_px = 0.0;                    ///< Gaussian σ (px)
  double flux_lux_px2 = 0.0;                    ///< Σ over pixels of mean illuminance (lux·px²)
  std::vector<FootprintDisk> disks;             ///< profile disks combined with defocus
  std::vector<FootprintDisk> emitter_disks;     ///< profile disks of the emitter alone

  /// Second-moment covariance of the continuous footprint (px²).
  [[nodiscard]] Eigen::Matrix2d covariance_px2() const;
  /// Semi-axes of the second-moment ellipse, 2 sqrt(eig Σ), major first (px).
  [[nodiscard]] Eigen::Vector2d semi_axes_px() const;
  /// Orientation of the second-moment ellipse's major axis (rad, in (−π/2, π/2]).
  [[nodiscard]] double ellipse_orientation_rad() const;
  /// Illuminance of the continuous footprint at its centre (lux).
  [[nodiscard]] double peak_lux() const;
  /// Radius beyond which the footprint is negligible (< 1e-7 of the flux per px) (px).
  [[nodiscard]] double support_radius_px() const;
};

/// Geometry and photometry of an emitter seen by the camera; intensity_scale multiplies the
/// emitter's intensity (for the modulation or flicker).
[[nodiscard]] FootprintShape footprint_shape(const Camera& camera, const Pose& pose, const Emitter& emitter,
                                             double intensity_scale = 1.0);

/// The pixel rectangle containing the footprint's support.
[[nodiscard]] PixelRect footprint_bounds(const FootprintShape& shape);

/// Adds scale × the pixel-integrated footprint (lux) to out (row-major over rect).
/// Throws std::invalid_argument when out.size() != rect.area().
void add_footprint(const FootprintShape& shape, PixelRect rect, std::span<float> out, double scale = 1.0);

}  // namespace evlink::render
