// Throughput of the first estimator stages, as events/s (items/s):
//   - GridSpatialFilter on 4 ms packets, with and without the tracker's ROI, on two mixes:
//     "led_mix"     the paper's operating point, about 30k ev/s in and 1–2k out: 28k ev/s uniform
//                   noise plus a small faint LED (4 px, 1 kHz, ~1.6k ev/s, moving 50 px/s);
//     "dense_noise" 5M ev/s of uniform noise (20k events per packet; every cell active);
//   - GridSpatialFilter on one packet of 2^10 … 2^20 dense events;
//   - Acquisition (accept + detect per packet) on both mixes.
// Inputs are generated once, outside the timed loops.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <vector>

#include "evlink/estimator/acquisition.hpp"
#include "evlink/estimator/grid_filter.hpp"
#include "testing/blink_generator.hpp"

namespace {

using evlink::EventSpan;
using evlink::TimeUs;
using evlink::estimator::Acquisition;
using evlink::estimator::GridSpatialFilter;
using evlink::estimator::RegionOfInterest;

constexpr TimeUs kPacketUs = 4'000;

struct Scene {
  evlink::testing::LabelledStream stream;
  std::vector<std::size_t> bounds;     ///< packet starts + end
  std::vector<RegionOfInterest> rois;  ///< the true LED disc at each packet's middle (a perfect tracker)
  [[nodiscard]] std::size_t packets() const { return bounds.size() - 1; }
  [[nodiscard]] EventSpan packet(std::size_t i) const {
    return {stream.events.data() + bounds[i], bounds[i + 1] - bounds[i]};
  }
};

Scene make_scene(double noise_hz, bool with_led, TimeUs duration) {
  Scene s;
  evlink::testing::BlinkingBlob led;
  led.x0_px = 400.5;
  led.y0_px = 300.5;
  led.vx_px_per_s = 40;
  led.vy_px_per_s = 30;
  led.radius_px = 1.2;
  led.blink_hz = 1000;
  led.p_fire = 0.2;
  led.max_events_per_edge = 1;
  if (with_led) evlink::testing::add_blinking_blob(s.stream, led, evlink::kEvk4Geometry, 0, duration, 1);
  evlink::testing::add_uniform_noise(s.stream, evlink::kEvk4Geometry, noise_hz, 0, duration, 2);
  s.stream.sort_by_time();
  s.bounds = evlink::testing::packet_bounds(s.stream.events, 0, duration, kPacketUs);
  for (std::size_t i = 0; i < s.packets(); ++i) {
    const TimeUs mid = static_cast<TimeUs>(i) * kPacketUs + kPacketUs / 2;
    s.rois.push_back({led.x_at(mid, 0), led.y_at(mid, 0), led.radius_px + 2.0});
  }
  return s;
}

const Scene& led_mix() {
  static const Scene s = make_scene(28'000, true, 1'000'000);
  return s;
}

const Scene& dense_noise() {
  static const Scene s = make_scene(5'000'000, false, 200'000);
  return s;
}

void bm_grid_filter(benchmark::State& state, const Scene& (*scene_of)(), bool with_roi) {
  const Scene& scene = scene_of();
  GridSpatialFilter filter({});
  for (auto _ : state) {
    for (std::size_t i = 0; i < scene.packets(); ++i) {
      filter.accept(scene.packet(i), with_roi ? &scene.rois[i] : nullptr);
      benchmark::DoNotOptimize(filter.generate().data());
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(scene.stream.events.size()));
  const auto& totals = filter.totals();
  state.counters["kept_pct"] = 100.0 * (1.0 - totals.reduction());
  state.counters["ev_per_packet"] =
      static_cast<double>(scene.stream.events.size()) / static_cast<double>(scene.packets());
}
BENCHMARK_CAPTURE(bm_grid_filter, led_mix_no_roi, led_mix, false);
BENCHMARK_CAPTURE(bm_grid_filter, led_mix_roi, led_mix, true);
BENCHMARK_CAPTURE(bm_grid_filter, dense_noise_no_roi, dense_noise, false);
BENCHMARK_CAPTURE(bm_grid_filter, dense_noise_roi, dense_noise, true);

void bm_grid_filter_packet_size(benchmark::State& state) {
  const Scene& scene = dense_noise();
  const auto n = std::min<std::size_t>(static_cast<std::size_t>(state.range(0)), scene.stream.events.size());
  const EventSpan packet(scene.stream.events.data(), n);
  GridSpatialFilter::Config c;
  c.output_capacity_events = n;
  GridSpatialFilter filter(c);
  for (auto _ : state) {
    filter.accept(packet);
    benchmark::DoNotOptimize(filter.generate().data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(n));
}
BENCHMARK(bm_grid_filter_packet_size)->RangeMultiplier(8)->Range(1 << 10, 1 << 20);

void bm_acquisition(benchmark::State& state, const Scene& (*scene_of)()) {
  const Scene& scene = scene_of();
  Acquisition acq({});
  std::size_t detections = 0;
  for (auto _ : state) {
    acq.reset();  // each iteration replays the scene from t = 0
    for (std::size_t i = 0; i < scene.packets(); ++i) {
      acq.accept(scene.packet(i));
      detections += acq.detect().has_value() ? 1 : 0;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(scene.stream.events.size()));
  state.counters["detect_pct"] =
      100.0 * static_cast<double>(detections) / static_cast<double>(state.iterations() * scene.packets());
}
BENCHMARK_CAPTURE(bm_acquisition, led_mix, led_mix);
BENCHMARK_CAPTURE(bm_acquisition, dense_noise, dense_noise);

}  // namespace

BENCHMARK_MAIN();
