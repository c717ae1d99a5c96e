// Event emulator benchmarks. Items = events delivered; "sim_us" = simulated µs per wall second,
// so real-time factor = sim_us / 1e6.
//
//  bm_sparse_vs_dense_*   the same scene (128×64 px, a 10 kHz square-wave LED circling at
//                         4000 px/s) by the sparse emulator and by the dense reference at 1 µs
//                         frames: the ratio of their sim_us is the speed-up of sparsity.
//  bm_hardest_case/*      the paper's hardest case with an analytic LED: 1280×720, LED on a
//                         spinning disk (circle of diameter 610 px) at 10,000 px/s, 10 kHz square
//                         wave, evk4 preset with background noise over the whole array.
//  bm_paper_disk_10k/0    the same through the scenario layer: scenarios/paper/disk.yaml at
//                         10,000 px/s and 10 kbit/s (rendered footprint stencils, 2 µs ramps),
//                         via sim::SceneSource; /1 with the speed option max_ramp_relaxation = 0.2;
//                         /2 without the array's background noise (the signal's share of the cost).
//  bm_noise_only          1280×720 at 1 lux with no transmitter: the cost of the array noise alone.
//  bm_ego_motion_keyframe scenarios/paper/ego_motion.yaml (camera panning before a textured wall)
//                         through the KeyframeEmulator: the real-time factor of a moving background.
// Counters: rtf = real-time factor per CPU second (simulated s per CPU s), sim_us the same in µs.
//
// Extra mode for the memory check (no Google Benchmark):
//   emulator_bench --emulator_run_seconds=60    runs the hardest case for 60 simulated seconds and
//                                               prints wall time, real-time factor and events;
//                                               measure its RSS with /usr/bin/time -v.
//   emulator_bench --emulator_run_paper_seconds=60   the same for bm_paper_disk_10k's scenario.
//   emulator_bench --emulator_digest_seconds=0.5     hashes of the events of the hardest cases and
//                                               the sparse-vs-dense scene (output regression check).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <string>
#include <vector>

#include <filesystem>

#include "evlink/sim/emulator/dense_emulator.hpp"
#include "evlink/sim/emulator/emulator.hpp"
#include "evlink/sim/emulator/keyframe_emulator.hpp"
#include "evlink/sim/scenario_loader.hpp"
#include "evlink/sim/scene.hpp"
#include "evlink/sim/scene_source.hpp"
#include "evlink/sim/emulator/sparse_emulator.hpp"
#include "evlink/sim/emulator/synthetic_source.hpp"

namespace {

using namespace evlink::sim::emulator;

SyntheticSource crossing_scene() {
  SyntheticSource src(evlink::Geometry{128, 64}, 50.0);
  SyntheticTransmitter tx;
  tx.footprint.peak_lux = 2000.0;
  tx.footprint.sigma_major_px = 2.0;
  tx.footprint.sigma_minor_px = 2.0;
  tx.motion = SyntheticTransmitter::Motion::kCircle;
  tx.x0_px = 64.0;
  tx.y0_px = 32.0;
  tx.radius_px = 20.0;
  tx.speed_px_per_s = 4000.0;
  tx.bits = {1, 0};
  tx.bit_period_us = 50.0;
  src.add(tx);
  return src;
}

/// The paper's hardest case. sigma_px: footprint σ of the LED image.
SyntheticSource hardest_scene(double sigma_px) {
  SyntheticSource src(evlink::kEvk4Geometry, 50.0);
  SyntheticTransmitter tx;
  tx.footprint.peak_lux = 2000.0;
  tx.footprint.sigma_major_px = sigma_px;
  tx.footprint.sigma_minor_px = sigma_px;
  tx.footprint.cutoff_sigmas = 3.0;
  tx.motion = SyntheticTransmitter::Motion::kCircle;
  tx.x0_px = 640.0;
  tx.y0_px = 360.0;
  tx.radius_px = 305.0;
  tx.speed_px_per_s = 10'000.0;
  tx.bits = {1, 0};
  tx.bit_period_us = 50.0;
  src.add(tx);
  return src;
}

EmulatorConfig signal_only(EmulatorConfig c) {
  c.pixel.leak_rate_hz = 0.0;
  c.pixel.shot_rate_dark_hz = 0.0;
  c.pixel.shot_rate_bright_hz = 0.0;
  c.pixel.hot_pixel_fraction = 0.0;
  return c;
}

template <class Emulator>
void run_chunks(benchmark::State& state, Emulator& emu, evlink::TimeUs chunk_us) {
  std::uint64_t events = 0;
  std::uint64_t sim_us = 0;
  for (auto _ : state) {
    emu.generate(emu.now() + chunk_us, [&](const OutputWindow& w) {
      events += w.events.size();
      benchmark::DoNotOptimize(w.events.data());
    });
    sim_us += static_cast<std::uint64_t>(chunk_us);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
  state.counters["sim_us"] = benchmark::Counter(static_cast<double>(sim_us), benchmark::Counter::kIsRate);
  // Real-time factor per CPU second of the emulator thread (Google Benchmark's rates are per CPU
  // second): the figure to read on a loaded machine.
  state.counters["rtf"] = benchmark::Counter(static_cast<double>(sim_us) * 1e-6, benchmark::Counter::kIsRate);
  state.counters["events_per_sim_s"] = static_cast<double>(events) / (static_cast<double>(sim_us) * 1e-6);
}

void bm_sparse_vs_dense_sparse(benchmark::State& state) {
  const SyntheticSource src = crossing_scene();
  SparseEmulator emu(signal_only(EmulatorConfig::evk4()), src);
  run_chunks(state, emu, 10'000);
}
BENCHMARK(bm_sparse_vs_dense_sparse)->Unit(benchmark::kMillisecond);

void bm_sparse_vs_dense_dense_1us(benchmark::State& state) {
  const SyntheticSource src = crossing_scene();
  DenseEmulator emu(signal_only(EmulatorConfig::evk4()), src, Region{0, 0, 128, 64}, 1.0);
  run_chunks(state, emu, 1'000);
}
BENCHMARK(bm_sparse_vs_dense_dense_1us)->Unit(benchmark::kMillisecond);

void bm_hardest_case(benchmark::State& state) {
  const double sigma = static_cast<double>(state.range(0)) / 10.0;
  const bool noise = state.range(1) != 0;
  const SyntheticSource src = hardest_scene(sigma);
  const EmulatorConfig cfg = noise ? EmulatorConfig::evk4() : signal_only(EmulatorConfig::evk4());
  SparseEmulator emu(cfg, src);
  run_chunks(state, emu, 100'000);
}
// args: σ×10 (px), background noise on/off
BENCHMARK(bm_hardest_case)->Args({15, 1})->Args({15, 0})->Args({30, 1})->Unit(benchmark::kMillisecond);

evlink::sim::Scenario paper_disk_10k(double duration_us) {
  evlink::sim::Scenario s =
      evlink::sim::load_scenario(std::filesystem::path(EVLINK_SOURCE_DIR) / "scenarios/paper/disk.yaml");
  s.duration_us = static_cast<evlink::TimeUs>(duration_us);
  s.transmitters.at(0).bit_rate_hz = 10'000.0;
  std::get<evlink::sim::CircularMotionConfig>(s.transmitters.at(0).motion).speed_px_s = 10'000.0;
  return s;
}

void bm_paper_disk_10k(benchmark::State& state) {
  const evlink::sim::Scene scene(paper_disk_10k(60e6));
  const evlink::sim::SceneSource src(scene);
  EmulatorConfig cfg = EmulatorConfig::evk4();
  // arg 1: the documented speed option max_ramp_relaxation = 0.2 (2 µs ramps as steps, ≈ 2 % fewer
  // signal events); arg 0: exact (the default config)
  if (state.range(0) == 1) cfg.max_ramp_relaxation = 0.2;
  if (state.range(0) == 2) cfg = signal_only(cfg);
  SparseEmulator emu(cfg, src);
  run_chunks(state, emu, 100'000);
}
BENCHMARK(bm_paper_disk_10k)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The array's background noise alone: 1280×720 at 1 lux (disk.yaml's backdrop), no transmitter;
// evk4 gives ≈ 2.8 M shot-noise events/s there. Items per second = noise events per CPU second.
void bm_noise_only(benchmark::State& state) {
  const SyntheticSource src(evlink::kEvk4Geometry, 1.0);
  SparseEmulator emu(EmulatorConfig::evk4(), src);
  run_chunks(state, emu, 100'000);
}
BENCHMARK(bm_noise_only)->Unit(benchmark::kMillisecond);

// Camera ego-motion: scenarios/paper/ego_motion.yaml (1280×720, 15°/s pan and 0.2 m/s drift before a
// textured wall) through make_emulator → KeyframeEmulator; every pixel is integrated per key frame.
void bm_ego_motion_keyframe(benchmark::State& state) {
  evlink::sim::Scenario s =
      evlink::sim::load_scenario(std::filesystem::path(EVLINK_SOURCE_DIR) / "scenarios/paper/ego_motion.yaml");
  s.duration_us = 2'000'000;
  s.render.max_aperture_samples = 2;  // the reference image is rendered once, at set-up
  const evlink::sim::Scene scene(s);
  const evlink::sim::SceneSource src(scene);
  const std::unique_ptr<EventEmulator> emu = make_emulator(EmulatorConfig::evk4(), src);
  state.counters["keyframes_per_ms"] =
      static_cast<double>(dynamic_cast<const KeyframeEmulator&>(*emu).keyframes_per_window());
  run_chunks(state, *emu, 10'000);
}
BENCHMARK(bm_ego_motion_keyframe)->Unit(benchmark::kMillisecond);

struct PaperDiskSource {
  evlink::sim::Scene scene;
  evlink::sim::SceneSource source;
  explicit PaperDiskSource(double duration_us) : scene(paper_disk_10k(duration_us)), source(scene) {}
};
const IrradianceSource& as_source(const SyntheticSource& s) { return s; }
const IrradianceSource& as_source(const PaperDiskSource& s) { return s.source; }

/// Runs one case for `seconds` of simulated time and prints timings and counts (for RSS checks).
template <class MakeSource>
int run_for(const char* name, double seconds, MakeSource make_source) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto src = make_source();
  SparseEmulator emu(EmulatorConfig::evk4(), as_source(*src));
  const auto t1 = std::chrono::steady_clock::now();
  const std::clock_t c1 = std::clock();
  std::uint64_t events = 0;
  const auto end_us = static_cast<evlink::TimeUs>(seconds * 1e6);
  emu.generate(end_us - end_us % 1000, [&](const OutputWindow& w) { events += w.events.size(); });
  const auto t2 = std::chrono::steady_clock::now();
  const double cpu_s = static_cast<double>(std::clock() - c1) / CLOCKS_PER_SEC;
  const double build_s = std::chrono::duration<double>(t1 - t0).count();
  const double run_s = std::chrono::duration<double>(t2 - t1).count();
  const EmulatorStats& st = emu.stats();
  std::printf("%s, %.0f s simulated: setup %.2f s, run %.2f s wall / %.2f s CPU, real-time factor %.1f (CPU)\n", name,
              seconds, build_s, run_s, cpu_s, seconds / cpu_s);
  std::printf("pixel steps %llu (%.0f /s)\n", static_cast<unsigned long long>(st.steps),
              static_cast<double>(st.steps) / seconds);
  std::printf("events %llu (%.0f /s): signal %llu, leak %llu, shot %llu, hot %llu; largest window %llu\n",
              static_cast<unsigned long long>(events), static_cast<double>(events) / seconds,
              static_cast<unsigned long long>(st.emitted[0]), static_cast<unsigned long long>(st.emitted[1]),
              static_cast<unsigned long long>(st.emitted[2]), static_cast<unsigned long long>(st.emitted[3]),
              static_cast<unsigned long long>(st.max_window_events));
  std::printf("pixels with stored state %zu of %zu (%.1f MB of it)\n", emu.stored_pixels(),
              static_cast<std::size_t>(as_source(*src).geometry().width) * as_source(*src).geometry().height, static_cast<double>(emu.stored_pixels()) * 88e-6);
  return 0;
}

/// Hashes of every delivered event (stamp, pixel, polarity, label): one in delivery order and one
/// of each window's events sorted canonically (insensitive to the order of events that share a µs
/// stamp), plus the counts, for checking that an optimisation leaves the output unchanged.
template <class Emulator>
void print_digest(const char* name, Emulator& emu, evlink::TimeUs end_us) {
  std::uint64_t ordered = 0x243f6a8885a308d3ULL;
  std::uint64_t canonical = ordered;
  std::uint64_t n = 0;
  std::vector<std::uint64_t> words;
  emu.generate(end_us, [&](const OutputWindow& w) {
    words.clear();
    for (std::size_t i = 0; i < w.events.size(); ++i) {
      const evlink::Event& e = w.events[i];
      const std::uint64_t word = (static_cast<std::uint64_t>(e.t) << 24) ^ (static_cast<std::uint64_t>(e.y) << 13) ^
                                 (static_cast<std::uint64_t>(e.x) << 2) ^ (static_cast<std::uint64_t>(e.p > 0) << 1) ^
                                 (static_cast<std::uint64_t>(w.kinds[i]) << 60);
      ordered = mix64(ordered ^ word);
      words.push_back(word);
      ++n;
    }
    std::sort(words.begin(), words.end());
    for (std::uint64_t word : words) canonical = mix64(canonical ^ word);
  });
  const EmulatorStats& st = emu.stats();
  std::printf("%-22s %6.3f s: %9llu events (signal %llu, leak %llu, shot %llu, hot %llu; noise blind %llu) "
              "ordered %016llx canonical %016llx\n",
              name, static_cast<double>(end_us) * 1e-6, static_cast<unsigned long long>(n),
              static_cast<unsigned long long>(st.emitted[0]), static_cast<unsigned long long>(st.emitted[1]),
              static_cast<unsigned long long>(st.emitted[2]), static_cast<unsigned long long>(st.emitted[3]),
              static_cast<unsigned long long>(st.noise_blind), static_cast<unsigned long long>(ordered),
              static_cast<unsigned long long>(canonical));
}

int run_digest(double seconds) {
  const auto end_us = static_cast<evlink::TimeUs>(seconds * 1e6) / 1000 * 1000;
  {
    const SyntheticSource src = hardest_scene(1.5);
    SparseEmulator emu(EmulatorConfig::evk4(), src);
    print_digest("hardest_case/15/1", emu, end_us);
  }
  {
    const evlink::sim::Scene scene(paper_disk_10k(60e6));
    const evlink::sim::SceneSource src(scene);
    SparseEmulator emu(EmulatorConfig::evk4(), src);
    print_digest("paper_disk_10k", emu, end_us);
  }
  {
    const SyntheticSource src = crossing_scene();
    SparseEmulator emu(signal_only(EmulatorConfig::evk4()), src);
    print_digest("sparse_vs_dense_sparse", emu, end_us);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string flag = "--emulator_run_seconds=";
  const std::string digest = "--emulator_digest_seconds=";
  const std::string paper = "--emulator_run_paper_seconds=";
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], flag.c_str(), flag.size()) == 0) {
      const double seconds = std::atof(argv[i] + flag.size());
      return run_for("hardest case (synthetic)", seconds, [] { return std::make_unique<SyntheticSource>(hardest_scene(1.5)); });
    }
    if (std::strncmp(argv[i], paper.c_str(), paper.size()) == 0) {
      const double seconds = std::atof(argv[i] + paper.size());
      return run_for("paper disk 10k", seconds, [&] { return std::make_unique<PaperDiskSource>(seconds * 1e6 + 1e6); });
    }
    if (std::strncmp(argv[i], digest.c_str(), digest.size()) == 0) {
      return run_digest(std::atof(argv[i] + digest.size()));
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
