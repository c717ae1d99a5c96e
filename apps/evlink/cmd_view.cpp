// evlink view SCENARIO.yaml -o out.mp4|frames_dir/ [--set key=value ...] [--tracker gaukf|ekf|ukf]
//             [--from-ms A --to-ms B] [--scale S] [--crop PX] [--fps F]
// Simulates the scenario in memory, runs the receiver on it and draws one image per packet: the
// events, the true and estimated LED ellipses, the ROI, counts, tracking state, decoded text, and
// a strip with the decoder's signal, thresholds and bits (apps/testbed/include/evlink/testbed/view.hpp).
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/estimator/pipeline.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "evlink/testbed/view.hpp"

namespace evlink::cli {

namespace {

struct ViewCliOptions {
  std::string scenario;
  std::string output;
  std::vector<std::string> overrides;
  std::string tracker;  // empty: the scenario's
  double from_ms = 0.0;
  double to_ms = -1.0;
  double scale = 1.0;
  int crop_px = 0;
  double fps = 25.0;
};

TimeUs ms_to_us(double ms, const char* option) {
  if (!std::isfinite(ms) || std::abs(ms) > 1e9) throw ConfigError(option, "must be a finite time (ms)");
  return static_cast<TimeUs>(std::llround(ms * 1000.0));
}

int run_view(const ViewCliOptions& o) {
  const sim::Scenario scenario = sim::load_scenario(o.scenario, o.overrides);
  testbed::ViewOptions opt;
  if (!o.tracker.empty()) opt.tracker = estimator::parse_tracker_kind(o.tracker);
  if (o.from_ms < 0) throw ConfigError("--from-ms", "must be ≥ 0 (ms)");
  opt.from_us = ms_to_us(o.from_ms, "--from-ms");
  opt.to_us = o.to_ms < 0 ? -1 : ms_to_us(o.to_ms, "--to-ms");
  if (opt.to_us >= 0 && opt.to_us <= opt.from_us) throw ConfigError("--to-ms", "must be after --from-ms (ms)");
  opt.style.scale = o.scale;
  opt.style.crop_px = o.crop_px;
  opt.fps = o.fps;
  const testbed::ViewSummary s = testbed::write_view(scenario, opt, o.output);
  std::printf("%s: %zu frames of %dx%d px, %.1f-%.1f ms, %llu events -> %s; decoded \"%s\" (sent \"%s\")\n",
              scenario.name.c_str(), s.frames, s.width, s.height, static_cast<double>(s.from_us) / 1000.0,
              static_cast<double>(s.to_us) / 1000.0, static_cast<unsigned long long>(s.events), o.output.c_str(),
              s.decoded.c_str(), s.sent.c_str());
  return 0;
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto opts = std::make_shared<ViewCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Simulate a scenario, run the receiver and draw every packet (events, truth, track, decoder) to video or PNGs");
  cmd->add_option("scenario", opts->scenario, "Scenario YAML file")->required();
  cmd->add_option("-o,--output", opts->output, "Output: a .mp4 video, or a directory for frame_NNNNNN.png")->required();
  cmd->add_option("--set", opts->overrides, "Override a scenario key, key=value (repeatable)");
  cmd->add_option("--tracker", opts->tracker, "gaukf, ekf or ukf (default: the scenario's estimator.tracker)")
      ->check(CLI::IsMember({"gaukf", "ekf", "ukf"}));
  cmd->add_option("--from-ms", opts->from_ms, "Start of the span shown (ms; default 0)");
  cmd->add_option("--to-ms", opts->to_ms, "End of the span shown (ms; default the scenario's end)");
  cmd->add_option("--scale", opts->scale, "Output pixels per sensor pixel, (0, 8] (default 1)");
  cmd->add_option("--crop", opts->crop_px, "Show a square of this many sensor px around the LED (default: full sensor)");
  cmd->add_option("--fps", opts->fps, "Video frame rate (frames/s; default 25)");
  cmd->callback([opts] { (void)run_view(*opts); });
}

}  // namespace evlink::cli
