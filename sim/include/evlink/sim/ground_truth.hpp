// Ground truth beside the events: per transmitter, samples at least every truth.interval_us
// (≤ 100 µs) and exactly at every bit edge, with the image-plane centre, velocity, footprint
// ellipse (second-moment ellipse of the continuous footprint, semi-axes 2√eig Σ: a uniform disk
// of radius R reports R; see render/footprint.hpp), modulation, logical on/off, bit and
// character index; plus the transmitted bits and text.
//
// Sample instants are doubles (µs) because bit edges fall between integer µs at bit rates that
// do not divide 1e6 (e.g. 504 Hz); t_us = k·interval or s_r + k T exactly.
//
// Files (write_ground_truth(dir)):
//   truth.csv   one row per sample: t_us,tx,x_px,y_px,vx_px_s,vy_px_s,semi_major_px,semi_minor_px,
//               orientation_rad,modulation,on,repeat,bit_index,char_index,bit_edge,peak_lux,
//               flux_lux_px2,range_m
//   truth.json  scenario name, seed, duration, and per transmitter: name, text, framing,
//               bit_rate_hz, bit_period_us, bits_per_char, message_starts_us, bits ("0101…").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "evlink/sim/scene.hpp"

namespace evlink::sim {

struct TruthSample {
  double t_us = 0.0;
  std::uint32_t transmitter = 0;
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d velocity_px_s = Eigen::Vector2d::Zero();
  Eigen::Vector2d semi_axes_px = Eigen::Vector2d::Zero();  ///< major, minor (px)
  double orientation_rad = 0.0;
  double modulation = 0.0;     ///< m(t) ∈ [0, 1]
  bool on = false;             ///< commanded logical level
  int repeat = -1;
  int bit_index = -1;          ///< −1 when idle
  int char_index = -1;         ///< −1 when idle
  bool bit_edge = false;       ///< t is a bit boundary
  double peak_lux = 0.0;       ///< footprint peak at full on (lux)
  double flux_lux_px2 = 0.0;   ///< footprint flux at full on (lux·px²)
  double range_m = 0.0;        ///< distance camera → LED (m)
};

struct TransmitterTruth {
  std::string name;
  std::string text;
  FrameFormat framing = FrameFormat::kUart7E2MsbFirst;
  double bit_rate_hz = 0.0;
  double bit_period_us = 0.0;
  int bits_per_char = 0;
  std::vector<double> message_starts_us;
  std::vector<std::uint8_t> bits;   ///< frame bits of one message
};

struct GroundTruth {
  std::string scenario;
  std::uint64_t seed = 0;
  TimeUs duration_us = 0;
  std::vector<TransmitterTruth> transmitters;
  std::vector<TruthSample> samples;  ///< sorted by (t_us, transmitter)
};

/// Sample instants of transmitter j in [t0, t1): the interval grid ∪ its bit edges, sorted, unique.
[[nodiscard]] std::vector<double> truth_times(const Scene& scene, std::size_t j, double t0_us, double t1_us);
/// One sample.
[[nodiscard]] TruthSample truth_sample(const Scene& scene, std::size_t j, double t_us, bool bit_edge);
/// Truth over [t0, t1) (default: the whole duration).
[[nodiscard]] GroundTruth make_ground_truth(const Scene& scene, double t0_us = 0.0, double t1_us = -1.0);
/// Writes dir/truth.csv and dir/truth.json (dir is created). Throws IoError.
void write_ground_truth(const GroundTruth& truth, const std::filesystem::path& dir);

}  // namespace evlink::sim
