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

std::atomic<bool> sweep_interrupted{false};
extern "C" void on_sweep_sigint(int) { sweep_interrupted.store(true); }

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

int sweep_command(int argc, char** argv, const SweepContext& context) {
  std::string file, out;
  int jobs = 0, threads = 1;
  double scale = 1.0;
  bool list = false, status = false;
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
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: cosil sweep FILE [--out DIR] [--jobs N] [--threads-per-run T] [--budget-scale S] [--list] [--status]\n"
          "Expands the sweep file's grid (TOML: name, [budget] env_steps, [fixed] and [grid] options of cosil train)\n"
          "into cells and runs each as `cosil train` into DIR/CELL_ID (default DIR: runs/sweeps/NAME), N at a time\n"
          "(default: cores / T), each pinned to its own T cores. Run it again after a stop or a crash: finished\n"
          "cells are skipped, unfinished ones continue with --resume. A failed cell is reported with its log\n"
          "(DIR/logs/CELL_ID.log) and does not stop the others. --list prints the cells and their commands;\n"
          "--status counts finished, started, failed and waiting cells from the result files. --budget-scale\n"
          "multiplies every cell's env_steps (a smaller machine). Then: cosil summarize DIR --markdown, cosil plot DIR.\n");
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
    } else if (a == "--list") list = true;
    else if (a == "--status") status = true;
    else if (a.rfind("--", 0) == 0) throw Error("unknown option " + a + " (see cosil sweep --help)");
    else if (file.empty()) file = a;
    else throw Error("one sweep file at a time ('" + file + "' and '" + a + "')");
  }
  if (file.empty()) throw Error("cosil sweep needs a sweep file (see cosil sweep --help)");
  const Sweep sweep = Sweep::read(file, context, scale);
  const fs::path dir = out.empty() ? fs::path("runs") / "sweeps" / sweep.name : fs::path(out);
  if (list) {
    for (const auto& c : sweep.cells)
      std::printf("%4d  %-40s %s\n", c.index, c.id.c_str(), shell_line(context.program, train_arguments(c, dir / c.id, threads, false)).c_str());
    return 0;
  }
  int done = 0, started = 0, failed = 0;
  std::vector<const SweepCell*> waiting;  // the cells not finished yet, in sweep order
  for (const auto& c : sweep.cells) {
    const fs::path d = dir / c.id;
    if (finished(d)) {
      ++done;
      continue;
    }
    if (fs::exists(dir / "logs" / (c.id + ".failed"))) ++failed;
    else if (resumable(d)) ++started;
    waiting.push_back(&c);
  }
  if (status) {
    std::printf("sweep %s (%s): %zu cells: %d finished, %d started (will resume), %d failed, %zu waiting\n", sweep.name.c_str(),
                dir.string().c_str(), sweep.cells.size(), done, started, failed, waiting.size() - static_cast<std::size_t>(started + failed));
    for (const SweepCell* c : waiting)
      if (fs::exists(dir / "logs" / (c->id + ".failed"))) std::printf("  failed: %s (log %s)\n", c->id.c_str(), (dir / "logs" / (c->id + ".log")).string().c_str());
    return 0;
  }
  // the pool: N runs of T threads, each pinned to its own cores
  const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
  if (jobs == 0) jobs = std::max(1, static_cast<int>(cores / threads));
  if (static_cast<long>(jobs) * threads > cores)
    throw Error("--jobs " + std::to_string(jobs) + " x --threads-per-run " + std::to_string(threads) + " needs " +
                std::to_string(jobs * threads) + " cores; this machine has " + std::to_string(cores) + " (runs never share a core)");
  fs::create_directories(dir / "logs");
  std::printf("sweep %s: %zu cells, %d finished, %zu to run (%d to resume); %d at a time x %d thread(s) -> %s\n", sweep.name.c_str(),
              sweep.cells.size(), done, waiting.size(), started, jobs, threads, dir.string().c_str());
  std::fflush(stdout);
  auto previous = std::signal(SIGINT, on_sweep_sigint);
  struct Slot {
    pid_t pid = 0;
    const SweepCell* cell = nullptr;
    std::chrono::steady_clock::time_point start;
  };
  std::vector<Slot> slots(static_cast<std::size_t>(jobs));
  std::size_t next = 0;
  int ran = 0, failures = 0, running = 0;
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
      cpu_set_t set;
      CPU_ZERO(&set);
      for (int t = 0; t < threads; ++t) CPU_SET(static_cast<int>((s * static_cast<std::size_t>(threads) + static_cast<std::size_t>(t)) % static_cast<std::size_t>(cores)), &set);
      ::sched_setaffinity(0, sizeof set, &set);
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
    ++running;
    std::printf("  start  %s%s\n", c.id.c_str(), resume ? " (resumed)" : "");
    std::fflush(stdout);
  };
  for (std::size_t s = 0; s < slots.size() && next < waiting.size(); ++s) launch(s);
  while (running > 0) {
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = std::find_if(slots.begin(), slots.end(), [&](const Slot& s) { return s.pid == pid; });
    if (it == slots.end()) continue;
    --running;
    const SweepCell& c = *it->cell;
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->start).count();
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    it->pid = 0;
    if (code == 0 && finished(dir / c.id)) {
      ++ran;
      seconds_per_cell += (took - seconds_per_cell) / ran;
      const std::size_t left = waiting.size() - next + static_cast<std::size_t>(running);
      std::printf("  done   %s (%s) — %d/%zu finished, %d running, %d failed, ETA %s\n", c.id.c_str(), duration(took).c_str(),
                  done + ran, sweep.cells.size(), running, failures,
                  duration(seconds_per_cell * static_cast<double>(left) / jobs).c_str());
    } else if (code == 130 || sweep_interrupted.load()) {
      std::printf("  interrupted %s (its checkpoint is kept)\n", c.id.c_str());
    } else {
      ++failures;
      const std::string why = "exit status " + std::to_string(code);
      io::write_atomically(dir / "logs" / (c.id + ".failed"), std::vector<unsigned char>(why.begin(), why.end()));
      std::printf("  FAILED %s (%s); the end of %s:\n%s", c.id.c_str(), why.c_str(), (dir / "logs" / (c.id + ".log")).string().c_str(),
                  tail_of(dir / "logs" / (c.id + ".log"), 5).c_str());
    }
    std::fflush(stdout);
    if (!sweep_interrupted.load() && next < waiting.size()) launch(static_cast<std::size_t>(it - slots.begin()));
  }
  std::signal(SIGINT, previous);
  if (sweep_interrupted.load()) {
    std::printf("sweep %s interrupted: %d finished; run the same command again to go on (unfinished cells resume)\n",
                sweep.name.c_str(), done + ran);
    return 130;
  }
  std::printf("sweep %s: %d/%zu cells finished, %d failed -> %s (cosil summarize %s --markdown; cosil plot %s --out FIG.png)\n",
              sweep.name.c_str(), done + ran, sweep.cells.size(), failures, dir.string().c_str(), dir.string().c_str(), dir.string().c_str());
  return failures > 0 ? 1 : 0;
}

}  // namespace cosil::app
