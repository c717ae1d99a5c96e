// evlink emulate (--video FILE | --frames DIR) [--fps N] -o OUT [--preset evk4|clean|noisy]
//                [--full-scale-lux L] [--gamma G] [--seed N] [--max-frames N] [--quiet]
// Video input, as v2e: every frame is irradiance (testbed/video_frames.hpp: grey, linearised,
// scaled to lux); between frames each pixel's irradiance is linear in time and the pixel model
// times every crossing exactly (sim/emulator/video_emulator.hpp). Events go to OUT (.raw EVT3 as
// an EVK4 writes it, .csv, .dat), written atomically: nothing is left behind on an error.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/fileio/open.hpp"
#include "evlink/sim/emulator/video_emulator.hpp"
#include "evlink/testbed/video_frames.hpp"
#include "progress.hpp"

namespace evlink::cli {

namespace {

struct EmulateOptions {
  std::string video;
  std::string frames;
  std::string output;
  std::string preset = "evk4";
  double fps = 0.0;
  double full_scale_lux = 1000.0;
  double gamma = 2.2;
  std::int64_t seed = -1;
  std::uint64_t max_frames = 0;
  bool quiet = false;
};

void run_emulate(const EmulateOptions& o) {
  if (o.video.empty() == o.frames.empty()) throw ConfigError("--video/--frames", "give exactly one of them");
  testbed::FrameInputConfig in;
  in.fps = o.fps;
  in.full_scale_lux = o.full_scale_lux;
  in.gamma = o.gamma;
  in.max_frames = o.max_frames;
  std::unique_ptr<testbed::FrameReader> reader =
      o.video.empty() ? testbed::FrameReader::open_directory(o.frames, in) : testbed::FrameReader::open_video(o.video, in);
  sim::emulator::EmulatorConfig config = sim::emulator::EmulatorConfig::preset(o.preset);
  if (o.seed >= 0) config.pixel.seed = static_cast<std::uint64_t>(o.seed);

  std::vector<float> lux;
  double t_us = 0.0;
  if (!reader->next(lux, t_us)) throw IoError("no frame to emulate");
  const Geometry geometry = reader->geometry();
  auto writer = fileio::open_writer(o.output, fileio::format_from_path(o.output), geometry);
  sim::emulator::VideoEmulator emu(config, geometry, lux, t_us);
  std::uint64_t events = 0;
  const sim::emulator::EventSink sink = [&](const sim::emulator::OutputWindow& w) {
    writer->write(w.events);
    events += w.events.size();
  };
  ProgressBar bar(!o.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  while (reader->next(lux, t_us)) {
    emu.add_frame(lux, t_us, sink);
    bar.update(0.0, "frame " + std::to_string(reader->delivered()) + ", " + std::to_string(events) + " events");
  }
  emu.finish(sink);
  writer->close();
  bar.done();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  char line[256];
  std::snprintf(line, sizeof line, "%s: %llu events from %llu frames (%ux%u, %.6g fps, %.3f s), %.2f s wall\n",
                o.output.c_str(), static_cast<unsigned long long>(events),
                static_cast<unsigned long long>(reader->delivered()), geometry.width, geometry.height, reader->fps(),
                emu.last_frame_us() * 1e-6, wall);
  std::cout << line;
}

}  // namespace

void add_emulate_command(CLI::App& app) {
  auto opt = std::make_shared<EmulateOptions>();
  CLI::App* cmd = app.add_subcommand("emulate", "Turn a video or a frame directory into events (v2e-style input)");
  cmd->add_option("--video", opt->video, "video file");
  cmd->add_option("--frames", opt->frames, "directory of frames (sorted by name)");
  cmd->add_option("--fps", opt->fps, "frame rate (Hz); required for --frames");
  cmd->add_option("-o,--output", opt->output, "events file (.raw, .csv, .dat)")->required();
  cmd->add_option("--preset", opt->preset, "pixel model: evk4, clean or noisy")->capture_default_str();
  cmd->add_option("--full-scale-lux", opt->full_scale_lux, "sensor irradiance of a white pixel (lux)")->capture_default_str();
  cmd->add_option("--gamma", opt->gamma, "DN to linear exponent (1 for linear frames)")->capture_default_str();
  cmd->add_option("--seed", opt->seed, "seed of the per-pixel mismatch and noise");
  cmd->add_option("--max-frames", opt->max_frames, "stop after this many frames");
  cmd->add_flag("-q,--quiet", opt->quiet, "no progress line");
  cmd->callback([opt] { run_emulate(*opt); });
}

}  // namespace evlink::cli
