// Sweeps: grid expansion, stable ids, ranges, cases, invalid runs.
#include "evlink/sim/sweep.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "testing/shared_data.hpp"

namespace evlink::sim {
namespace {

namespace fs = std::filesystem;

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

const char* const kBase = R"(schema: 1
duration_us: 10000
transmitters:
  - message: "hi"
    motion: {type: circular, speed_px_s: 3000, range_m: 1}
)";

TEST(Sweep, PaperDiskSweepIsTheSpeedTable) {
  // 5 speeds × 3 bit rates × 3 seeds, the last axis varying fastest.
  const Sweep s = load_sweep(fs::path(EVLINK_SOURCE_DIR) / "scenarios/paper/disk_sweep.yaml");
  ASSERT_EQ(s.runs.size(), 45u);
  std::set<std::string> ids;
  for (const SweepRun& r : s.runs) ids.insert(r.id);
  EXPECT_EQ(ids.size(), 45u);
  EXPECT_EQ(s.runs.front().id, "disk_speed_vs_bit_rate/speed_px_s=1500,1khz,seed=11");
  EXPECT_EQ(s.runs.back().id, "disk_speed_vs_bit_rate/speed_px_s=10000,10khz,seed=13");
  EXPECT_EQ(s.runs[0].scenario.seed, 11u);
  EXPECT_EQ(s.runs[1].scenario.seed, 12u);
  const Scenario& last = s.runs.back().scenario;
  EXPECT_DOUBLE_EQ(std::get<CircularMotionConfig>(last.transmitters[0].motion).speed_px_s, 10000.0);
  EXPECT_DOUBLE_EQ(last.transmitters[0].bit_rate_hz, 10000.0);
  EXPECT_EQ(last.duration_us, 125000);
  EXPECT_EQ(last.seed, 13u);
}

TEST(Sweep, PaperRangeSweepCoversTwoToSixtyMetres) {
  // 9 ranges × 5 LED cases × 3 seeds.
  const Sweep s = load_sweep(fs::path(EVLINK_SOURCE_DIR) / "scenarios/paper/range_sweep.yaml");
  ASSERT_EQ(s.runs.size(), 9u * 5u * 3u);
  const Scenario& far_bright = s.runs[8 * 5 * 3].scenario;
  EXPECT_EQ(far_bright.transmitters[0].led.type, LedType::kBright);
  EXPECT_DOUBLE_EQ(std::get<HandheldMotionConfig>(far_bright.transmitters[0].motion).range_m, 60.0);
}

TEST(Sweep, RangesCasesAndStableIds) {
  const fs::path dir = evlink::testing::temp_dir("sweep");
  write(dir, "base.yaml", kBase);
  const fs::path sw = write(dir, "s.yaml", R"(schema: 1
sweep: grid
base: base.yaml
set: {duration_us: 20000}
axes:
  - key: range_m
    range: {from: 2, to: 3, step: 0.5}
  - key: camera.f_number
    range: {from: 2.8, to: 8, count: 3}
  - name: led
    cases:
      - {name: dim, set: {led: normal}}
      - {name: strong, set: {led: bright, bit_rate_hz: 1000}}
)");
  const Sweep s = load_sweep(sw);
  ASSERT_EQ(s.runs.size(), 3u * 3u * 2u);
  EXPECT_EQ(s.runs[0].id, "grid/range_m=2,f_number=2.8,dim");
  EXPECT_EQ(s.runs[17].id, "grid/range_m=3,f_number=8,strong");
  EXPECT_EQ(s.runs[17].scenario.duration_us, 20000);
  EXPECT_DOUBLE_EQ(s.runs[17].scenario.transmitters[0].bit_rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(s.runs[3].scenario.camera.intrinsics.f_number, 5.4);
  // The same run keeps its id when another value is added to an axis.
  const fs::path sw2 = write(dir, "s2.yaml", R"(schema: 1
sweep: grid
base: base.yaml
axes:
  - key: range_m
    values: [1, 2, 3]
  - key: camera.f_number
    values: [2.8, 5.4, 8]
)");
  const Sweep s2 = load_sweep(sw2);
  EXPECT_EQ(s2.runs[4].id, "grid/range_m=2,f_number=5.4");
}

TEST(Sweep, AnInvalidRunFailsTheWholeSweep) {
  const fs::path dir = evlink::testing::temp_dir("sweep");
  write(dir, "base.yaml", kBase);
  const fs::path sw = write(dir, "bad.yaml", R"(schema: 1
sweep: bad
base: base.yaml
axes:
  - key: motion.speed_px_s
    values: [1000, -1]
)");
  try {
    (void)load_sweep(sw);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("run bad/speed_px_s=-1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("px/s"), std::string::npos) << e.what();
  }
  const fs::path typo = write(dir, "typo.yaml", "schema: 1\nsweep: t\nbase: base.yaml\naxis: []\n");
  try {
    (void)load_sweep(typo);
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.line(), 4);
    EXPECT_NE(std::string(e.what()).find("did you mean 'axes'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evlink::sim
