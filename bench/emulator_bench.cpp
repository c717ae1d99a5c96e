// Event emulator benchmarks. Items = events delivered; "sim_us" = simulated µs per wall second,
// so real-time factor = sim_us / 1e6.
//
//  bm_sparse_vs_dense_*   the same scene (128×64 px, a 10 kHz square-wave LED circling at
//                         4000 px/s) by the sparse emulator and by the dense reference at 1 µs
//                         frames: the ratio of their sim_us is the speed-up of sparsity.
//  bm_hardest_case/*      the paper's hardest case with an analytic LED: 1280×720, LED on a
//                         spinning disk (circle of diameter 610 px) at 10,000 px/s, 10 kHz square
//                         wave, evk4 preset with background noise over the whole array.
//  bm_paper_disk_10k      the same through the scenario layer: scenarios/paper/disk.yaml at
//                         10,000 px/s and 10 kbit/s (rendered footprint stencils, 2 µs ramps),
//                         via sim::SceneSource.
//
// Extra mode for the memory check (no Google Benchmark):
//   emulator_bench --emulator_run_seconds=60    runs the hardest case for 60 simulated seconds and
//                                               prints wall time, real-time factor and events;
//                                               measure its RSS with /usr/bin/time -v.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <filesystem>

#include "evlink/sim/emulator/dense_emulator.hpp"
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
  SparseEmulator emu(EmulatorConfig::evk4(), src);
  run_chunks(state, emu, 100'000);
}
BENCHMARK(bm_paper_disk_10k)->Unit(benchmark::kMillisecond);

int run_for(double seconds) {
  const SyntheticSource src = hardest_scene(1.5);
  const auto t0 = std::chrono::steady_clock::now();
  SparseEmulator emu(EmulatorConfig::evk4(), src);
  const auto t1 = std::chrono::steady_clock::now();
  std::uint64_t events = 0;
  const auto end_us = static_cast<evlink::TimeUs>(seconds * 1e6);
  emu.generate(end_us - end_us % 1000, [&](const OutputWindow& w) { events += w.events.size(); });
  const auto t2 = std::chrono::steady_clock::now();
  const double build_s = std::chrono::duration<double>(t1 - t0).count();
  const double run_s = std::chrono::duration<double>(t2 - t1).count();
  const EmulatorStats& st = emu.stats();
  std::printf("hardest case, %.0f s simulated: setup %.2f s, run %.2f s wall, real-time factor %.1f\n", seconds,
              build_s, run_s, seconds / run_s);
  std::printf("events %llu (%.0f /s): signal %llu, leak %llu, shot %llu, hot %llu; largest window %llu\n",
              static_cast<unsigned long long>(events), static_cast<double>(events) / seconds,
              static_cast<unsigned long long>(st.emitted[0]), static_cast<unsigned long long>(st.emitted[1]),
              static_cast<unsigned long long>(st.emitted[2]), static_cast<unsigned long long>(st.emitted[3]),
              static_cast<unsigned long long>(st.max_window_events));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string flag = "--emulator_run_seconds=";
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], flag.c_str(), flag.size()) == 0) return run_for(std::atof(argv[i] + flag.size()));
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
