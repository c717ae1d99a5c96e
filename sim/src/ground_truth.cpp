// Ground-truth sampling and files; formats in ground_truth.hpp.
#include "evlink/sim/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "evlink/core/error.hpp"

namespace evlink::sim {
namespace {

std::string json_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size() + 2);
  for (const char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\r': o += "\\r"; break;
      case '\t': o += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          o += buf;
        } else {
          o += c;
        }
    }
  }
  return o;
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

std::vector<double> truth_times(const Scene& scene, std::size_t j, double t0_us, double t1_us) {
  const double dt = scene.scenario().truth.interval_us;
  std::vector<double> t;
  for (auto k = static_cast<std::int64_t>(std::ceil(t0_us / dt));; ++k) {
    const double tk = static_cast<double>(k) * dt;
    if (tk >= t1_us) break;
    t.push_back(tk);
  }
  const std::span<const double> edges = scene.transmitter(j).bit_edges();
  auto lo = std::lower_bound(edges.begin(), edges.end(), t0_us);
  auto hi = std::lower_bound(edges.begin(), edges.end(), t1_us);
  const std::size_t grid = t.size();
  t.insert(t.end(), lo, hi);
  std::inplace_merge(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(grid), t.end());
  t.erase(std::unique(t.begin(), t.end()), t.end());
  return t;
}

TruthSample truth_sample(const Scene& scene, std::size_t j, double t_us, bool bit_edge) {
  const TransmitterModel& m = scene.transmitter(j);
  TruthSample s;
  s.t_us = t_us;
  s.transmitter = static_cast<std::uint32_t>(j);
  const render::FootprintShape f = m.footprint(t_us);
  s.centre_px = f.centre_px;
  s.velocity_px_s = m.velocity_px_s(t_us);
  s.semi_axes_px = f.semi_axes_px();
  s.orientation_rad = f.ellipse_orientation_rad();
  s.modulation = m.modulation(t_us);
  const BitPosition p = m.schedule().position(t_us);
  s.on = p.level != 0;
  s.repeat = p.repeat;
  s.bit_index = p.bit_index;
  s.char_index = p.char_index;
  s.bit_edge = bit_edge;
  s.peak_lux = f.peak_lux();
  s.flux_lux_px2 = f.flux_lux_px2;
  s.range_m = f.distance_m;
  return s;
}

GroundTruth make_ground_truth(const Scene& scene, double t0_us, double t1_us) {
  if (t1_us < 0.0) t1_us = static_cast<double>(scene.scenario().duration_us);
  GroundTruth g;
  g.scenario = scene.scenario().name;
  g.seed = scene.scenario().seed;
  g.duration_us = scene.scenario().duration_us;
  for (std::size_t j = 0; j < scene.transmitter_count(); ++j) {
    const TransmitterModel& m = scene.transmitter(j);
    TransmitterTruth tt;
    tt.name = m.config().name;
    tt.text = m.config().message;
    tt.framing = m.config().framing;
    tt.bit_rate_hz = m.config().bit_rate_hz;
    tt.bit_period_us = m.schedule().bit_period_us();
    tt.bits_per_char = m.schedule().bits_per_char();
    tt.message_starts_us.assign(m.schedule().message_starts().begin(), m.schedule().message_starts().end());
    tt.bits = m.schedule().frame_bits();
    g.transmitters.push_back(std::move(tt));
    const std::span<const double> edges = m.bit_edges();
    for (const double t : truth_times(scene, j, t0_us, t1_us)) {
      g.samples.push_back(truth_sample(scene, j, t, std::binary_search(edges.begin(), edges.end(), t)));
    }
  }
  std::stable_sort(g.samples.begin(), g.samples.end(), [](const TruthSample& a, const TruthSample& b) {
    return a.t_us < b.t_us || (a.t_us == b.t_us && a.transmitter < b.transmitter);
  });
  return g;
}

void write_ground_truth(const GroundTruth& g, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
  {
    std::ofstream csv(dir / "truth.csv");
    if (!csv) throw IoError("cannot write " + (dir / "truth.csv").string());
    csv << "t_us,tx,x_px,y_px,vx_px_s,vy_px_s,semi_major_px,semi_minor_px,orientation_rad,modulation,on,repeat,"
           "bit_index,char_index,bit_edge,peak_lux,flux_lux_px2,range_m\n";
    for (const TruthSample& s : g.samples) {
      csv << num(s.t_us) << ',' << s.transmitter << ',' << num(s.centre_px.x()) << ',' << num(s.centre_px.y()) << ','
          << num(s.velocity_px_s.x()) << ',' << num(s.velocity_px_s.y()) << ',' << num(s.semi_axes_px.x()) << ','
          << num(s.semi_axes_px.y()) << ',' << num(s.orientation_rad) << ',' << num(s.modulation) << ','
          << (s.on ? 1 : 0) << ',' << s.repeat << ',' << s.bit_index << ',' << s.char_index << ','
          << (s.bit_edge ? 1 : 0) << ',' << num(s.peak_lux) << ',' << num(s.flux_lux_px2) << ',' << num(s.range_m)
          << '\n';
    }
    if (!csv) throw IoError("error writing " + (dir / "truth.csv").string());
  }
  std::ofstream js(dir / "truth.json");
  if (!js) throw IoError("cannot write " + (dir / "truth.json").string());
  js << "{\n  \"scenario\": \"" << json_escape(g.scenario) << "\",\n  \"seed\": " << g.seed
     << ",\n  \"duration_us\": " << g.duration_us << ",\n  \"samples_file\": \"truth.csv\",\n  \"transmitters\": [";
  for (std::size_t j = 0; j < g.transmitters.size(); ++j) {
    const TransmitterTruth& t = g.transmitters[j];
    js << (j ? "," : "") << "\n    {\"name\": \"" << json_escape(t.name) << "\", \"framing\": \"" << framing_name(t.framing)
       << "\", \"bit_rate_hz\": " << num(t.bit_rate_hz) << ", \"bit_period_us\": " << num(t.bit_period_us)
       << ", \"bits_per_char\": " << t.bits_per_char << ",\n     \"text\": \"" << json_escape(t.text)
       << "\",\n     \"message_starts_us\": [";
    for (std::size_t k = 0; k < t.message_starts_us.size(); ++k) js << (k ? ", " : "") << num(t.message_starts_us[k]);
    js << "],\n     \"bits\": \"";
    for (const std::uint8_t b : t.bits) js << (b ? '1' : '0');
    js << "\"}";
  }
  js << "\n  ]\n}\n";
  if (!js) throw IoError("error writing " + (dir / "truth.json").string());
}

}  // namespace evlink::sim
