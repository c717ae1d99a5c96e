#include "evlink/io/window_reader.hpp"

#include <gtest/gtest.h>

#include "evlink/core/error.hpp"
#include "evlink/io/raw.hpp"
#include "testing/generators.hpp"
#include "testing/shared_data.hpp"

namespace evlink::io {
namespace {

std::filesystem::path write_evt3(const std::vector<Event>& events, const std::vector<TriggerEvent>& triggers,
                                 const std::string& tag) {
  const std::filesystem::path path = evlink::testing::temp_dir(tag) / "stream.raw";
  auto w = open_raw_writer(path, Format::kEvt3, kEvk4Geometry);
  w->write(events);
  w->write_triggers(triggers);
  w->close();
  return path;
}

TEST(WindowReader, WindowsPartitionTheStreamExactly) {
  for (const std::uint64_t seed : {1u, 2u, 3u}) {
    evlink::testing::StreamSpec spec;
    spec.seed = seed;
    spec.count = 20000;
    spec.p_gap = 0.001;
    spec.max_gap_us = 50'000;  // gaps of many windows
    const std::vector<Event> events = evlink::testing::random_stream(spec);
    const std::filesystem::path path = write_evt3(events, {}, "window" + std::to_string(seed));
    for (const TimeUs window : {TimeUs{1}, TimeUs{4000}, TimeUs{1'000'000}}) {
      auto reader = open_raw_reader(path);
      WindowReader wr(*reader, window, 333);  // chunk size unrelated to the windows
      std::vector<Event> all, out;
      TimeUs expected_start = events.front().t;
      std::size_t windows = 0;
      while (wr.next(out)) {
        ASSERT_EQ(wr.window_start(), expected_start);
        for (const Event& e : out) {
          ASSERT_GE(e.t, wr.window_start());
          ASSERT_LT(e.t, wr.window_end());
        }
        all.insert(all.end(), out.begin(), out.end());
        expected_start += window;
        ++windows;
      }
      EXPECT_TRUE(out.empty());
      EXPECT_EQ(all, events) << "window " << window;
      const TimeUs span = events.back().t - events.front().t;
      EXPECT_EQ(windows, static_cast<std::size_t>(span / window + 1)) << "window " << window;
    }
  }
}

TEST(WindowReader, TriggersComeWithTheirWindow) {
  std::vector<Event> events;
  for (TimeUs t = 0; t < 40'000; t += 10) events.push_back(make_event(t, 5, 5, static_cast<int>(t / 10 % 2)));
  const std::vector<TriggerEvent> triggers = evlink::testing::random_triggers(4, 20, 0, 39'990);
  const std::filesystem::path path = write_evt3(events, triggers, "window_trig");
  auto reader = open_raw_reader(path);
  WindowReader wr(*reader, 4000, 100);
  std::vector<Event> out;
  std::vector<TriggerEvent> got;
  while (wr.next(out, &got)) {
    for (const TriggerEvent& tr : got) EXPECT_LT(tr.t, wr.window_end());
  }
  (void)wr.next(out, &got);
  EXPECT_EQ(got.size(), triggers.size());
}

TEST(WindowReader, EmptyStreamAndBadConfig) {
  const std::filesystem::path path = write_evt3({}, {}, "window_empty");
  auto reader = open_raw_reader(path);
  std::vector<Event> out{make_event(1, 1, 1, 1)};
  WindowReader wr(*reader, 4000);
  EXPECT_FALSE(wr.next(out));
  EXPECT_TRUE(out.empty());
  EXPECT_THROW(WindowReader(*reader, 0), ConfigError);
}

}  // namespace
}  // namespace evlink::io
