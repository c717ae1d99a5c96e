// Sweep expansion; format in sweep.hpp.
#include "evlink/sim/sweep.hpp"

#include <cmath>
#include <cstdio>

namespace evlink::sim {
namespace {

namespace fs = std::filesystem;

struct Choice {
  std::string label;
  std::vector<std::pair<std::string, std::string>> sets;
};

[[noreturn]] void fail(const std::string& file, const YAML::Node& n, const std::string& key, const std::string& msg) {
  const YAML::Mark m = n.Mark();
  const bool known = !m.is_null() && m.line >= 0;
  throw ScenarioError(file, known ? m.line + 1 : 0, known ? m.column + 1 : 0, key, msg);
}

std::string yaml_text(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

std::string last_segment(const std::string& key) {
  const std::size_t dot = key.rfind('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::vector<std::pair<std::string, std::string>> read_sets(const std::string& file, const YAML::Node& n,
                                                           const std::string& key) {
  if (!n.IsMap()) fail(file, n, key, "expected a map of key: value overrides");
  std::vector<std::pair<std::string, std::string>> out;
  for (auto it = n.begin(); it != n.end(); ++it) out.emplace_back(it->first.Scalar(), yaml_text(it->second));
  return out;
}

std::vector<Choice> read_axis(const std::string& file, const YAML::Node& axis, const std::string& where) {
  if (!axis.IsMap()) fail(file, axis, where, "expected an axis map (key + values | key + range | name + cases)");
  const std::vector<std::string> allowed{"key", "values", "range", "name", "cases"};
  for (auto it = axis.begin(); it != axis.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      const std::string hint = did_you_mean(k, allowed);
      fail(file, it->first, where + "." + k, "unknown key" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
    }
  }
  std::vector<Choice> out;
  if (axis["cases"]) {
    const YAML::Node cases = axis["cases"];
    if (!cases.IsSequence() || cases.size() == 0) fail(file, cases, where + ".cases", "expected a non-empty list");
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const YAML::Node c = cases[i];
      const std::string w = where + ".cases[" + std::to_string(i) + "]";
      if (!c.IsMap() || !c["name"] || !c["set"]) fail(file, c, w, "expected {name: label, set: {key: value, …}}");
      out.push_back({c["name"].Scalar(), read_sets(file, c["set"], w + ".set")});
    }
    return out;
  }
  if (!axis["key"] || !axis["key"].IsScalar()) fail(file, axis, where + ".key", "missing: the key this axis varies");
  const std::string key = axis["key"].Scalar();
  const std::string label = last_segment(key);
  if (axis["values"]) {
    const YAML::Node v = axis["values"];
    if (!v.IsSequence() || v.size() == 0) fail(file, v, where + ".values", "expected a non-empty list of values");
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string t = yaml_text(v[i]);
      out.push_back({label + "=" + t, {{key, t}}});
    }
    return out;
  }
  if (axis["range"]) {
    const YAML::Node r = axis["range"];
    const std::string w = where + ".range";
    double from = 0.0;
    double to = 0.0;
    try {
      if (!r.IsMap() || !r["from"] || !r["to"] || (!r["step"] == !r["count"])) throw YAML::Exception(r.Mark(), "");
      from = r["from"].as<double>();
      to = r["to"].as<double>();
    } catch (const YAML::Exception&) {
      fail(file, r, w, "expected {from: number, to: number, step: number} or {from, to, count}");
    }
    std::vector<double> vals;
    if (r["step"]) {
      const double step = r["step"].as<double>();
      if (!(step > 0.0) || to < from) fail(file, r, w + ".step", "needs step > 0 and to >= from");
      const auto n = static_cast<long long>(std::floor((to - from) / step + 1e-9));
      if (n > 100000) fail(file, r, w, "more than 100000 values");
      for (long long k = 0; k <= n; ++k) vals.push_back(from + static_cast<double>(k) * step);
    } else {
      const long long n = r["count"].as<long long>();
      if (n < 1 || n > 100000) fail(file, r, w + ".count", "must be in [1, 100000]");
      for (long long k = 0; k < n; ++k) {
        vals.push_back(n == 1 ? from : from + (to - from) * static_cast<double>(k) / static_cast<double>(n - 1));
      }
    }
    for (const double x : vals) {
      const std::string t = format_number(x);
      out.push_back({label + "=" + t, {{key, t}}});
    }
    return out;
  }
  fail(file, axis, where, "needs values, range or cases");
}

}  // namespace

Sweep load_sweep(const fs::path& path, std::span<const std::string> overrides) {
  const ScenarioDocument doc = ScenarioDocument::from_file(path);
  const YAML::Node& root = doc.root();
  const std::string file = path.string();
  if (!root.IsMap() || !root["sweep"]) fail(file, root, "sweep", "missing: not a sweep file");
  const std::vector<std::string> allowed{"schema", "sweep", "description", "base", "set", "axes"};
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      const std::string hint = did_you_mean(k, allowed);
      fail(file, it->first, k, "unknown key" + (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
    }
  }
  if (!root["schema"] || root["schema"].Scalar() != "1") fail(file, root["schema"], "schema", "expected 'schema: 1'");
  if (!root["base"] || !root["base"].IsScalar()) fail(file, root, "base", "missing: the base scenario file");
  Sweep sw;
  sw.name = root["sweep"].Scalar();
  sw.file = file;
  const fs::path base = path.parent_path() / root["base"].Scalar();
  if (!fs::is_regular_file(base)) fail(file, root["base"], "base", "file not found: " + base.string());
  sw.base_file = base.string();
  std::vector<std::pair<std::string, std::string>> common;
  if (root["set"]) common = read_sets(file, root["set"], "set");
  std::vector<std::vector<Choice>> axes;
  const YAML::Node ax = root["axes"];
  if (!ax || !ax.IsSequence() || ax.size() == 0) fail(file, root, "axes", "missing: a non-empty list of axes");
  for (std::size_t i = 0; i < ax.size(); ++i) axes.push_back(read_axis(file, ax[i], "axes[" + std::to_string(i) + "]"));

  std::vector<std::size_t> idx(axes.size(), 0);
  for (;;) {
    SweepRun run;
    std::string label;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const Choice& c = axes[a][idx[a]];
      label += (a ? "," : "") + c.label;
      run.overrides.insert(run.overrides.end(), c.sets.begin(), c.sets.end());
    }
    run.id = sw.name + "/" + label;
    ScenarioDocument d = ScenarioDocument::from_file(base);
    try {
      for (const std::string& o : overrides) d.apply_override(std::string_view(o));
      for (const auto& [k, v] : common) d.apply_override(k, v);
      for (const auto& [k, v] : run.overrides) d.apply_override(k, v);
      run.scenario = d.load();
    } catch (const ScenarioError& e) {
      throw ScenarioError(file, 0, 0, e.key(), "run " + run.id + ": " + e.what());
    }
    run.scenario.name = run.id;
    sw.runs.push_back(std::move(run));
    std::size_t a = axes.size();
    while (a > 0) {
      --a;
      if (++idx[a] < axes[a].size()) break;
      idx[a] = 0;
      if (a == 0) return sw;
    }
    if (axes.empty()) return sw;
  }
}

}  // namespace evlink::sim
