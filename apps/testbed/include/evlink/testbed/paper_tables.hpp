// The paper's tables (../shared/seed, Table "Decoding accuracy with GA-UKF at different speeds and
// frequencies", Fig. "Accuracy vs Distance", Fig. "processing time") beside ours, as markdown, from
// the results of scenarios/paper/disk_sweep.yaml and range_sweep.yaml. docs/results.md is made by
// scripts/reproduce-paper, which calls `evlink paper-tables`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "evlink/testbed/result_row.hpp"

namespace evlink::testbed {

/// Markdown tables: disk sweep (word and character accuracy by speed × bit rate per tracker, the
/// paper's GA-UKF numbers beside ours; processing time per packet by bit rate, GA-UKF vs EKF) and
/// range sweep (word accuracy by range per LED case, the paper's read-off values beside ours).
/// Either row set may be empty (its tables are then omitted).
[[nodiscard]] std::string paper_tables_markdown(const std::vector<ResultRow>& disk, const std::vector<ResultRow>& range);

/// Replaces the text between the lines `<!-- begin:NAME -->` and `<!-- end:NAME -->` of a file
/// (atomically), or appends the marked section when absent. Throws IoError.
void replace_marked_section(const std::filesystem::path& file, const std::string& name, const std::string& text);

}  // namespace evlink::testbed
