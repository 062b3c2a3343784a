// The program's view of finished run folders, shared by `cosil summarize` and `cosil plot`: a run's progress.csv
// as numbers, its run.cfg, the folders found under a path, and runs grouped into curves (the seeds of one
// configuration) and panels (one per domain).
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "app.hpp"

namespace cosil::app {

/// progress.csv of one run: the header and the rows as numbers.
struct Progress {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name, const std::string& file) const {
    for (std::size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == name) return static_cast<int>(i);
    throw IoError(file + ": no column '" + name + "'");
  }
};

inline Progress read_progress(const std::filesystem::path& dir) {
  const auto file = (dir / "progress.csv").string();
  std::ifstream in(file);
  if (!in) throw IoError("cannot read " + file + " (is " + dir.string() + " a run folder?)");
  Progress p;
  std::string line;
  if (!std::getline(in, line)) throw IoError(file + ": empty");
  std::stringstream header(line);
  for (std::string c; std::getline(header, c, ',');) p.columns.push_back(c);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) row.push_back(std::strtod(f.c_str(), nullptr));
    if (row.size() != p.columns.size())
      throw IoError(file + ": a row has " + std::to_string(row.size()) + " fields, the header " + std::to_string(p.columns.size()));
    p.rows.push_back(row);
  }
  if (p.rows.empty()) throw IoError(file + ": no evaluation rows");
  return p;
}

/// Mean and sample standard deviation (0 for a single value).
inline std::pair<double, double> mean_std(const std::vector<double>& v) {
  double m = 0, s = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  for (double x : v) s += (x - m) * (x - m);
  return {m, v.size() > 1 ? std::sqrt(s / static_cast<double>(v.size() - 1)) : 0.0};
}

/// One run folder: its configuration and its rows.
struct Run {
  std::filesystem::path dir;
  RunOptions options;
  Progress progress;
  /// run.cfg's lines except the seed: the seeds of one configuration share it.
  std::vector<std::string> configuration() const {
    std::string text;
    record::append_lines(options, text);
    record::append_lines(options.learner, text);
    record::append_lines(options.train, text);
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);)
      if (l.rfind("seed=", 0) != 0) lines.push_back(l);
    return lines;
  }
};

/// The run folders given: each path is a run folder (it holds run.cfg and progress.csv) or a folder searched for
/// them (a sweep's folder, runs/); sorted, so that the output does not depend on the file system's order.
inline std::vector<Run> find_runs(const std::vector<std::filesystem::path>& paths) {
  namespace fs = std::filesystem;
  std::set<fs::path> dirs;
  const auto is_run = [](const fs::path& d) { return fs::exists(d / "run.cfg") && fs::exists(d / "progress.csv"); };
  for (const auto& p : paths) {
    if (!fs::is_directory(p)) throw IoError(p.string() + ": not a folder");
    if (is_run(p)) {
      dirs.insert(p);
      continue;
    }
    std::size_t found = 0;
    for (auto it = fs::recursive_directory_iterator(p); it != fs::recursive_directory_iterator(); ++it)
      if (it->is_directory() && is_run(it->path())) {
        dirs.insert(it->path());
        ++found;
        it.disable_recursion_pending();
      }
    if (found == 0) throw IoError(p.string() + ": holds no run folder (run.cfg and progress.csv)");
  }
  std::vector<Run> runs;
  for (const auto& d : dirs) runs.push_back({d, read_run_config(d), read_progress(d)});
  return runs;
}

/// The seeds of one configuration: a curve of a figure, a row of a table.
struct Group {
  std::string domain, label;
  std::vector<const Run*> runs;
  std::string extra;  // the keys that tell it apart from a group of the same method (group_runs)
};

/// Whether `key` is used by a run configured as `o`: the α schedules' parameters only by their own mode (a label
/// "alpha_mode=adaptive alpha_fixed=1" would name a value the run never reads).
inline bool used_by(const std::string& key, const RunOptions& o) {
  const AlphaMode mode = o.learner.alpha_mode;
  if (key == "alpha_fixed") return mode == AlphaMode::fixed;
  if (key == "alpha_start" || key == "alpha_end") return mode == AlphaMode::linear_decay || mode == AlphaMode::exponential_decay;
  return true;
}

/// Groups runs by configuration (everything but the seed) and labels each group by its method (and a memory other
/// than the default LSTM where memories differ: "sac, memory none"), adding the keys in which it differs from the other groups of its domain
/// only where that is still ambiguous (an ablation: "cosil alpha_mode=fixed alpha_fixed=0.3"), and of those the ones
/// the run uses (used_by) unless that leaves two labels alike.
inline std::vector<Group> group_runs(const std::vector<Run>& runs) {
  std::map<std::vector<std::string>, Group> by_config;
  for (const auto& r : runs) {
    auto& g = by_config[r.configuration()];
    g.domain = r.options.domain;
    g.runs.push_back(&r);
  }
  std::vector<std::pair<std::vector<std::string>, Group>> groups(by_config.begin(), by_config.end());
  std::map<std::string, std::set<std::string>> memories;  // per domain
  for (const auto& [config, g] : groups) memories[g.domain].insert(g.runs.front()->options.memory);
  for (auto& [config, g] : groups) {
    const auto& o = g.runs.front()->options;
    g.label = o.method + (memories[g.domain].size() > 1 && o.memory != "lstm" ? ", memory " + o.memory : "");
  }
  // the lines of `config` in which it differs from some other group of `g`'s domain (only those the run uses)
  const auto differing = [&](const std::vector<std::string>& config, const Group& g, bool only_used) {
    std::string extra;
    for (const auto& line : config) {
      const std::string key = line.substr(0, line.find('='));
      if (key == "domain" || key == "method" || key == "memory" || key == "threads") continue;
      if (only_used && !used_by(key, g.runs.front()->options)) continue;
      for (const auto& [other, h] : groups)
        if (h.domain == g.domain && std::find(other.begin(), other.end(), line) == other.end()) {
          extra += " " + line;
          break;
        }
    }
    return extra;
  };
  for (auto& [config, g] : groups) {
    bool ambiguous = false;
    for (const auto& [other, h] : groups) ambiguous |= &h != &g && h.domain == g.domain && h.label == g.label;
    if (ambiguous) g.extra = differing(config, g, true);
  }
  for (auto& [config, g] : groups)  // a label left like another's by the keys it does not use gets them back
    for (const auto& [other, h] : groups)
      if (&h != &g && h.domain == g.domain && h.label + h.extra == g.label + g.extra) {
        g.extra = differing(config, g, false);
        break;
      }
  std::vector<Group> out;
  for (auto& [config, g] : groups) {
    g.label += g.extra;
    out.push_back(std::move(g));
  }
  std::stable_sort(out.begin(), out.end(), [](const Group& a, const Group& b) { return a.domain < b.domain; });
  return out;
}

/// A group's learning curve in one progress.csv column: per evaluation, the mean environment step and the mean and
/// sample std of the column over the runs. Evaluations are matched by index up to the shortest run's last but one;
/// the curve's last point is every run's own final evaluation, so that it is the "final" of `cosil summarize` and
/// of the results' tables. (A run whose last iteration crosses the budget just after a scheduled evaluation has one
/// evaluation more than its neighbours, at the end; matching by index alone would drop the final evaluation of that
/// run and plot a neighbouring run's final beside its second-to-last.)
struct Curve {
  std::vector<double> steps, mean, std;
};
inline Curve curve_of(const Group& g, const std::string& column) {
  std::size_t shortest = SIZE_MAX;
  for (const Run* r : g.runs) shortest = std::min(shortest, r->progress.rows.size());
  Curve c;
  if (g.runs.empty() || shortest == 0) return c;
  for (std::size_t k = 0; k < shortest; ++k) {
    std::vector<double> steps, values;
    for (const Run* r : g.runs) {
      const auto& rows = r->progress.rows;
      const auto& row = k + 1 < shortest ? rows[k] : rows.back();
      steps.push_back(row[static_cast<std::size_t>(r->progress.column("env_step", r->dir.string()))]);
      values.push_back(row[static_cast<std::size_t>(r->progress.column(column, r->dir.string()))]);
    }
    const auto [s, unused] = mean_std(steps);
    (void)unused;
    const auto [m, d] = mean_std(values);
    c.steps.push_back(s);
    c.mean.push_back(m);
    c.std.push_back(d);
  }
  return c;
}

}  // namespace cosil::app
