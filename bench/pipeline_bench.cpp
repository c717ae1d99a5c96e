// Whole receiver pipeline (packets → spatial filter → tracker → region events → OOK decoder),
// single-threaded, on the same synthetic streams for each tracker: a blinking LED blob (100 events
// per edge) moving at 2000 px/s on the paper's 610 px disk, with 30 kev/s of background noise over
// the array, at 1, 2.5, 5 and 10 kbit/s. Items = input events, so items/s is the input event rate the
// pipeline sustains on one core (construction, done once at start-up, is not timed).
#include <benchmark/benchmark.h>

#include <map>
#include <optional>
#include <vector>

#include "evlink/estimator/framing.hpp"
#include "evlink/estimator/pipeline.hpp"
#include "testing/blob_generator.hpp"

namespace {

using evlink::Event;
using evlink::estimator::Pipeline;
using evlink::estimator::PipelineConfig;
using evlink::estimator::TrackerKind;

const std::vector<Event>& stream_for(double bit_rate_hz) {
  static std::map<double, std::vector<Event>> cache;
  auto it = cache.find(bit_rate_hz);
  if (it != cache.end()) return it->second;
  evlink::testing::BlobSpec spec;
  spec.seed = 42;
  spec.path = evlink::testing::BlobPath::kCircle;
  spec.radius_px = 305;
  spec.speed_px_per_s = 2000;
  spec.bit_rate_hz = bit_rate_hz;
  spec.events_per_edge = 100;
  spec.noise_rate_hz = 30000;
  spec.noise_halfwidth_px = 700;  // covers the whole 1280×720 array around the disk centre
  const std::vector<std::uint8_t> bits =
      evlink::estimator::encode_message("The farthest known star ever observed from Earth is called Earendel.",
                                        evlink::estimator::FrameFormat::kUart7E2MsbFirst, 20, 0);
  spec.bits.assign(bits.begin(), bits.end());
  spec.duration_us = 400'000;
  return cache.emplace(bit_rate_hz, evlink::testing::generate_blob_events(spec).events).first->second;
}

void bm_pipeline(benchmark::State& state, TrackerKind kind) {
  const double rate = static_cast<double>(state.range(0));
  const std::vector<Event>& events = stream_for(rate);
  PipelineConfig c;
  c.tracker = kind;
  c.decoder.bit_rate_hz = rate;
  c.keep_packet_records = false;
  std::size_t chars = 0;
  std::optional<Pipeline> p;
  for (auto _ : state) {
    // Construction allocates the per-pixel tables once (tens of MB) and destruction frees them; a
    // receiver does both once, at start-up and shut-down, so neither is timed.
    state.PauseTiming();
    p.reset();
    p.emplace(c);
    state.ResumeTiming();
    p->accept(events);
    p->finish();
    chars = p->chars().size();
    benchmark::DoNotOptimize(chars);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(events.size()));
  state.counters["events"] = static_cast<double>(events.size());
  state.counters["chars"] = static_cast<double>(chars);
}

}  // namespace

BENCHMARK_CAPTURE(bm_pipeline, gaukf, TrackerKind::kGaUkf)->Arg(1000)->Arg(2500)->Arg(5000)->Arg(10000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(bm_pipeline, ekf, TrackerKind::kEkf)->Arg(1000)->Arg(2500)->Arg(5000)->Arg(10000)
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
