// evlink compare-real SCENARIO REAL.csv[.gz]: emulate a scenario, pool its events over the beacon
// box exactly as the real recording is pooled, and print the statistics of both side by side
// (logic in sim/real_compare.hpp; method and tables in docs/sim-to-real.md).
//   --bits N      analyse the first N bit periods of the message (default: the whole message)
//   --band F      exit 1 when a banded statistic's sim/real ratio leaves [1/F, F]
//   --json        one JSON object instead of the table
//   --plots DIR   also write the comparison plots (PNG): event-rate trace, events per quarter-bit
//                 bin and per bit, mean response to an isolated edge (docs/sim-to-real.md)
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/estimator/framing.hpp"
#include "evlink/fileio/gzip.hpp"
#include "evlink/io/pooled_csv.hpp"
#include "evlink/sim/real_compare.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "evlink/testbed/plot.hpp"
#include "json.hpp"

namespace evlink::cli {

namespace {

struct CompareOptions {
  std::string scenario;
  std::string real;
  std::vector<std::string> overrides;
  std::size_t bits = 0;
  double band = 0.0;
  bool estimate_rate = false;
  bool json = false;
  std::string plots;
  std::size_t plot_bits = 44;
};

void print_table(const sim::RealComparison& c, const std::vector<sim::ComparedStatistic>& stats, double band) {
  std::printf("bit rate %.0f bit/s (real, measured: %.3f bit/s, bit period %+.0f ppm), %zu bits analysed (%.3f s) "
              "from t = %lld µs (real) and %lld µs (sim), pooling box x %d..%d, y %d..%d\n",
              c.bit_rate_hz, c.real_bit_rate_hz, (c.bit_rate_hz / c.real_bit_rate_hz - 1.0) * 1e6, c.bits,
              c.real.span_s, static_cast<long long>(c.real_t0_us),
              static_cast<long long>(c.sim_t0_us), c.box.x0, c.box.x1, c.box.y0, c.box.y1);
  std::printf("%-24s %-9s %14s %14s %8s %s\n", "statistic", "unit", "real", "sim", "sim/real", band > 0 ? "band" : "");
  for (const sim::ComparedStatistic& s : stats) {
    const double ratio = s.real != 0.0 ? s.sim / s.real : 0.0;
    const char* mark = "";
    if (band > 0.0 && s.banded) mark = sim::within_factor(s.real, s.sim, band) ? "ok" : "OUT";
    std::printf("%-24s %-9s %14.4g %14.4g %8.3f %s\n", s.name.c_str(), s.unit.c_str(), s.real, s.sim, ratio, mark);
  }
  std::printf("decoded chars: real %zu, sim %zu (of %zu sent)\n", c.real.decoded_chars, c.sim.decoded_chars,
              c.real.sent_chars);
}

void print_json(const sim::RealComparison& c, const std::vector<sim::ComparedStatistic>& stats, double band) {
  JsonWriter j;
  j.begin_object()
      .field("bit_rate_hz", c.bit_rate_hz)
      .field("real_bit_rate_hz", c.real_bit_rate_hz)
      .field("bits", static_cast<std::uint64_t>(c.bits))
      .field("span_s", c.real.span_s)
      .field("real_t0_us", static_cast<std::int64_t>(c.real_t0_us))
      .field("sim_t0_us", static_cast<std::int64_t>(c.sim_t0_us));
  j.key("box").begin_object().field("x0", c.box.x0).field("y0", c.box.y0).field("x1", c.box.x1).field("y1", c.box.y1)
      .end_object();
  j.key("statistics").begin_array();
  for (const sim::ComparedStatistic& s : stats) {
    j.begin_object().field("name", s.name).field("unit", s.unit).field("real", s.real).field("sim", s.sim)
        .field("banded", s.banded);
    if (band > 0.0 && s.banded) j.field("within_band", sim::within_factor(s.real, s.sim, band));
    j.end_object();
  }
  j.end_array();
  j.field("real_decoded", c.real.decoded).field("sim_decoded", c.sim.decoded);
  j.end_object();
  std::cout << j.str() << '\n';
}

// x values 0, step, 2·step, ... (n of them).
std::vector<double> ramp(std::size_t n, double step, double from = 0.0) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = from + step * static_cast<double>(i);
  return x;
}

testbed::LineChart::Config chart(std::string title, std::string x_label, std::string y_label) {
  testbed::LineChart::Config cfg;
  cfg.width_px = 800;
  cfg.height_px = 360;
  cfg.title = std::move(title);
  cfg.x_label = std::move(x_label);
  cfg.y_label = std::move(y_label);
  return cfg;
}

// The four plots of docs/sim-to-real.md, named after the scenario.
void write_plots(const sim::RealComparison& c, const sim::Scenario& scenario, const std::filesystem::path& dir,
                 std::size_t plot_bits) {
  std::filesystem::create_directories(dir);
  const std::string stem = scenario.name.empty() ? std::string("compare") : scenario.name;
  const sim::PooledProfiles& r = c.real_profiles;
  const sim::PooledProfiles& s = c.sim_profiles;
  const std::string rate = std::to_string(static_cast<long long>(std::llround(c.bit_rate_hz))) + " bit/s";

  // Event-rate trace over the first bits of the message, quarter-bit bins, with the line level.
  {
    const std::size_t n = std::min(4 * plot_bits, std::min(r.rate_eps.size(), s.rate_eps.size()));
    testbed::LineChart ch(chart(stem + ": pooled event rate from the message start (" + rate + ")", "time (bits)",
                                "events/s (quarter-bit bins)"));
    auto head = [&](const std::vector<double>& v) { return std::vector<double>(v.begin(), v.begin() + static_cast<long>(n)); };
    ch.add({"real", ramp(n, 0.25), head(r.rate_eps), false, 0});
    ch.add({"sim", ramp(n, 0.25), head(s.rate_eps), false, 1});
    const std::vector<std::uint8_t> line = estimator::encode_text(scenario.transmitters.front().message,
                                                                  scenario.transmitters.front().framing);
    double top = 0.0;
    for (std::size_t i = 0; i < n; ++i) top = std::max({top, r.rate_eps[i], s.rate_eps[i]});
    std::vector<double> lx;
    std::vector<double> ly;
    for (std::size_t b = 0; b < std::min(line.size(), n / 4); ++b) {
      const double level = line[b] != 0 ? 1.05 * top : 0.0;
      lx.insert(lx.end(), {static_cast<double>(b), static_cast<double>(b + 1)});
      ly.insert(ly.end(), {level, level});
    }
    ch.add({"LED on (sent bits)", lx, ly, true, 2});
    ch.write_png(dir / (stem + "_rate.png"));
  }
  // Distribution of events per quarter-bit bin.
  {
    testbed::LineChart ch(chart(stem + ": events per quarter-bit bin (" + rate + ")", "events in the bin",
                                "share of bins"));
    ch.add({"real", ramp(r.bin_histogram.size(), 1.0), r.bin_histogram, false, 0});
    ch.add({"sim", ramp(s.bin_histogram.size(), 1.0), s.bin_histogram, false, 1});
    ch.write_png(dir / (stem + "_bins.png"));
  }
  // Distribution of events per bit (classes of a common width, at their centres).
  {
    testbed::LineChart ch(chart(stem + ": events per bit (" + rate + ")", "events in the bit", "share of bits per event of width"));
    for (int k = 0; k < 2; ++k) {
      const sim::PooledProfiles& p = k == 0 ? r : s;
      const double w = p.bit_histogram_width;
      std::vector<double> y = p.bit_histogram;
      for (double& v : y) v /= w;  // per event of class width, so that classes of both streams compare
      ch.add({k == 0 ? "real" : "sim", ramp(y.size(), w, 0.5 * (w - 1.0)), y, false, k});
    }
    ch.write_png(dir / (stem + "_bits.png"));
  }
  // Mean response to an isolated edge.
  {
    testbed::LineChart ch(chart(stem + ": mean response to an isolated edge (" + rate + ")",
                                "time from the edge (bits)", "events of its polarity per 1/8 bit"));
    const double step = 1.0 / sim::PooledProfiles::kEdgeBinsPerBit;
    const std::size_t n = sim::PooledProfiles::kEdgeBins;
    ch.add({"real, rise (ON)", ramp(n, step, -1.0), r.edge_profile[0], false, 0});
    ch.add({"sim, rise (ON)", ramp(n, step, -1.0), s.edge_profile[0], false, 1});
    ch.add({"real, fall (OFF)", ramp(n, step, -1.0), r.edge_profile[1], true, 0});
    ch.add({"sim, fall (OFF)", ramp(n, step, -1.0), s.edge_profile[1], true, 1});
    ch.write_png(dir / (stem + "_edges.png"));
  }
}

void run_compare_real(const CompareOptions& opt) {
  const sim::Scenario scenario = sim::load_scenario(opt.scenario, opt.overrides);
  const std::string text = fileio::read_maybe_gzip(opt.real);
  const std::vector<io::PooledEvent> pooled = io::parse_pooled_csv(text, opt.real);
  std::vector<estimator::PolarityEvent> real;
  real.reserve(pooled.size());
  for (const io::PooledEvent& e : pooled) real.push_back({e.t, e.polarity});

  sim::RealCompareConfig cfg;
  cfg.bits = opt.bits;
  cfg.true_bit_rate = !opt.estimate_rate;
  const sim::RealComparison c = sim::compare_real(scenario, real, cfg);
  const std::vector<sim::ComparedStatistic> stats = sim::compared_statistics(c);
  if (!opt.plots.empty()) write_plots(c, scenario, opt.plots, opt.plot_bits);
  if (opt.json) {
    print_json(c, stats, opt.band);
  } else {
    print_table(c, stats, opt.band);
  }
  if (opt.band > 0.0) {
    std::string out;
    for (const sim::ComparedStatistic& s : stats) {
      if (s.banded && !sim::within_factor(s.real, s.sim, opt.band)) {
        out += (out.empty() ? "" : ", ") + s.name;
      }
    }
    if (!out.empty()) {
      std::ostringstream msg;
      msg << "compare-real: outside the factor-" << opt.band << " band: " << out;
      throw Error(msg.str());
    }
  }
}

}  // namespace

void add_compare_real_command(CLI::App& app) {
  auto opt = std::make_shared<CompareOptions>();
  CLI::App* sub = app.add_subcommand(
      "compare-real", "Emulate a scenario and compare its pooled beacon events with a real t_us,p recording");
  sub->add_option("scenario", opt->scenario, "scenario YAML (e.g. scenarios/real/wang2022_504hz_100m.yaml)")
      ->required();
  sub->add_option("real", opt->real, "region-pooled t_us,p recording (.csv or .csv.gz)")->required();
  sub->add_option("--bits", opt->bits, "bit periods analysed from the message start (default: the whole message)");
  sub->add_option("--band", opt->band, "fail (exit 1) when a banded statistic's sim/real ratio leaves [1/F, F]")
      ->check(CLI::Range(1.0, 100.0));
  sub->add_option("--set", opt->overrides, "scenario override key=value (repeatable)");
  sub->add_flag("--estimate-rate", opt->estimate_rate, "let the decoder estimate the bit rate (default: the true one)");
  sub->add_flag("--json", opt->json, "print one JSON object");
  sub->add_option("--plots", opt->plots, "also write the comparison plots (PNG) into this directory");
  sub->add_option("--plot-bits", opt->plot_bits, "bits shown in the event-rate trace")->check(CLI::Range(4, 100000));
  sub->callback([opt] { run_compare_real(*opt); });
}

}  // namespace evlink::cli
