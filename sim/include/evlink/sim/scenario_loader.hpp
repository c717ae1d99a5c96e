// Scenario files (YAML, schema 1) → Scenario. The one place where YAML maps onto Config structs.
//
// Every problem is reported as one ScenarioError naming the file, line:column (1-based), the
// key path (e.g. transmitters[0].motion.speed_px_s) and, in the message, the unit:
//   scenarios/disk.yaml:14:19: transmitters[0].motion.speed_px_s: must be in [0, 1e6] px/s
// unknown keys get a did-you-mean; wrong types say what was expected; value ranges come from the
// Config validate() functions; referenced files (message_file, texture.file) must exist. Nothing
// is returned for an invalid scenario.
//
// The `emulator:` section maps onto emulator::EmulatorConfig (preset first, then field overrides;
// pixel.seed derived from the scenario seed unless given) and `estimator:` onto
// estimator::PipelineConfig (geometry from the camera, decoder framing from the first
// transmitter, bit rate estimated unless given); each stage's Config is validated by
// constructing that stage, and its ConfigError is reported at the key it names.
//
// Overrides (--set key=value, sweeps): key is a dotted path; aliases:
//   transmitters.N.x   transmitter N;            transmitter.x  every transmitter;
//   motion.x → transmitter.motion.x;  led → transmitter.led;  bit_rate_hz → transmitter.bit_rate_hz;
//   range_m → transmitter.motion.range_m;  anything else is a path from the root (camera.f_number).
// value is parsed as YAML (3000, bright, [1, 2]) and the result goes through the same validation;
// errors in an overridden value name "--set key=value" instead of a file position.
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "evlink/core/error.hpp"
#include "evlink/sim/scenario.hpp"

namespace evlink::sim {

/// An invalid scenario or sweep file. line/column are 1-based; 0 when not applicable.
class ScenarioError : public Error {
 public:
  ScenarioError(std::string file, int line, int column, std::string key, const std::string& message);
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] int line() const noexcept { return line_; }
  [[nodiscard]] int column() const noexcept { return column_; }
  [[nodiscard]] const std::string& key() const noexcept { return key_; }
  [[nodiscard]] const std::string& message() const noexcept { return message_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string key_;
  std::string message_;
};

/// Sets key=value in a parsed YAML tree, expanding the aliases above (no validation).
/// Throws ScenarioError when the path cannot be resolved (e.g. transmitters.5 of 2).
/// Returns the concrete paths set (dotted, list indices as [i]).
std::vector<std::string> apply_override(YAML::Node& root, std::string_view key, std::string_view value);

/// A parsed, not yet validated scenario file plus overrides. Copies are deep (YAML::Node alone
/// would share the tree, and an override on a copy would change the original).
class ScenarioDocument {
 public:
  ScenarioDocument(const ScenarioDocument& other)
      : root_(YAML::Clone(other.root_)), file_(other.file_), base_dir_(other.base_dir_), overrides_(other.overrides_) {}
  ScenarioDocument& operator=(const ScenarioDocument& other) {
    if (this != &other) *this = ScenarioDocument(other);
    return *this;
  }
  ScenarioDocument(ScenarioDocument&&) noexcept = default;
  ScenarioDocument& operator=(ScenarioDocument&&) noexcept = default;
  ~ScenarioDocument() = default;

  /// Parses a file. Throws ScenarioError (file missing, YAML syntax).
  [[nodiscard]] static ScenarioDocument from_file(const std::filesystem::path& path);
  /// Parses text; relative file references resolve against base_dir.
  [[nodiscard]] static ScenarioDocument from_string(std::string_view yaml, std::string name = "<string>",
                                                    std::filesystem::path base_dir = {});

  /// Applies key=value and validates the result (ScenarioError naming "--set key=value").
  void apply_override(std::string_view key, std::string_view value);
  /// Same with "key=value".
  void apply_override(std::string_view assignment);

  /// Validates and converts. Throws ScenarioError.
  [[nodiscard]] Scenario load() const;

  [[nodiscard]] const YAML::Node& root() const noexcept { return root_; }
  [[nodiscard]] const std::string& file() const noexcept { return file_; }
  [[nodiscard]] const std::filesystem::path& base_dir() const noexcept { return base_dir_; }

  struct Override {
    std::string assignment;            ///< as given: key=value
    std::vector<std::string> paths;    ///< concrete paths it set
  };
  [[nodiscard]] const std::vector<Override>& overrides() const noexcept { return overrides_; }

 private:
  ScenarioDocument() = default;
  YAML::Node root_;
  std::string file_;
  std::filesystem::path base_dir_;
  std::vector<Override> overrides_;
};

/// Loads and validates a scenario file with optional "key=value" overrides.
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& path, std::span<const std::string> overrides = {});

/// True when the YAML file is a sweep (has a top-level `sweep` key). Throws ScenarioError.
[[nodiscard]] bool is_sweep_file(const std::filesystem::path& path);

/// Closest candidate within edit distance max(2, ⌈|word|/2⌉), or empty.
[[nodiscard]] std::string did_you_mean(std::string_view word, std::span<const std::string> candidates);

}  // namespace evlink::sim
