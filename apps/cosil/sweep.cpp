// cosil sweep: sweep files, their cells and the local pool (apps/cosil/sweep.hpp).
#include "sweep.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <fstream>
#include <iterator>
#include <sched.h>
#include <set>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <toml++/toml.h>
#include <unistd.h>

#include "cosil/core/error.hpp"
#include "cosil/core/io.hpp"
#include "cosil/train/run_folder.hpp"
#include "shell.hpp"

namespace cosil::app {
namespace fs = std::filesystem;

namespace {

std::string dashes(std::string s) {
  std::replace(s.begin(), s.end(), '_', '-');
  return s;
}

/// A scalar TOML value as the text `cosil train` parses; an error naming the key otherwise.
std::string scalar_text(const toml::node& v, const std::string& where) {
  if (const auto* s = v.as_string()) return s->get();
  if (const auto* i = v.as_integer()) return std::to_string(i->get());
  if (const auto* f = v.as_floating_point()) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, f->get());
    return std::string(buf, r.ptr);
  }
  throw Error(where + ": must be a string or a number");
}

/// The options a sweep may not set: the sweep chooses them for each cell.
const std::set<std::string>& reserved() {
  static const std::set<std::string> r{"out", "threads", "resume", "overwrite"};
  return r;
}

/// Whether a cell's run has finished: its summary says it was neither interrupted nor stopped.
bool finished(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  if (!in) return false;
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  return text.find("\"interrupted\": false") != std::string::npos && text.find("\"stopped\": null") != std::string::npos;
}
bool resumable(const fs::path& dir) {
  return fs::exists(dir / "run.cfg") && (fs::exists(dir / "checkpoint.cosil") || fs::exists(dir / "checkpoint.prev.cosil"));
}


std::string duration(double s) {
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.0f s", s);
  return buf;
}

std::string tail_of(const fs::path& file, std::size_t lines) {
  std::ifstream in(file);
  std::vector<std::string> all;
  for (std::string l; std::getline(in, l);) all.push_back(l);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) out += "    " + all[i] + "\n";
  return out;
}

/// The TOML a sweep file may use, checked strictly before toml++ reads it: ASCII; comment lines; table headers
/// [name] and [[name]]; `key = value` with a bare key; values that are strings (no escapes), integers, floats,
/// booleans or arrays of them (across lines, with comments and a trailing comma). Why a check in front of the
/// library: toml++ 3.3.0 (Debian 12) reaches an `unreachable` or a false assumption — undefined behaviour in a
/// release build — on some malformed input (non-ASCII whitespace, "[~x]", "[2,}"; found by fuzzing, the
/// reproducers are in tests/fuzz/corpus/sweep_file); text of this subset is well-formed, which toml++ reads right.
void require_sweep_syntax(const std::vector<unsigned char>& text, const std::string& file) {
  std::size_t i = 0;
  int line = 1;
  const auto fail = [&](const std::string& what) { throw Error(file + ":" + std::to_string(line) + ": " + what); };
  for (const unsigned char b : text) {
    if (b == '\n') ++line;
    if (b >= 0x80 || (b < 0x20 && b != '\n' && b != '\r' && b != '\t'))
      fail("a byte " + std::to_string(b) + ": sweep files are ASCII text (names, comments and values)");
  }
  line = 1;
  const auto at_end = [&] { return i >= text.size(); };
  const auto peek = [&] { return at_end() ? '\0' : static_cast<char>(text[i]); };
  const auto blanks = [&] {
    while (!at_end() && (peek() == ' ' || peek() == '\t')) ++i;
  };
  const auto comment = [&] {  // to the end of the line
    if (peek() == '#')
      while (!at_end() && peek() != '\n') ++i;
  };
  const auto end_of_line = [&](const char* after) {
    blanks();
    comment();
    if (peek() == '\r') ++i;
    if (!at_end() && peek() != '\n') fail(std::string("unexpected '") + peek() + "' after " + after);
    if (!at_end()) {
      ++i;
      ++line;
    }
  };
  const auto bare_key = [&](const char* what) {
    const std::size_t start = i;
    while (!at_end() && (std::isalnum(static_cast<unsigned char>(peek())) || peek() == '_' || peek() == '-')) ++i;
    if (i == start) fail(std::string("expected ") + what + " (letters, digits, _ and -)");
  };
  // inside an array, newlines and comments may come between the values
  const auto gap = [&] {
    while (true) {
      blanks();
      comment();
      if (peek() == '\r') ++i;
      if (peek() != '\n') return;
      ++i;
      ++line;
    }
  };
  std::function<void(int)> value = [&](int depth) {
    const char c = peek();
    if (c == '"' || c == '\'') {
      ++i;
      while (!at_end() && peek() != c) {
        if (peek() == '\n') fail("a string must end on its line");
        if (peek() == '\\') fail("escapes (\\) are not used in sweep files");
        ++i;
      }
      if (at_end()) fail("a string is not closed");
      ++i;
    } else if (c == '[') {
      if (depth > 0) fail("arrays of arrays are not used in sweep files");
      ++i;
      gap();
      while (peek() != ']') {
        value(depth + 1);
        gap();
        if (peek() == ',') {
          ++i;
          gap();
        } else if (peek() != ']') {
          fail(at_end() ? std::string("an array is not closed") : std::string("expected ',' or ']' in an array, not '") + peek() + "'");
        }
      }
      ++i;
    } else if (c == 't' || c == 'f') {
      const std::string word = c == 't' ? "true" : "false";
      for (const char w : word) {
        if (peek() != w) fail("expected a value (a string, a number, true, false or a list)");
        ++i;
      }
    } else if (c == '+' || c == '-' || std::isdigit(static_cast<unsigned char>(c))) {
      if (c == '+' || c == '-') ++i;
      const auto digits = [&] {
        const std::size_t start = i;
        while (!at_end() && std::isdigit(static_cast<unsigned char>(peek()))) ++i;
        if (i == start) fail("expected a digit in a number");
      };
      digits();
      if (peek() == '.') {
        ++i;
        digits();
      }
      if (peek() == 'e' || peek() == 'E') {
        ++i;
        if (peek() == '+' || peek() == '-') ++i;
        digits();
      }
    } else {
      fail(at_end() ? std::string("expected a value at the end of the file")
                    : std::string("expected a value (a string, a number, true, false or a list), not '") + c + "'");
    }
  };
  while (!at_end()) {
    blanks();
    const char c = peek();
    if (c == '#' || c == '\n' || c == '\r' || at_end()) {
      end_of_line("a blank");
    } else if (c == '[') {
      ++i;
      const bool array = peek() == '[';
      if (array) ++i;
      blanks();
      bare_key("a table name");
      blanks();
      for (int k = array ? 2 : 1; k > 0; --k) {
        if (peek() != ']') fail("a table header must be [name] or [[name]]");
        ++i;
      }
      end_of_line("a table header");
    } else {
      bare_key("a key");
      blanks();
      if (peek() != '=') fail("expected '=' after a key");
      ++i;
      blanks();
      value(0);
      end_of_line("a value");
    }
  }
}

}  // namespace

Sweep Sweep::read(const fs::path& file, const SweepContext& context, double budget_scale) {
  if (!fs::exists(file)) throw IoError("no sweep file " + file.string());
  const auto bytes = io::read_all(file);
  if (bytes.size() > (1u << 20)) throw Error(file.string() + ": " + std::to_string(bytes.size()) + " bytes (a sweep file is at most 1 MiB)");
  require_sweep_syntax(bytes, file.string());
  toml::table doc;
  try {
    doc = toml::parse(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), file.string());
  } catch (const toml::parse_error& e) {
    throw Error(file.string() + ":" + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  const auto at = [&](const toml::node& n, const std::string& key) {
    return file.string() + ":" + std::to_string(n.source().begin.line) + ": " + key;
  };
  Sweep sweep;
  sweep.name = file.stem().string();
  std::optional<long long> env_steps;
  std::vector<std::pair<std::string, std::string>> fixed;                 // option → value
  std::vector<std::map<std::string, std::vector<std::string>>> grids;    // per [grid]: option → values
  std::map<std::string, std::string> where;                               // option → "file:line: section.key"
  const auto check_option = [&](const toml::node& n, const std::string& section, const std::string& key) {
    const std::string here = at(n, section + "." + key);
    if (reserved().count(key)) throw Error(here + ": set by the sweep for each cell (--out, --threads-per-run, resume), not by the file");
    if (key == "env_steps") throw Error(here + ": the budget goes in [budget] env_steps (so that --budget-scale scales it)");
    if (!context.train_options.count(dashes(key)))
      throw Error(here + ": not an option of cosil train (see cosil train --help; underscores for dashes)");
  };
  for (auto&& [k, v] : doc) {
    const std::string key(k.str());
    if (key == "name") {
      if (!v.is_string() || v.as_string()->get().empty()) throw Error(at(v, key) + ": must be a non-empty string");
      sweep.name = v.as_string()->get();
      if (sweep.name.find('/') != std::string::npos || sweep.name == "." || sweep.name == "..")
        throw Error(at(v, key) + ": '" + sweep.name + "' cannot name a folder");
    } else if (key == "budget") {
      if (!v.is_table()) throw Error(at(v, key) + ": must be a table ([budget])");
      for (auto&& [bk, bv] : *v.as_table()) {
        const std::string b(bk.str());
        if (b != "env_steps") throw Error(at(bv, "budget." + b) + ": unknown key ([budget] has env_steps)");
        if (!bv.is_integer() || bv.as_integer()->get() < 1) throw Error(at(bv, "budget.env_steps") + ": must be an integer >= 1");
        env_steps = bv.as_integer()->get();
      }
    } else if (key == "fixed") {
      if (!v.is_table()) throw Error(at(v, key) + ": must be a table ([fixed])");
      for (auto&& [fk, fv] : *v.as_table()) {
        const std::string f(fk.str());
        check_option(fv, "fixed", f);
        fixed.emplace_back(f, scalar_text(fv, at(fv, "fixed." + f)));
        where[f] = at(fv, "fixed." + f);
      }
    } else if (key == "grid") {
      // [grid] is one product of lists; [[grid]] several, whose cells are joined (an ablation's arms)
      std::vector<const toml::table*> tables;
      if (v.is_table()) tables.push_back(v.as_table());
      else if (v.is_array_of_tables())
        for (const auto& t : *v.as_array()) tables.push_back(t.as_table());
      else throw Error(at(v, key) + ": must be a table ([grid]) or tables ([[grid]])");
      for (const toml::table* table : tables) {
        auto& grid = grids.emplace_back();
        if (table->empty()) throw Error(at(*table, key) + ": an empty grid has no cells");
        for (auto&& [gk, gv] : *table) {
          const std::string g(gk.str());
          check_option(gv, "grid", g);
          const auto* list = gv.as_array();
          if (list == nullptr) throw Error(at(gv, "grid." + g) + ": must be a list of values, e.g. [0, 1, 2, 3]");
          if (list->empty()) throw Error(at(gv, "grid." + g) + ": an empty list makes an empty grid");
          if (!list->is_homogeneous()) throw Error(at(gv, "grid." + g) + ": mixes values of different types");
          auto& values = grid[g];
          where[g] = at(gv, "grid." + g);
          for (const auto& item : *list) {
            values.push_back(scalar_text(item, at(item, "grid." + g)));
            if (std::count(values.begin(), values.end(), values.back()) > 1)
              throw Error(at(item, "grid." + g) + ": the value '" + values.back() + "' twice would make duplicate cells");
          }
        }
      }
    } else {
      throw Error(at(v, key) + ": unknown key (a sweep file has name, [budget], [fixed] and [grid])");
    }
  }
  if (grids.empty()) throw Error(file.string() + ": no [grid] (an empty grid has no cells; give at least the seeds)");
  for (const auto& grid : grids)
    for (const auto& [f, value] : fixed)
      if (grid.count(f)) throw Error(where[f] + ": " + f + " is both in [fixed] and in [grid]");
  // the domain and the method of every cell must exist
  std::vector<std::string> domains, methods;
  for (const auto& [f, value] : fixed) {
    if (f == "domain") domains.push_back(value);
    if (f == "method") methods.push_back(value);
  }
  for (const auto& grid : grids) {
    if (grid.count("domain")) domains.insert(domains.end(), grid.at("domain").begin(), grid.at("domain").end());
    if (grid.count("method")) methods.insert(methods.end(), grid.at("method").begin(), grid.at("method").end());
    if (!grid.count("domain") && std::none_of(fixed.begin(), fixed.end(), [](const auto& f) { return f.first == "domain"; }))
      throw Error(file.string() + ": no domain (in [fixed] or in every [[grid]])");
  }
  const auto checked = [&](const std::string& key, const std::vector<std::string>& names, const auto& check) {
    for (const auto& n : names) {
      try {
        check(n);
      } catch (const Error& e) {
        throw Error(where[key] + ": " + e.what());
      }
    }
  };
  checked("domain", domains, context.check_domain);
  checked("method", methods, context.check_method);
  if (budget_scale != 1.0 && !env_steps) throw Error(file.string() + ": --budget-scale needs the budget in [budget] env_steps");
  if (env_steps) {
    const long long scaled = std::max(1LL, std::llround(static_cast<double>(*env_steps) * budget_scale));
    fixed.emplace_back("env_steps", std::to_string(scaled));
  }
  std::set<std::string> ids;
  for (auto& grid : grids) {
    // the order of the grid's keys: domain, method, the others by name, seed last
    std::vector<std::string> keys;
    for (const char* first : {"domain", "method"})
      if (grid.count(first)) keys.push_back(first);
    for (const auto& [g, values] : grid)
      if (g != "domain" && g != "method" && g != "seed") keys.push_back(g);
    if (grid.count("seed")) keys.push_back("seed");
    std::size_t total = 1;
    for (const auto& k : keys) {
      total *= grid[k].size();
      if (total > 1000000) throw Error(file.string() + ": a grid has more than 1,000,000 cells");
    }
    for (std::size_t index = 0; index < total; ++index) {
      SweepCell cell;
      cell.index = static_cast<int>(sweep.cells.size());
      std::size_t rest = index;
      std::vector<std::pair<std::string, std::string>> chosen(keys.size());
      for (std::size_t i = keys.size(); i-- > 0;) {  // the first key varies slowest
        const auto& values = grid[keys[i]];
        chosen[i] = {keys[i], values[rest % values.size()]};
        rest /= values.size();
      }
      for (const auto& [k, value] : chosen) {
        std::string part = (k == "domain" || k == "method") ? value : dashes(k) + "-" + value;
        for (auto& c : part)
          if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '+' && c != '-') c = '-';
        cell.id += (cell.id.empty() ? "" : "_") + part;
      }
      if (!ids.insert(cell.id).second) throw Error(file.string() + ": two cells have the id " + cell.id + " (the grids overlap)");
      cell.options = fixed;
      cell.options.insert(cell.options.end(), chosen.begin(), chosen.end());
      if (context.check_cell) {  // a method on a domain whose actions it does not support is refused now, not when run
        std::string domain, method;  // no method: cosil train's default
        for (const auto& [k, value] : cell.options) {
          if (k == "domain") domain = value;
          if (k == "method") method = value;
        }
        try {
          context.check_cell(domain, method);
        } catch (const Error& e) {
          throw Error((where.count("method") ? where["method"] : file.string()) + ": cell " + cell.id + ": " + e.what());
        }
      }
      sweep.cells.push_back(std::move(cell));
      if (sweep.cells.size() > 1000000) throw Error(file.string() + ": the grids have more than 1,000,000 cells");
    }
  }
  return sweep;
}

namespace {

std::vector<std::string> train_arguments(const SweepCell& cell, const fs::path& dir, int threads, bool resume) {
  if (resume) return {"train", "--resume", dir.string()};
  std::vector<std::string> a{"train"};
  for (const auto& [k, v] : cell.options) {
    a.push_back("--" + dashes(k));
    a.push_back(v);
  }
  for (const std::string& x : {std::string("--threads"), std::to_string(threads), std::string("--out"), dir.string(), std::string("--overwrite")})
    a.push_back(x);
  return a;
}

std::string shell_line(const fs::path& program, const std::vector<std::string>& args) {
  std::string line = program.filename().string();
  for (const auto& a : args) line += " " + a;
  return line;
}

}  // namespace

namespace {

/// "24-27,0-3" → the cell indices it names, in the order given (a cell named twice runs once, where it first
/// appears): the order the sweep runs them in, so that a machine with a few hours picks which cells come first.
/// Every index must be a cell of the sweep.
std::vector<int> parse_cell_list(const std::string& text, std::size_t cells) {
  std::vector<int> chosen;
  std::vector<bool> named(cells, false);
  const auto take = [&](int i) {
    if (!named[static_cast<std::size_t>(i)]) chosen.push_back(i);
    named[static_cast<std::size_t>(i)] = true;
  };
  std::size_t at = 0;
  const auto bad = [&](const std::string& why) { return Error("--cells '" + text + "': " + why); };
  const auto number = [&](const std::string& v) {
    int x = -1;
    const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
    if (v.empty() || r.ec != std::errc() || r.ptr != v.data() + v.size() || x < 0) throw bad("'" + v + "' is not a cell index");
    if (static_cast<std::size_t>(x) >= cells)
      throw bad("cell " + v + " does not exist (the sweep has cells 0 to " + std::to_string(cells - 1) + ")");
    return x;
  };
  if (text.empty()) throw bad("names no cell");
  while (at <= text.size()) {
    const auto comma = std::min(text.find(',', at), text.size());
    const std::string part = text.substr(at, comma - at);
    const auto dash = part.find('-');
    if (dash == std::string::npos) take(number(part));
    else {
      const int lo = number(part.substr(0, dash)), hi = number(part.substr(dash + 1));
      if (hi < lo) throw bad("the range " + part + " is empty");
      for (int i = lo; i <= hi; ++i) take(i);
    }
    at = comma + 1;
  }
  return chosen;
}

/// The indices, in their order, as the shortest list of ranges ("0-2,5", "24-27,0-3").
std::string cell_list_text(const std::vector<int>& cells) {
  std::string t;
  for (std::size_t i = 0; i < cells.size();) {
    std::size_t j = i;
    while (j + 1 < cells.size() && cells[j + 1] == cells[j] + 1) ++j;
    t += (t.empty() ? "" : ",") + std::to_string(cells[i]) + (j > i ? "-" + std::to_string(cells[j]) : "");
    i = j + 1;
  }
  return t;
}

/// The cluster's MaxArraySize (from `scontrol show config`); 0 when it cannot be asked.
int cluster_max_array_size() {
  const auto [out, code] = run_capturing("scontrol show config");
  if (code != 0) return 0;
  const auto at = out.find("MaxArraySize");
  if (at == std::string::npos) return 0;
  const auto eq = out.find('=', at);
  if (eq == std::string::npos) return 0;
  return std::atoi(out.c_str() + eq + 1);
}

/// What `--slurm` needs: the sbatch settings and how cells are packed into array tasks.
struct SlurmSettings {
  bool on = false, dry_run = false;
  std::string partition, time, account, qos;
  std::vector<std::string> sbatch_options;  // passed through (--sbatch-option=--mem=4G, repeatable)
  int cpus_per_task = 0, max_parallel = 0, max_array_size = 0, cells_per_task = 1;
};

/// Writes DIR/slurm/STAMP/{a copy of the sweep file, tasks.txt, job.sbatch} for the cells not finished yet and submits the
/// job array (or, with --dry-run, says how). One array task runs one line of tasks.txt — a few cells, packed when
/// the array would exceed the cluster's MaxArraySize — as `cosil sweep COPY --cells LIST` on its allocation:
/// the same resume rules and result files as a local sweep, so that --status reads completion from the files.
int submit_to_slurm(const Sweep& sweep, const fs::path& file, const fs::path& dir, const std::vector<const SweepCell*>& waiting,
                    const SlurmSettings& slurm, int threads, double scale, const SweepContext& context) {
  if (waiting.empty()) {
    std::printf("sweep %s: every cell has finished; nothing to submit\n", sweep.name.c_str());
    return 0;
  }
  const int cpus = slurm.cpus_per_task > 0 ? slurm.cpus_per_task : threads;
  if (cpus % threads != 0)
    throw Error("--cpus-per-task " + std::to_string(cpus) + " is not a multiple of --threads-per-run " + std::to_string(threads) +
                " (each array task runs cpus-per-task / threads-per-run cells at a time)");
  int max_array = slurm.max_array_size;
  std::string max_array_source = "--max-array-size";
  if (max_array == 0) {
    max_array = cluster_max_array_size();
    max_array_source = "the cluster's MaxArraySize (scontrol show config)";
    if (max_array <= 0) {
      max_array = 1001;
      max_array_source = "Slurm's default MaxArraySize (scontrol could not say; --max-array-size sets it)";
    }
  }
  const std::size_t n = waiting.size();
  // array indices run from 0 to MaxArraySize - 1: pack as many cells per task as it takes to stay within that
  const std::size_t per_task = std::max<std::size_t>(static_cast<std::size_t>(slurm.cells_per_task),
                                                     (n + static_cast<std::size_t>(max_array) - 1) / static_cast<std::size_t>(max_array));
  const std::size_t tasks = (n + per_task - 1) / per_task;
  char stamp[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&t));
  fs::path sub = fs::absolute(dir) / "slurm" / stamp;
  for (int k = 2; fs::exists(sub); ++k) sub = fs::absolute(dir) / "slurm" / (std::string(stamp) + "-" + std::to_string(k));
  fs::create_directories(sub);
  fs::create_directories(fs::absolute(dir) / "logs");  // sbatch's --output folder must exist before the job starts
  // the task's copy of the sweep file (same name: a file without `name` names its sweep by it): what was submitted
  // runs, even if the file is edited meanwhile
  const fs::path copy = sub / file.filename();
  io::write_atomically(copy, io::read_all(file));
  std::string lines;
  for (std::size_t k = 0; k < tasks; ++k) {
    std::vector<int> cells;
    for (std::size_t i = k * per_task; i < std::min(n, (k + 1) * per_task); ++i) cells.push_back(waiting[i]->index);
    lines += cell_list_text(cells) + "\n";
  }
  io::write_atomically(sub / "tasks.txt", std::vector<unsigned char>(lines.begin(), lines.end()));
  const int jobs = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(cpus / threads), per_task));
  char scale_buffer[64];  // the shortest text that reads back as the same double
  const std::string scale_text(scale_buffer, std::to_chars(scale_buffer, scale_buffer + sizeof scale_buffer, scale).ptr);
  std::string script = "#!/bin/bash\n# cosil sweep " + sweep.name + ": " + std::to_string(n) + " cells in " + std::to_string(tasks) +
                       " array tasks of at most " + std::to_string(per_task) + " (written by cosil sweep --slurm)\n";
  script += "#SBATCH --job-name=" + shell_quote("cosil-" + sweep.name) + "\n";
  script += "#SBATCH --array=0-" + std::to_string(tasks - 1) + (slurm.max_parallel > 0 ? "%" + std::to_string(slurm.max_parallel) : "") + "\n";
  script += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=" + std::to_string(cpus) + "\n";
  script += "#SBATCH --output=" + (fs::absolute(dir) / "logs" / "slurm-%A_%a.out").string() + "\n";
  if (!slurm.partition.empty()) script += "#SBATCH --partition=" + slurm.partition + "\n";
  if (!slurm.time.empty()) script += "#SBATCH --time=" + slurm.time + "\n";
  if (!slurm.account.empty()) script += "#SBATCH --account=" + slurm.account + "\n";
  if (!slurm.qos.empty()) script += "#SBATCH --qos=" + slurm.qos + "\n";
  for (const auto& o : slurm.sbatch_options) script += "#SBATCH " + o + "\n";
  script +=
      "set -euo pipefail\n"
      "# this task's cells: line SLURM_ARRAY_TASK_ID + 1 of tasks.txt\n"
      "cells=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " + shell_quote((sub / "tasks.txt").string()) + ")\n"
      "[ -n \"$cells\" ] || { echo \"tasks.txt has no line for array task $SLURM_ARRAY_TASK_ID\" >&2; exit 2; }\n"
      "# --no-pin: the cluster places the task on its CPUs (or does not: pinning here could put two tasks on one core)\n"
      "exec " + shell_quote(context.program.string()) + " sweep " + shell_quote(copy.string()) + " --out " +
      shell_quote(fs::absolute(dir).string()) + " --budget-scale " + scale_text + " --threads-per-run " + std::to_string(threads) +
      " --jobs " + std::to_string(jobs) + " --no-pin --cells \"$cells\"\n";
  const fs::path job = sub / "job.sbatch";
  io::write_atomically(job, std::vector<unsigned char>(script.begin(), script.end()));
  fs::permissions(job, fs::perms::owner_exec | fs::perms::group_exec | fs::perms::others_exec, fs::perm_options::add);
  std::printf("sweep %s: %zu cells to run as %zu array tasks of at most %zu cell(s) (%s: %d), %d cpu(s) per task -> %s\n",
              sweep.name.c_str(), n, tasks, per_task, max_array_source.c_str(), max_array, cpus, job.string().c_str());
  const std::string command = "sbatch --parsable " + shell_quote(job.string());
  if (slurm.dry_run) {
    std::printf("not submitted (--dry-run); to submit: %s\n", command.c_str());
    return 0;
  }
  const auto [out, code] = run_capturing(command);
  if (code != 0) throw Error("sbatch refused the job array (exit status " + std::to_string(code) + "): " + out);
  const std::string id = out.substr(0, out.find_first_not_of("0123456789"));
  if (id.empty()) throw Error("sbatch answered without a job id: " + out);
  io::write_atomically(sub / "job_id", std::vector<unsigned char>(id.begin(), id.end()));
  std::printf("submitted job %s; follow it with: squeue -j %s; cosil sweep %s --out %s --status\n", id.c_str(), id.c_str(),
              file.string().c_str(), dir.string().c_str());
  std::fflush(stdout);
  return 0;
}

std::atomic<int> sweep_signal{0};
extern "C" void on_sweep_signal(int s) { sweep_signal.store(s); }

}  // namespace

int sweep_command(int argc, char** argv, const SweepContext& context) {
  std::string file, out, cell_text;
  int jobs = 0, threads = 1;
  double scale = 1.0;
  bool list = false, status = false, pin = true;
  SlurmSettings slurm;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw Error("option " + a + " needs a value");
      return argv[++i];
    };
    const auto integer = [&](const std::string& v, int lo, int hi) {
      int x = 0;
      const auto r = std::from_chars(v.data(), v.data() + v.size(), x);
      if (v.empty() || r.ec != std::errc() || r.ptr != v.data() + v.size() || x < lo || x > hi)
        throw Error(a + " = '" + v + "': must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      return x;
    };
    const auto word = [&]() {  // an sbatch setting: one line of the script, no spaces
      const std::string v = value();
      if (v.empty() || std::any_of(v.begin(), v.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)) || std::iscntrl(static_cast<unsigned char>(c)); }))
        throw Error(a + " = '" + v + "': must be one word (no spaces or control characters)");
      slurm.on = true;
      return v;
    };
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: cosil sweep FILE [--out DIR] [--jobs N] [--threads-per-run T] [--budget-scale S] [--cells LIST]\n"
          "                        [--list] [--status] [--no-pin]\n"
          "       cosil sweep FILE --slurm [--partition P] [--time T] [--account A] [--qos Q] [--cpus-per-task C]\n"
          "                        [--max-parallel K] [--max-array-size M] [--cells-per-task N] [--sbatch-option OPT]...\n"
          "                        [--dry-run]\n"
          "Expands the sweep file's grid (TOML: name, [budget] env_steps, [fixed] and [grid] options of cosil train)\n"
          "into cells and runs each as `cosil train` into DIR/CELL_ID (default DIR: runs/sweeps/NAME), N at a time\n"
          "(default: cores / T), each pinned to its own T cores (--no-pin: not). Run it again after a stop or a crash:\n"
          "finished cells are skipped, unfinished ones continue with --resume. A failed cell is reported with its log\n"
          "(DIR/logs/CELL_ID.log) and does not stop the others. --list prints the cells and their commands;\n"
          "--status counts finished, running, started, failed and waiting cells from the result files. --budget-scale\n"
          "multiplies every cell's env_steps (a smaller machine). --cells 24-27,0-3 takes only those cells, in that\n"
          "order (which to run first when the machine has a few hours).\n"
          "--slurm writes a job array over the unfinished cells (of --cells, if given) to DIR/slurm/STAMP/job.sbatch\n"
          "and submits it with sbatch: each array task runs its cells with this program (same resume rules, same\n"
          "files); cells are packed several per task when the array would exceed MaxArraySize (from scontrol, or\n"
          "--max-array-size), or with --cells-per-task; --max-parallel K runs at most K tasks at once; --dry-run\n"
          "writes the script only.\n"
          "Then: cosil summarize DIR --markdown, cosil plot DIR --out FIG.png.\n");
      return 0;
    }
    if (a == "--out") out = value();
    else if (a == "--jobs") jobs = integer(value(), 1, 1024);
    else if (a == "--threads-per-run") threads = integer(value(), 1, 256);
    else if (a == "--budget-scale") {
      const std::string v = value();
      char* end = nullptr;
      scale = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !std::isfinite(scale) || scale <= 0 || scale > 100)
        throw Error("--budget-scale = '" + v + "': must be a number in (0, 100]");
    } else if (a == "--cells") cell_text = value();
    else if (a == "--list") list = true;
    else if (a == "--status") status = true;
    else if (a == "--no-pin") pin = false;
    else if (a == "--slurm") slurm.on = true;
    else if (a == "--dry-run") slurm.on = slurm.dry_run = true;
    else if (a == "--partition") slurm.partition = word();
    else if (a == "--time") slurm.time = word();
    else if (a == "--account") slurm.account = word();
    else if (a == "--qos") slurm.qos = word();
    else if (a == "--sbatch-option") {
      const std::string v = word();
      if (v.rfind("--", 0) != 0) throw Error("--sbatch-option = '" + v + "': an sbatch option starts with -- (e.g. --mem=4G)");
      for (const char* owned : {"--array", "--output", "--cpus-per-task", "--ntasks", "--job-name"})
        if (v.rfind(owned, 0) == 0) throw Error("--sbatch-option = '" + v + "': cosil sweep sets " + owned + " itself");
      slurm.sbatch_options.push_back(v);
    } else if (a == "--cpus-per-task") slurm.on = true, slurm.cpus_per_task = integer(value(), 1, 4096);
    else if (a == "--max-parallel") slurm.on = true, slurm.max_parallel = integer(value(), 1, 1000000);
    else if (a == "--max-array-size") slurm.on = true, slurm.max_array_size = integer(value(), 1, 100000000);
    else if (a == "--cells-per-task") slurm.on = true, slurm.cells_per_task = integer(value(), 1, 1000000);
    else if (a.rfind("--", 0) == 0) throw Error("unknown option " + a + " (see cosil sweep --help)");
    else if (file.empty()) file = a;
    else throw Error("one sweep file at a time ('" + file + "' and '" + a + "')");
  }
  if (file.empty()) throw Error("cosil sweep needs a sweep file (see cosil sweep --help)");
  if (slurm.on && (list || status)) throw Error("--slurm submits the sweep; --list and --status are separate commands");
  if (slurm.on && jobs != 0) throw Error("--slurm: each array task runs --cpus-per-task / --threads-per-run cells at a time, not --jobs");
  const Sweep sweep = Sweep::read(file, context, scale);
  const fs::path dir = out.empty() ? fs::path("runs") / "sweeps" / sweep.name : fs::path(out);
  std::vector<const SweepCell*> selected;
  if (cell_text.empty())
    for (const auto& c : sweep.cells) selected.push_back(&c);
  else
    for (const int i : parse_cell_list(cell_text, sweep.cells.size())) selected.push_back(&sweep.cells[static_cast<std::size_t>(i)]);
  const std::string of_sweep = cell_text.empty() ? "" : " (cells " + cell_text + " of " + std::to_string(sweep.cells.size()) + ")";
  if (list) {
    for (const SweepCell* c : selected)
      std::printf("%4d  %-40s %s\n", c->index, c->id.c_str(), shell_line(context.program, train_arguments(*c, dir / c->id, threads, false)).c_str());
    return 0;
  }
  int done = 0, started = 0, failed = 0, running = 0;
  std::vector<const SweepCell*> waiting;  // the cells not finished yet, in sweep order
  std::vector<std::string> notes;         // --status: the failed and running cells
  for (const SweepCell* c : selected) {
    const fs::path d = dir / c->id;
    if (finished(d)) {
      ++done;
      continue;
    }
    if (const std::string who = RunFolderLock::holder(d); !who.empty()) {
      ++running;
      notes.push_back("  running: " + c->id + " (" + who + ")");
    } else if (fs::exists(dir / "logs" / (c->id + ".failed"))) {
      ++failed;
      notes.push_back("  failed: " + c->id + " (log " + (dir / "logs" / (c->id + ".log")).string() + ")");
    } else if (resumable(d)) ++started;
    waiting.push_back(c);
  }
  if (status) {
    std::printf("sweep %s (%s)%s: %zu cells: %d finished, %d running, %d started (will resume), %d failed, %zu waiting\n",
                sweep.name.c_str(), dir.string().c_str(), of_sweep.c_str(), selected.size(), done, running, started, failed,
                waiting.size() - static_cast<std::size_t>(running + started + failed));
    for (const auto& n : notes) std::printf("%s\n", n.c_str());
    return 0;
  }
  if (slurm.on) return submit_to_slurm(sweep, file, dir, waiting, slurm, threads, scale, context);
  // the pool: N runs of T threads, each pinned to its own cores among those this process may use
  std::vector<int> cpus;
  {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (::sched_getaffinity(0, sizeof allowed, &allowed) == 0)
      for (int c = 0; c < CPU_SETSIZE; ++c)
        if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
    if (cpus.empty())
      for (long c = 0; c < ::sysconf(_SC_NPROCESSORS_ONLN); ++c) cpus.push_back(static_cast<int>(c));
  }
  const long cores = static_cast<long>(cpus.size());
  if (jobs == 0) jobs = std::max(1, static_cast<int>(cores / threads));
  if (pin && static_cast<long>(jobs) * threads > cores)
    throw Error("--jobs " + std::to_string(jobs) + " x --threads-per-run " + std::to_string(threads) + " needs " +
                std::to_string(jobs * threads) + " cores; this process may use " + std::to_string(cores) +
                " (runs never share a core; --no-pin leaves the placement to the system)");
  fs::create_directories(dir / "logs");
  std::printf("sweep %s%s: %zu cells, %d finished, %zu to run (%d to resume); %d at a time x %d thread(s) -> %s\n", sweep.name.c_str(),
              of_sweep.c_str(), selected.size(), done, waiting.size(), started, jobs, threads, dir.string().c_str());
  std::fflush(stdout);
  // SIGINT (Ctrl-C) and SIGTERM (kill, Slurm's time limit, scancel) stop the sweep: it starts nothing more and
  // passes the signal on as a Ctrl-C to its runs, which checkpoint and stop. No SA_RESTART: waitpid must return.
  sweep_signal.store(0);
  struct sigaction action {}, previous_int{}, previous_term{};
  action.sa_handler = on_sweep_signal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, &previous_int);
  ::sigaction(SIGTERM, &action, &previous_term);
  const auto interrupted = [] { return sweep_signal.load() != 0; };
  struct Slot {
    pid_t pid = 0;
    const SweepCell* cell = nullptr;
    std::chrono::steady_clock::time_point start;
  };
  std::vector<Slot> slots(static_cast<std::size_t>(jobs));
  std::size_t next = 0;
  int ran = 0, failures = 0, live = 0;
  bool passed_on = false;
  double seconds_per_cell = 0;
  const auto launch = [&](std::size_t s) {
    const SweepCell& c = *waiting[next++];
    const fs::path d = dir / c.id;
    const bool resume = resumable(d) && !finished(d);
    const auto args = train_arguments(c, d, threads, resume);
    fs::remove(dir / "logs" / (c.id + ".failed"));
    const std::string log = (dir / "logs" / (c.id + ".log")).string();
    const pid_t pid = ::fork();
    if (pid < 0) throw Error(std::string("cannot start a cell: fork: ") + std::strerror(errno));
    if (pid == 0) {
      // if the sweep dies (even by SIGKILL), its runs get a Ctrl-C: each checkpoints and stops, and the sweep run
      // again resumes them (instead of finding their folders locked by orphans)
      ::prctl(PR_SET_PDEATHSIG, SIGINT);
      if (::getppid() == 1) ::_exit(130);  // the sweep died before prctl took effect
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      if (pin) {
        cpu_set_t set;
        CPU_ZERO(&set);
        for (int t = 0; t < threads; ++t) CPU_SET(cpus[(s * static_cast<std::size_t>(threads) + static_cast<std::size_t>(t)) % cpus.size()], &set);
        ::sched_setaffinity(0, sizeof set, &set);
      }
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::close(fd);
      }
      std::vector<char*> cargs{const_cast<char*>(context.program.c_str())};
      for (const auto& x : args) cargs.push_back(const_cast<char*>(x.c_str()));
      cargs.push_back(nullptr);
      ::execv(context.program.c_str(), cargs.data());
      std::fprintf(stderr, "cosil sweep: cannot run %s: %s\n", context.program.c_str(), std::strerror(errno));
      ::_exit(127);
    }
    slots[s] = {pid, &c, std::chrono::steady_clock::now()};
    ++live;
    std::printf("  start  %s%s\n", c.id.c_str(), resume ? " (resumed)" : "");
    std::fflush(stdout);
  };
  for (std::size_t s = 0; s < slots.size() && next < waiting.size(); ++s) launch(s);
  while (live > 0) {
    if (interrupted() && !passed_on) {  // a Ctrl-C from a terminal reached the runs already; a kill did not
      for (const Slot& s : slots)
        if (s.pid > 0) ::kill(s.pid, SIGINT);
      passed_on = true;
    }
    int wstatus = 0;
    const pid_t pid = ::waitpid(-1, &wstatus, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = std::find_if(slots.begin(), slots.end(), [&](const Slot& s) { return s.pid == pid; });
    if (it == slots.end()) continue;
    --live;
    const SweepCell& c = *it->cell;
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->start).count();
    const int code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
    it->pid = 0;
    if (code == 0 && finished(dir / c.id)) {
      ++ran;
      seconds_per_cell += (took - seconds_per_cell) / ran;
      const std::size_t left = waiting.size() - next + static_cast<std::size_t>(live);
      std::printf("  done   %s (%s) — %d/%zu finished, %d running, %d failed, ETA %s\n", c.id.c_str(), duration(took).c_str(),
                  done + ran, selected.size(), live, failures,
                  duration(seconds_per_cell * static_cast<double>(left) / jobs).c_str());
    } else if (code == 130 || interrupted()) {
      std::printf("  interrupted %s (its checkpoint is kept)\n", c.id.c_str());
    } else {
      ++failures;
      const std::string why = "exit status " + std::to_string(code);
      io::write_atomically(dir / "logs" / (c.id + ".failed"), std::vector<unsigned char>(why.begin(), why.end()));
      std::printf("  FAILED %s (%s); the end of %s:\n%s", c.id.c_str(), why.c_str(), (dir / "logs" / (c.id + ".log")).string().c_str(),
                  tail_of(dir / "logs" / (c.id + ".log"), 5).c_str());
    }
    std::fflush(stdout);
    if (!interrupted() && next < waiting.size()) launch(static_cast<std::size_t>(it - slots.begin()));
  }
  ::sigaction(SIGINT, &previous_int, nullptr);
  ::sigaction(SIGTERM, &previous_term, nullptr);
  if (interrupted()) {
    std::printf("sweep %s%s interrupted: %d finished; run the same command again to go on (unfinished cells resume)\n",
                sweep.name.c_str(), of_sweep.c_str(), done + ran);
    return 130;
  }
  std::printf("sweep %s%s: %d/%zu cells finished, %d failed -> %s (cosil summarize %s --markdown; cosil plot %s --out FIG.png)\n",
              sweep.name.c_str(), of_sweep.c_str(), done + ran, selected.size(), failures, dir.string().c_str(), dir.string().c_str(),
              dir.string().c_str());
  return failures > 0 ? 1 : 0;
}

}  // namespace cosil::app
