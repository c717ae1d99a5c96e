#include "testing/generators.hpp"

#include <algorithm>
#include <random>

namespace evlink::testing {

std::vector<Event> random_stream(const StreamSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int w = spec.geometry.width;
  const int h = spec.geometry.height;
  std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1);
  std::uniform_int_distribution<TimeUs> ustep(1, std::max<TimeUs>(1, spec.max_step_us));
  std::uniform_int_distribution<TimeUs> ugap(1, std::max<TimeUs>(1, spec.max_gap_us));
  std::uniform_int_distribution<int> urun(2, 40);

  std::vector<Event> out;
  out.reserve(spec.count);
  TimeUs t = spec.t0;
  while (out.size() < spec.count) {
    if (!out.empty() && u01(rng) >= spec.p_same_time) {
      t += (u01(rng) < spec.p_gap) ? ugap(rng) : ustep(rng);
    }
    int x = ux(rng);
    int y = uy(rng);
    if (u01(rng) < spec.p_border) {
      switch (static_cast<int>(u01(rng) * 4)) {
        case 0: x = 0; break;
        case 1: x = w - 1; break;
        case 2: y = 0; break;
        default: y = h - 1; break;
      }
    }
    const int p = u01(rng) < 0.5 ? 1 : 0;
    if (u01(rng) < spec.p_run) {
      const int len = std::min(urun(rng), w - x);
      for (int i = 0; i < len && out.size() < spec.count; ++i) {
        // Runs have gaps, as real vectors do (valid masks are not all ones).
        if (i > 0 && u01(rng) < 0.25) continue;
        out.push_back(make_event(t, static_cast<std::uint16_t>(x + i), static_cast<std::uint16_t>(y), p));
      }
    } else {
      out.push_back(make_event(t, static_cast<std::uint16_t>(x), static_cast<std::uint16_t>(y), p));
    }
  }
  return out;
}

std::vector<TriggerEvent> random_triggers(std::uint64_t seed, std::size_t count, TimeUs t_begin,
                                          TimeUs t_end) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<TimeUs> ut(t_begin, t_end);
  std::vector<TriggerEvent> out(count);
  for (auto& tr : out) tr.t = ut(rng);
  std::sort(out.begin(), out.end(), [](const TriggerEvent& a, const TriggerEvent& b) { return a.t < b.t; });
  for (std::size_t i = 0; i < count; ++i) {
    out[i].p = static_cast<std::int16_t>(i % 2 == 0 ? 1 : 0);
    out[i].id = static_cast<std::int16_t>((i / 2) % 2);
  }
  return out;
}

}  // namespace evlink::testing
