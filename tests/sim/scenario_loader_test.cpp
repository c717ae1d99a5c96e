// Scenario files: every shipped file loads; bad input gives one precise error; overrides.
#include "evlink/sim/scenario_loader.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "evlink/sim/scene.hpp"
#include "evlink/sim/sweep.hpp"
#include "testing/shared_data.hpp"

namespace evlink::sim {
namespace {

namespace fs = std::filesystem;

const fs::path kScenarios = fs::path(EVLINK_SOURCE_DIR) / "scenarios";

constexpr const char* kBase = R"(schema: 1
name: t
duration_us: 10000
transmitters:
  - led: normal
    bit_rate_hz: 5000
    message: "hi"
    motion:
      type: circular
      speed_px_s: 3000
      range_m: 1
)";

ScenarioError error_of(const std::string& yaml) {
  try {
    (void)ScenarioDocument::from_string(yaml, "test.yaml").load();
  } catch (const ScenarioError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a ScenarioError for:\n" << yaml;
  return ScenarioError("", 0, 0, "", "");
}

TEST(ScenarioLoader, EveryFileInScenariosLoads) {
  int scenarios = 0;
  int sweeps = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(kScenarios)) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    if (is_sweep_file(e.path())) {
      const Sweep s = load_sweep(e.path());
      EXPECT_FALSE(s.runs.empty());
      ++sweeps;
    } else {
      const Scenario s = load_scenario(e.path());
      const Scene scene(s);  // builds every model (motion, schedule, texture)
      EXPECT_GE(scene.transmitter_count(), 1u);
      ++scenarios;
    }
  }
  EXPECT_GE(scenarios, 10);
  EXPECT_GE(sweeps, 2);
}

TEST(ScenarioLoader, ReadsFieldsAndDefaults) {
  const Scenario s = ScenarioDocument::from_string(kBase, "t.yaml").load();
  EXPECT_EQ(s.duration_us, 10000);
  EXPECT_EQ(s.camera.intrinsics.width_px, 1280);
  EXPECT_DOUBLE_EQ(s.camera.intrinsics.principal_x_px, 639.5);  // pixel centres at integers
  ASSERT_EQ(s.transmitters.size(), 1u);
  EXPECT_EQ(s.transmitters[0].name, "tx0");
  EXPECT_EQ(s.transmitters[0].message, "hi");
  const auto& c = std::get<CircularMotionConfig>(s.transmitters[0].motion);
  EXPECT_DOUBLE_EQ(c.speed_px_s, 3000.0);
  EXPECT_DOUBLE_EQ(c.diameter_px, 610.0);
  EXPECT_DOUBLE_EQ(s.transmitters[0].led.intensity_cd, led_preset(LedType::kNormal).intensity_cd);
}

TEST(ScenarioLoader, UnknownKeyNamesLineColumnAndSuggests) {
  std::string y = kBase;
  y.replace(y.find("speed_px_s"), 10, "sped_px_s");
  const ScenarioError e = error_of(y);
  EXPECT_EQ(e.file(), "test.yaml");
  EXPECT_EQ(e.line(), 10);
  EXPECT_EQ(e.column(), 7);
  EXPECT_EQ(e.key(), "transmitters[0].motion.sped_px_s");
  EXPECT_NE(std::string(e.what()).find("did you mean 'speed_px_s'"), std::string::npos) << e.what();
  EXPECT_EQ(std::string(e.what()).rfind("test.yaml:10:7: transmitters[0].motion.sped_px_s: unknown key", 0), 0u)
      << e.what();
}

TEST(ScenarioLoader, WrongTypeSaysWhatWasExpectedWithUnit) {
  std::string y = kBase;
  y.replace(y.find("3000"), 4, "fast");
  const ScenarioError e = error_of(y);
  EXPECT_EQ(e.key(), "transmitters[0].motion.speed_px_s");
  EXPECT_EQ(e.line(), 10);
  EXPECT_EQ(e.column(), 19);
  EXPECT_NE(e.message().find("expected a number (px/s), got 'fast'"), std::string::npos) << e.what();
  const ScenarioError list = error_of(std::string(kBase) + "camera: {position_m: [1, 2]}\n");
  EXPECT_NE(list.message().find("list of 3 numbers (m)"), std::string::npos) << list.what();
}

TEST(ScenarioLoader, OutOfRangeValueNamesKeyAndUnit) {
  std::string y = kBase;
  y.replace(y.find("bit_rate_hz: 5000"), 17, "bit_rate_hz: 0.2");
  const ScenarioError e = error_of(y);
  EXPECT_EQ(e.key(), "transmitters[0].bit_rate_hz");
  EXPECT_EQ(e.line(), 6);
  EXPECT_NE(e.message().find("Hz"), std::string::npos) << e.what();
  const ScenarioError f = error_of(std::string(kBase) + "camera:\n  f_number: 100\n");
  EXPECT_EQ(f.key(), "camera.f_number");
  EXPECT_EQ(f.line(), 13);
  EXPECT_EQ(f.column(), 13);
  const ScenarioError g = error_of(std::string(kBase) + "truth: {interval_us: 500}\n");
  EXPECT_EQ(g.key(), "truth.interval_us");
  EXPECT_NE(g.message().find("µs"), std::string::npos);
}

TEST(ScenarioLoader, BadEnumAndMissingFiles) {
  std::string y = kBase;
  y.replace(y.find("led: normal"), 11, "led: brite");
  const ScenarioError e = error_of(y);
  EXPECT_EQ(e.key(), "transmitters[0].led");
  EXPECT_NE(e.message().find("did you mean 'bright'"), std::string::npos) << e.what();
  std::string m = kBase;
  m.replace(m.find("message: \"hi\""), 13, "message_file: no_such.txt");
  const ScenarioError f = error_of(m);
  EXPECT_EQ(f.key(), "transmitters[0].message_file");
  EXPECT_NE(f.message().find("not found"), std::string::npos);
  const ScenarioError t = error_of(std::string(kBase) + "background:\n  texture: {file: nope.png}\n");
  EXPECT_EQ(t.key(), "background.texture.file");
  EXPECT_EQ(t.line(), 13);
  EXPECT_THROW((void)load_scenario("/nonexistent/scenario.yaml"), ScenarioError);
}

TEST(ScenarioLoader, MissingSchemaAndSyntaxErrors) {
  EXPECT_EQ(error_of("name: x\ntransmitters: []\n").key(), "schema");
  EXPECT_EQ(error_of("schema: 2\n").key(), "schema");
  try {
    (void)ScenarioDocument::from_string("schema: 1\ncamera: [1, 2\n", "bad.yaml");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_GT(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("YAML syntax"), std::string::npos);
  }
}

TEST(ScenarioLoader, OverridesUseAliasesAndTheSameValidation) {
  const std::string two = std::string(kBase) + R"(  - message: "second"
    motion: {type: circular, speed_px_s: 1000}
)";
  ScenarioDocument d = ScenarioDocument::from_string(two, "t.yaml");
  d.apply_override("motion.speed_px_s", "4500");
  d.apply_override("transmitters.1.bit_rate_hz", "2500");
  d.apply_override("range_m=3");
  d.apply_override("led", "bright");
  d.apply_override("camera.f_number", "5.6");
  const Scenario s = d.load();
  for (const TransmitterConfig& t : s.transmitters) {
    EXPECT_DOUBLE_EQ(std::get<CircularMotionConfig>(t.motion).speed_px_s, 4500.0);
    EXPECT_DOUBLE_EQ(std::get<CircularMotionConfig>(t.motion).range_m, 3.0);
    EXPECT_EQ(t.led.type, LedType::kBright);
  }
  EXPECT_DOUBLE_EQ(s.transmitters[0].bit_rate_hz, 5000.0);
  EXPECT_DOUBLE_EQ(s.transmitters[1].bit_rate_hz, 2500.0);
  EXPECT_DOUBLE_EQ(s.camera.intrinsics.f_number, 5.6);

  ScenarioDocument bad = ScenarioDocument::from_string(kBase, "t.yaml");
  try {
    bad.apply_override("motion.speed_px_s", "-5");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "--set motion.speed_px_s=-5");
    EXPECT_EQ(e.key(), "transmitters[0].motion.speed_px_s");
    EXPECT_NE(e.message().find("px/s"), std::string::npos) << e.what();
  }
  ScenarioDocument typo = ScenarioDocument::from_string(kBase, "t.yaml");
  try {
    typo.apply_override("motion.sped_px_s", "3");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("did you mean 'speed_px_s'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(typo.apply_override("transmitters.7.led", "bright"), ScenarioError);
  EXPECT_THROW(typo.apply_override("no_equals_sign"), ScenarioError);
}

TEST(ScenarioLoader, PassesEmulatorAndEstimatorSectionsThrough) {
  const Scenario s = ScenarioDocument::from_string(std::string(kBase) + "emulator:\n  theta_on: 0.2\nestimator: {window_us: 4000}\n",
                                                   "t.yaml")
                         .load();
  EXPECT_NE(s.emulator.yaml.find("theta_on: 0.2"), std::string::npos);
  EXPECT_EQ(s.emulator.line, 13);
  EXPECT_NE(s.estimator.yaml.find("window_us"), std::string::npos);
}

TEST(ScenarioLoader, DidYouMeanFindsCloseKeysOnly) {
  const std::vector<std::string> keys{"speed_px_s", "diameter_px", "range_m"};
  EXPECT_EQ(did_you_mean("speed_pxs", keys), "speed_px_s");
  EXPECT_EQ(did_you_mean("rnage_m", keys), "range_m");
  EXPECT_EQ(did_you_mean("colour", keys), "");
}

}  // namespace
}  // namespace evlink::sim
