// Processing time per 4 ms packet of the trackers (the seed paper's processing-time figure,
// GA-UKF against the per-event EKF of Wang et al.): the same synthetic packets of a blinking LED
// moving on a 610 px circle at 3000 px/s, at bit rates of 1, 2.5, 5 and 10 kb/s with an edge every
// bit and ~100 events per edge (as in the Wang et al. recordings: 54–175 events per bit), plus
// 2000 background events/s near the blob. Each packet's accept() is timed with steady_clock; the
// reported time is the sum over the stream's packets (manual time), and the counters give the
// mean, p50, p99 and maximum per packet (µs) and the mean events per packet. On a shared machine
// the wall-clock tail includes preemption, so the same percentiles of the thread's CPU time per
// packet (CLOCK_THREAD_CPUTIME_ID, about 0.3 µs of call overhead) are reported as cpu_*. CPU time
// still carries the interrupts the thread absorbs (the 250 Hz timer tick, ~15–20 µs on this VM,
// hits ~0.7 % of 28 µs packets), so floor_* gives the percentiles over packets of each packet's
// smallest CPU time over all iterations: the cost of the packet itself. floor_p99 ≈ floor_p50 says
// the tracker has no data-dependent tail; p99 − floor_p99 is the machine's.
//
// bm_side_by_side runs both on the same packets, interleaved, and reports the EKF/GA-UKF ratios.
//
//   ./build/bench/tracker_bench --benchmark_counters_tabular=true
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <time.h>

#include <benchmark/benchmark.h>

#include "evlink/estimator/ekf_tracker.hpp"
#include "evlink/estimator/ga_ukf.hpp"
#include "testing/blob_generator.hpp"

namespace {

using evlink::TimeUs;
using evlink::estimator::BlobEstimate;
using evlink::testing::BlobPacket;
using evlink::testing::BlobPath;
using evlink::testing::BlobSpec;
using evlink::testing::BlobStream;

constexpr TimeUs kPacketUs = 4000;

double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

// Sorted samples → mean, p50, p99 and max into counters prefixed by prefix.
void percentile_counters(benchmark::State& state, std::vector<double>& v, const char* prefix) {
  std::sort(v.begin(), v.end());
  const auto at = [&v](double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]; };
  double sum = 0.0;
  for (const double x : v) sum += x;
  const std::string p(prefix);
  state.counters[p + "us_per_packet"] = sum / static_cast<double>(v.size());
  state.counters[p + "p50_us"] = at(0.50);
  state.counters[p + "p99_us"] = at(0.99);
  state.counters[p + "max_us"] = v.back();
}

BlobSpec circle_spec(double bit_rate_hz) {
  BlobSpec s;
  s.seed = 2024;
  s.path = BlobPath::kCircle;
  s.radius_px = 305.0;
  s.speed_px_per_s = 3000.0;
  s.bit_rate_hz = bit_rate_hz;
  s.events_per_edge = 100.0;
  s.duration_us = 400'000;
  return s;
}

BlobEstimate initial_of(const BlobSpec& spec) {
  const evlink::testing::BlobTruth g = evlink::testing::blob_truth(spec, spec.t0);
  BlobEstimate e;
  e.t = spec.t0;
  e.x = g.x;
  e.y = g.y;
  e.vx = g.vx;
  e.vy = g.vy;
  e.semi_major = g.semi_major;
  e.semi_minor = g.semi_minor;
  e.valid = true;
  return e;
}

template <class TrackerT>
void run_packets(benchmark::State& state, TrackerT& tracker) {
  const BlobSpec spec = circle_spec(static_cast<double>(state.range(0)));
  const BlobStream stream = evlink::testing::generate_blob_events(spec);
  const std::vector<BlobPacket> packets =
      evlink::testing::split_packets(stream.events, spec.t0, spec.t0 + spec.duration_us, kPacketUs);
  const BlobEstimate init = initial_of(spec);
  std::vector<double> per_packet_us;
  std::vector<double> cpu_per_packet_us;
  per_packet_us.reserve(packets.size() * 16);
  cpu_per_packet_us.reserve(packets.size() * 16);
  std::vector<double> min_cpu_us(packets.size(), 1e300);
  std::uint64_t events = 0;
  for (auto _ : state) {
    tracker.reset(init);
    double total_s = 0.0;
    for (std::size_t i = 0; i < packets.size(); ++i) {
      const BlobPacket& p = packets[i];
      const double c0 = thread_cpu_us();
      const auto t0 = std::chrono::steady_clock::now();
      tracker.accept(p.events, p.t_end);
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = thread_cpu_us();
      const double s = std::chrono::duration<double>(t1 - t0).count();
      total_s += s;
      per_packet_us.push_back(s * 1e6);
      cpu_per_packet_us.push_back(c1 - c0);
      min_cpu_us[i] = std::min(min_cpu_us[i], c1 - c0);
      events += p.events.size();
    }
    benchmark::DoNotOptimize(tracker.estimate());
    state.SetIterationTime(total_s);
  }
  percentile_counters(state, per_packet_us, "");
  percentile_counters(state, cpu_per_packet_us, "cpu_");
  percentile_counters(state, min_cpu_us, "floor_");
  state.counters["events_per_packet"] =
      static_cast<double>(stream.events.size()) / static_cast<double>(packets.size());
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
}

void bm_gaukf_packets(benchmark::State& state) {
  evlink::estimator::GaUkf tracker;
  run_packets(state, tracker);
}

void bm_ekf_packets(benchmark::State& state) {
  // spin-dot P0/Q so that the EKF keeps the 3000 px/s blob in its gate (the per-event cost does
  // not depend on the configuration, but the number of associated events does).
  evlink::estimator::EkfTracker tracker(evlink::estimator::EkfTrackerConfig::spin_dot());
  run_packets(state, tracker);
}

// The paper's comparison in one benchmark: both trackers on the same packets, interleaved packet by
// packet (so machine noise hits both alike), reporting each one's p50/p99/max CPU time per packet
// and the EKF/GA-UKF ratios of the medians and of the 99th percentiles.
void bm_side_by_side(benchmark::State& state) {
  const BlobSpec spec = circle_spec(static_cast<double>(state.range(0)));
  const BlobStream stream = evlink::testing::generate_blob_events(spec);
  const std::vector<BlobPacket> packets =
      evlink::testing::split_packets(stream.events, spec.t0, spec.t0 + spec.duration_us, kPacketUs);
  const BlobEstimate init = initial_of(spec);
  evlink::estimator::GaUkf ga;
  evlink::estimator::EkfTracker ekf(evlink::estimator::EkfTrackerConfig::spin_dot());
  std::vector<double> ga_us;
  std::vector<double> ekf_us;
  std::uint64_t events = 0;
  for (auto _ : state) {
    ga.reset(init);
    ekf.reset(init);
    for (const BlobPacket& p : packets) {
      const double c0 = thread_cpu_us();
      ga.accept(p.events, p.t_end);
      const double c1 = thread_cpu_us();
      ekf.accept(p.events, p.t_end);
      const double c2 = thread_cpu_us();
      ga_us.push_back(c1 - c0);
      ekf_us.push_back(c2 - c1);
      events += p.events.size();
    }
    benchmark::DoNotOptimize(ga.estimate());
    benchmark::DoNotOptimize(ekf.estimate());
  }
  percentile_counters(state, ga_us, "gaukf_");
  percentile_counters(state, ekf_us, "ekf_");
  state.counters["ratio_p50"] = state.counters["ekf_p50_us"].value / state.counters["gaukf_p50_us"].value;
  state.counters["ratio_p99"] = state.counters["ekf_p99_us"].value / state.counters["gaukf_p99_us"].value;
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
}

// One packet of ~10^6 events (1000 edges × 1000 events in 4 ms) through the GA-UKF.
void bm_gaukf_burst(benchmark::State& state) {
  BlobSpec spec;
  spec.speed_px_per_s = 0.0;
  spec.x0 = 640;
  spec.y0 = 360;
  spec.duration_us = 4000;
  spec.bit_rate_hz = 250'000.0;
  spec.events_per_edge = 1000.0;
  spec.edge_latency_us = 1.0;
  const BlobStream stream = evlink::testing::generate_blob_events(spec);
  const BlobEstimate init = initial_of(spec);
  evlink::estimator::GaUkf tracker;
  for (auto _ : state) {
    tracker.reset(init);
    tracker.accept(stream.events, spec.duration_us - 1);
    benchmark::DoNotOptimize(tracker.estimate());
  }
  state.counters["events_per_packet"] = static_cast<double>(stream.events.size());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) *
                          static_cast<std::int64_t>(stream.events.size()));
}

}  // namespace

BENCHMARK(bm_gaukf_packets)->Arg(1000)->Arg(2500)->Arg(5000)->Arg(10000)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(bm_ekf_packets)->Arg(1000)->Arg(2500)->Arg(5000)->Arg(10000)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(bm_gaukf_burst)->Unit(benchmark::kMillisecond);
BENCHMARK(bm_side_by_side)->Arg(1000)->Arg(2500)->Arg(5000)->Arg(10000)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
