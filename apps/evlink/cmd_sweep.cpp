// evlink sweep SWEEP.yaml -o DIR [--jobs N] [--shard I/N] [--tracker LIST] [--set key=value …]
//              [--floor [tracker:]column=value …] [--warmup-ms MS] [--no-report] [--quiet]
// evlink merge DIR_OR_CSV … -o DIR [--floor …]
// evlink report DIR
//
// sweep: expands the sweep (sim/sweep.hpp), runs what DIR/results.csv does not hold yet on N
// local cores (testbed/sweep_runner.hpp; rerun the same command to resume after a kill), writes
// DIR/runs/<id>.json per run, then DIR/summary.md, DIR/plots/*.png and DIR/index.html
// (testbed/report.hpp). --shard I/N runs only runs i ≡ I (mod N), for job arrays (docs/scaling.md);
// a shard writes no report — merge the shards' directories with `evlink merge`.
// --floor fails the command (exit 1, one line per violation) when a score is below its floor.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "evlink/core/error.hpp"
#include "evlink/sim/sweep.hpp"
#include "evlink/testbed/files.hpp"
#include "evlink/testbed/paper_tables.hpp"
#include "evlink/testbed/report.hpp"
#include "evlink/testbed/sweep_runner.hpp"
#include "progress.hpp"
#include "run_output.hpp"

namespace evlink::cli {

namespace {

struct SweepCliOptions {
  std::string sweep;
  std::string out_dir;
  int jobs = 1;
  std::string shard;
  std::string trackers = "gaukf,oracle";
  std::vector<std::string> overrides;
  std::vector<std::string> floors;
  double warmup_ms = 20.0;
  bool no_report = false;
  bool quiet = false;
};

struct MergeCliOptions {
  std::vector<std::string> inputs;
  std::string out_dir;
  std::vector<std::string> floors;
};

std::string file_safe(const std::string& id) {
  std::string s;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '-' || c == '_' || c == '=' || c == ',';
    s += ok ? c : '_';
  }
  return s;
}

int check_floor_list(const std::vector<testbed::ResultRow>& rows, const std::vector<std::string>& floor_texts) {
  if (floor_texts.empty()) return 0;
  std::vector<testbed::Floor> floors;
  for (const std::string& f : floor_texts) floors.push_back(testbed::parse_floor(f));
  const std::vector<std::string> bad = testbed::check_floors(rows, floors);
  for (const std::string& b : bad) std::cerr << "evlink: floor violated: " << b << '\n';
  if (!bad.empty()) {
    std::cerr << "evlink: error: " << bad.size() << " floor violation(s)\n";
    return 1;
  }
  std::cout << "floors: all " << floors.size() << " hold on " << rows.size() << " rows\n";
  return 0;
}

void parse_shard(const std::string& text, int& index, int& count) {
  index = 0;
  count = 1;
  if (text.empty()) return;
  const std::size_t slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument(text);
    std::size_t u1 = 0, u2 = 0;
    index = std::stoi(text.substr(0, slash), &u1);
    count = std::stoi(text.substr(slash + 1), &u2);
    if (u1 != slash || u2 != text.size() - slash - 1) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    throw ConfigError("--shard", "expected I/N (e.g. 0/4), got '" + text + "'");
  }
  if (count < 1 || index < 0 || index >= count) {
    throw ConfigError("--shard", "need 0 <= I < N, got '" + text + "'");
  }
}

void print_report_location(const testbed::ReportFiles& files, const std::filesystem::path& dir) {
  std::cout << "report: " << files.index_html.string() << " (" << files.plots.size() << " plots), "
            << files.summary_md.string() << ", " << (dir / "results.csv").string() << '\n';
}

int run_sweep_command(const SweepCliOptions& o) {
  const sim::Sweep sweep = sim::load_sweep(o.sweep, o.overrides);
  testbed::SweepOptions opt;
  opt.out_dir = o.out_dir;
  opt.jobs = o.jobs;
  parse_shard(o.shard, opt.shard_index, opt.shard_count);
  opt.run.receivers = testbed::parse_receivers(o.trackers);
  if (!(o.warmup_ms >= 0.0) || o.warmup_ms > 1e6) throw ConfigError("--warmup-ms", "must be in [0, 1e6] ms");
  opt.run.warmup_us = static_cast<TimeUs>(o.warmup_ms * 1000.0);
  const std::filesystem::path runs_dir = std::filesystem::path(o.out_dir) / "runs";
  std::filesystem::create_directories(runs_dir);
  opt.on_run = [&](const sim::SweepRun& run, const testbed::RunResult& result) {
    testbed::write_file_atomically((runs_dir / (file_safe(run.id) + ".json")).string(), run_json(result, run.id) + "\n");
  };
  ProgressBar bar(!o.quiet);
  opt.progress = [&](const testbed::SweepProgress& p) {
    const double f = p.to_run == 0 ? 1.0 : static_cast<double>(p.done) / static_cast<double>(p.to_run);
    std::string what = std::to_string(p.done) + "/" + std::to_string(p.to_run) + " runs";
    if (p.skipped) what += " (" + std::to_string(p.skipped) + " already done)";
    if (p.failed) what += ", " + std::to_string(p.failed) + " failed";
    if (p.done > 0 && p.done < p.to_run) what += ", ETA " + ProgressBar::duration(p.eta_s);
    if (!p.last_id.empty()) what += "  " + p.last_id;
    bar.update(f, what);
  };
  const testbed::SweepOutcome out = testbed::run_sweep(sweep, opt);
  bar.done();
  std::cout << "sweep " << sweep.name << ": " << out.total << " runs";
  if (opt.shard_count > 1) std::cout << ", shard " << opt.shard_index << "/" << opt.shard_count << " has " << out.in_shard;
  std::cout << "; ran " << out.ran << ", skipped " << out.skipped << " (already done), failed " << out.failed << '\n';

  const std::filesystem::path results = std::filesystem::path(o.out_dir) / "results.csv";
  std::vector<testbed::ResultRow> rows;
  if (std::filesystem::exists(results)) rows = testbed::read_results_csv(results);
  if (!o.no_report && opt.shard_count == 1) {
    testbed::ReportOptions ro;
    ro.title = "evlink sweep " + sweep.name;
    print_report_location(testbed::write_report(rows, o.out_dir, ro), o.out_dir);
  } else {
    std::cout << "results: " << results.string() << '\n';
  }
  int rc = check_floor_list(rows, o.floors);
  if (out.failed > 0) {
    std::cerr << "evlink: error: " << out.failed << " run(s) failed (status column of " << results.string() << ")\n";
    rc = 1;
  }
  return rc;
}

int run_merge_command(const MergeCliOptions& o) {
  std::vector<std::filesystem::path> files;
  for (const std::string& in : o.inputs) {
    std::filesystem::path p(in);
    if (std::filesystem::is_directory(p)) p /= "results.csv";
    if (!std::filesystem::exists(p)) throw IoError(p.string() + ": no such results file");
    files.push_back(p);
  }
  const std::vector<testbed::ResultRow> rows = testbed::merge_results(files);
  std::filesystem::create_directories(o.out_dir);
  const std::filesystem::path results = std::filesystem::path(o.out_dir) / "results.csv";
  testbed::write_results(results, rows);
  std::cout << "merged " << files.size() << " result files: " << rows.size() << " rows\n";
  testbed::ReportOptions ro;
  ro.title = "evlink sweep " + (rows.empty() ? std::string("(empty)") : rows.front().sweep);
  print_report_location(testbed::write_report(rows, o.out_dir, ro), o.out_dir);
  return check_floor_list(rows, o.floors);
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto opt = std::make_shared<SweepCliOptions>();
  CLI::App* cmd = app.add_subcommand("sweep", "Run a sweep of scenarios (resumable, parallel, sharded) and report");
  cmd->add_option("sweep", opt->sweep, "sweep YAML file")->required()->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", opt->out_dir, "output directory (results.csv, runs/, report)")->required();
  cmd->add_option("-j,--jobs", opt->jobs, "runs in parallel")->capture_default_str();
  cmd->add_option("--shard", opt->shard, "run only shard I of N (I/N, 0-based)");
  cmd->add_option("--tracker", opt->trackers, "receivers: gaukf, ekf, ukf, oracle, a comma list, or all")
      ->capture_default_str();
  cmd->add_option("--set", opt->overrides, "override for every run: key=value (repeatable)");
  cmd->add_option("--floor", opt->floors, "fail unless [tracker:]column >= value (<= for errors and times)");
  cmd->add_option("--warmup-ms", opt->warmup_ms, "acquisition allowance before scoring starts (ms)")
      ->capture_default_str();
  cmd->add_flag("--no-report", opt->no_report, "write results.csv only");
  cmd->add_flag("-q,--quiet", opt->quiet, "no progress bar");
  cmd->callback([opt] {
    const int rc = run_sweep_command(*opt);
    if (rc != 0) throw ExitStatus{rc};
  });

  auto mopt = std::make_shared<MergeCliOptions>();
  CLI::App* merge = app.add_subcommand("merge", "Join the results of sweep shards and write one report");
  merge->add_option("inputs", mopt->inputs, "shard directories or results.csv files")->required();
  merge->add_option("-o,--output", mopt->out_dir, "output directory")->required();
  merge->add_option("--floor", mopt->floors, "fail unless [tracker:]column >= value");
  merge->callback([mopt] {
    const int rc = run_merge_command(*mopt);
    if (rc != 0) throw ExitStatus{rc};
  });

  struct PaperOptions {
    std::string disk, range, output, section = "tables";
  };
  auto popt = std::make_shared<PaperOptions>();
  CLI::App* paper = app.add_subcommand("paper-tables", "The paper's tables beside ours, from the paper sweeps' results");
  paper->add_option("--disk", popt->disk, "output directory of scenarios/paper/disk_sweep.yaml");
  paper->add_option("--range", popt->range, "output directory of scenarios/paper/range_sweep.yaml");
  paper->add_option("-o,--output", popt->output, "markdown file whose marked section is replaced")->required();
  paper->add_option("--section", popt->section, "name of the marked section")->capture_default_str();
  paper->callback([popt] {
    const auto load = [](const std::string& dir) {
      if (dir.empty()) return std::vector<testbed::ResultRow>{};
      return testbed::read_results_csv(std::filesystem::path(dir) / "results.csv");
    };
    if (popt->disk.empty() && popt->range.empty()) throw ConfigError("--disk/--range", "give at least one sweep directory");
    testbed::replace_marked_section(popt->output, popt->section,
                                    testbed::paper_tables_markdown(load(popt->disk), load(popt->range)));
    std::cout << "tables written to " << popt->output << '\n';
  });

  auto dir = std::make_shared<std::string>();
  CLI::App* report = app.add_subcommand("report", "Rewrite the report of a sweep directory from its results.csv");
  report->add_option("dir", *dir, "sweep output directory")->required()->check(CLI::ExistingDirectory);
  report->callback([dir] {
    const std::filesystem::path d(*dir);
    const std::vector<testbed::ResultRow> rows = testbed::read_results_csv(d / "results.csv");
    testbed::ReportOptions ro;
    ro.title = "evlink sweep " + (rows.empty() ? std::string("(empty)") : rows.front().sweep);
    print_report_location(testbed::write_report(rows, d, ro), d);
  });
}

}  // namespace evlink::cli
