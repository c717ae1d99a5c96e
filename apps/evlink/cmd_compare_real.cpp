// evlink compare-real SCENARIO REAL.csv[.gz]: emulate a scenario, pool its events over the beacon
// box exactly as the real recording is pooled, and print the statistics of both side by side
// (logic in sim/real_compare.hpp; method and tables in docs/sim-to-real.md).
//   --bits N      analyse the first N bit periods of the message (default: the whole message)
//   --band F      exit 1 when a banded statistic's sim/real ratio leaves [1/F, F]
//   --json        one JSON object instead of the table
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/fileio/gzip.hpp"
#include "evlink/io/pooled_csv.hpp"
#include "evlink/sim/real_compare.hpp"
#include "evlink/sim/scenario_loader.hpp"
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
};

void print_table(const sim::RealComparison& c, const std::vector<sim::ComparedStatistic>& stats, double band) {
  std::printf("bit rate %.0f bit/s, %zu bits analysed (%.3f s) from t = %lld µs (real) and %lld µs (sim), "
              "pooling box x %d..%d, y %d..%d\n",
              c.bit_rate_hz, c.bits, c.real.span_s, static_cast<long long>(c.real_t0_us),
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
  sub->callback([opt] { run_compare_real(*opt); });
}

}  // namespace evlink::cli
