// evlink simulate SCENARIO.yaml -o OUT [--truth DIR] [--set key=value ...] [--seed N]
//                [--duration-us N] [--quiet]
// Emulates the events an EVK4 would record of the scenario and writes them to OUT (format from the
// extension: .raw → EVT3 as an EVK4 writes it, .dat, .csv, …). The emulator hands over one sorted
// batch per output window, which is streamed to the writer, so memory does not grow with the run;
// the writer publishes the file atomically in close(), so a failed run leaves nothing behind.
// --seed and --duration-us are applied as overrides before loading so that everything derived
// from them (pixel parameters, noise, message timing) follows.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#if defined(_WIN32)
#include <io.h>
#define EVLINK_ISATTY _isatty
#define EVLINK_STDERR_FD 2
#else
#include <unistd.h>
#define EVLINK_ISATTY isatty
#define EVLINK_STDERR_FD STDERR_FILENO
#endif

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/fileio/open.hpp"
#include "evlink/sim/emulator/emulator.hpp"
#include "evlink/sim/ground_truth.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "evlink/sim/scene.hpp"
#include "evlink/sim/scene_source.hpp"

namespace evlink::cli {

namespace {

struct SimulateOptions {
  std::string scenario;
  std::string output;
  std::string truth_dir;
  std::vector<std::string> overrides;
  std::uint64_t seed = 0;
  TimeUs duration_us = 0;
  bool seed_given = false;
  bool duration_given = false;
  bool quiet = false;
};

using Clock = std::chrono::steady_clock;

// Progress on stderr, redrawn in place at most ~10 times a second. Shown on a terminal, or once a
// run has lasted 2 s (a redirected log of a long run still shows that it is alive).
class Progress {
 public:
  Progress(bool enabled, TimeUs total_us) : enabled_(enabled), tty_(EVLINK_ISATTY(EVLINK_STDERR_FD) != 0),
                                            total_us_(total_us), start_(Clock::now()), last_(start_) {}

  void update(TimeUs done_us, std::uint64_t events) {
    if (!enabled_) return;
    const Clock::time_point now = Clock::now();
    const double wall = std::chrono::duration<double>(now - start_).count();
    if (!tty_ && wall < 2.0) return;
    // A redirected stream gets a new line every few seconds instead of carriage returns.
    const double min_gap = tty_ ? 0.1 : 5.0;
    if (shown_ && std::chrono::duration<double>(now - last_).count() < min_gap && done_us < total_us_) return;
    last_ = now;
    shown_ = true;
    const double frac = total_us_ > 0 ? static_cast<double>(done_us) / static_cast<double>(total_us_) : 1.0;
    const double sim_rate = wall > 0 ? static_cast<double>(done_us) * 1e-6 / wall : 0.0;  // simulated s per s
    const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(frac * kWidth + 0.5);
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "%s[%s] %5.1f %%  %.3f sim-s/s  %llu events  ETA %.1f s%s", tty_ ? "\r" : "", bar.c_str(),
                 100.0 * frac, sim_rate, static_cast<unsigned long long>(events), eta, tty_ ? "" : "\n");
    std::fflush(stderr);
  }

  void done() {
    if (enabled_ && shown_ && tty_) std::fputc('\n', stderr);
  }

 private:
  bool enabled_;
  bool tty_;
  TimeUs total_us_;
  Clock::time_point start_;
  Clock::time_point last_;
  bool shown_ = false;
};

void run_simulate(const SimulateOptions& opt) {
  // Overrides given on the command line for seed / duration come last so they win.
  std::vector<std::string> overrides = opt.overrides;
  if (opt.seed_given) overrides.push_back("seed=" + std::to_string(opt.seed));
  if (opt.duration_given) overrides.push_back("duration_us=" + std::to_string(opt.duration_us));
  const sim::Scenario scenario = sim::load_scenario(opt.scenario, overrides);

  const io::Format format = fileio::format_from_path(opt.output);
  const std::filesystem::path parent = std::filesystem::path(opt.output).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw IoError(opt.output + ": output directory " + parent.string() + " does not exist");
  }

  const sim::Scene scene(scenario);
  const sim::SceneSource source(scene);
  const std::unique_ptr<sim::emulator::EventEmulator> emulator = sim::emulator::make_emulator(scenario.emulator_config, source);
  sim::emulator::EventEmulator& emu = *emulator;
  const Geometry geometry = source.geometry();
  std::unique_ptr<io::EventWriter> writer = fileio::open_writer(opt.output, format, geometry);

  const TimeUs window = emu.config().window_us;
  const TimeUs end_us = (scenario.duration_us + window - 1) / window * window;
  // Chunks of whole windows: large enough that progress bookkeeping costs nothing, small enough
  // for a live progress bar.
  const TimeUs chunk = std::max<TimeUs>(window, (10'000 / window) * window);

  std::uint64_t events = 0;
  const sim::emulator::EventSink sink = [&](const sim::emulator::OutputWindow& w) {
    writer->write(w.events);
    events += w.events.size();
  };
  Progress progress(!opt.quiet, end_us);
  const Clock::time_point start = Clock::now();
  for (TimeUs t = 0; t < end_us;) {
    t = std::min(end_us, t + chunk);
    emu.generate(t, sink);
    progress.update(t, events);
  }
  writer->close();
  progress.done();
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();

  if (!opt.truth_dir.empty()) sim::write_ground_truth(sim::make_ground_truth(scene), opt.truth_dir);

  if (!opt.quiet) {
    const double sim_s = static_cast<double>(end_us) * 1e-6;
    std::printf("wrote %s (%s): %llu events over %.3f s simulated (%.0f events/s), wall %.2f s, real-time factor %.3g%s%s\n",
                opt.output.c_str(), std::string(io::format_name(format)).c_str(),
                static_cast<unsigned long long>(events), sim_s, sim_s > 0 ? static_cast<double>(events) / sim_s : 0.0,
                wall, wall > 0 ? sim_s / wall : 0.0, opt.truth_dir.empty() ? "" : "; truth in ",
                opt.truth_dir.c_str());
  }
}

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto opt = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand("simulate", "Emulate the events an EVK4 records of a scenario");
  sub->add_option("scenario", opt->scenario, "scenario YAML file")->required();
  sub->add_option("-o,--output", opt->output, "output event file (.raw = EVT3, .dat, .csv, ...)")->required();
  sub->add_option("--truth", opt->truth_dir, "also write ground truth (truth.csv, truth.json) to this directory");
  sub->add_option("--set", opt->overrides, "override a scenario key, key=value (repeatable)");
  sub->add_option("--seed", opt->seed, "scenario seed (overrides `seed`)")->each([opt](const std::string&) {
    opt->seed_given = true;
  });
  sub->add_option("--duration-us", opt->duration_us, "simulated time (µs; overrides `duration_us`)")
      ->check(CLI::Range(TimeUs{1}, TimeUs{3'600'000'000}))
      ->each([opt](const std::string&) { opt->duration_given = true; });
  sub->add_flag("-q,--quiet", opt->quiet, "no progress bar and no summary");
  sub->callback([opt] { run_simulate(*opt); });
}

}  // namespace evlink::cli
