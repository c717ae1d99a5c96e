// Printing a testbed run: the JSON document of `evlink run --json` (and of a sweep's runs/*.json)
// and the human summary (sent and decoded text side by side, scores). Keys in docs/metrics.md.
#pragma once

#include <string>

#include "evlink/testbed/run.hpp"

namespace evlink::cli {

/// The run as one JSON object (stable key order).
[[nodiscard]] std::string run_json(const testbed::RunResult& run, const std::string& run_id);
/// Sent and decoded text side by side per receiver, then a table of the scores.
[[nodiscard]] std::string run_summary(const testbed::RunResult& run);

}  // namespace evlink::cli
