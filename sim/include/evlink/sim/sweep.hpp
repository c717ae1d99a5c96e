// Sweeps: a base scenario and axes, expanded to a grid of runs with stable run ids.
//
//   schema: 1
//   sweep: disk_speed_vs_bit_rate          # name; run ids are "<name>/<label>,<label>…"
//   base: disk.yaml                        # relative to the sweep file
//   set: {duration_us: 50000}              # optional overrides for every run
//   axes:                                  # the grid is their Cartesian product, first axis outermost
//     - key: motion.speed_px_s             # any override key (scenario_loader.hpp aliases)
//       values: [1500, 3000, 4500]
//     - key: range_m
//       range: {from: 2, to: 60, step: 2}  # inclusive; or {from, to, count}
//     - name: led                          # a "cases" axis: named sets of overrides
//       cases:
//         - {name: bright_1k, set: {led: bright, bit_rate_hz: 1000}}
//
// Labels: "<last key segment>=<value>" for key axes, the case name for cases axes. A run id
// depends only on the values, never on the run's position, so ids survive added axis values.
// Every run is validated at expansion; one invalid run fails the whole sweep (ScenarioError
// naming the sweep file and the run).
#pragma once

#include <filesystem>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "evlink/sim/scenario.hpp"
#include "evlink/sim/scenario_loader.hpp"

namespace evlink::sim {

struct SweepRun {
  std::string id;
  std::vector<std::pair<std::string, std::string>> overrides;  ///< key, value (YAML text), in order
  Scenario scenario;
};

struct Sweep {
  std::string name;
  std::string file;
  std::string base_file;
  std::vector<SweepRun> runs;
};

/// Loads a sweep file, expands and validates every run; extra overrides ("key=value") apply to
/// every run before the axes. Throws ScenarioError.
[[nodiscard]] Sweep load_sweep(const std::filesystem::path& path, std::span<const std::string> overrides = {});

}  // namespace evlink::sim
