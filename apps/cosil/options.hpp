// The cosil program's command line: `--key value` options, each validated with a message naming it.
#pragma once

#include <cmath>
#include <cstdlib>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cosil/core/error.hpp"

namespace cosil::app {

class Args {
 public:
  /// `allowed`: option name → help text. `flags`: options without a value.
  Args(int argc, char** argv, int first, const std::map<std::string, std::string>& allowed,
       const std::vector<std::string>& flags = {}) {
    for (int i = first; i < argc; ++i) {
      std::string key = argv[i];
      if (key == "--help" || key == "-h") {
        help_ = true;
        continue;
      }
      if (key.rfind("--", 0) != 0) throw Error("unexpected argument '" + key + "' (options start with --)");
      key = key.substr(2);
      const auto eq = key.find('=');
      std::optional<std::string> inline_value;
      if (eq != std::string::npos) {
        inline_value = key.substr(eq + 1);
        key = key.substr(0, eq);
      }
      if (!allowed.count(key)) throw Error("unknown option --" + key + " (see --help)");
      if (std::find(flags.begin(), flags.end(), key) != flags.end()) {
        values_[key] = "1";
        continue;
      }
      if (inline_value) values_[key] = *inline_value;
      else if (i + 1 < argc) values_[key] = argv[++i];
      else throw Error("option --" + key + " needs a value");
    }
  }
  bool help() const { return help_; }
  bool has(const std::string& k) const { return values_.count(k) != 0; }
  /// The options given, by name.
  std::vector<std::string> given() const {
    std::vector<std::string> keys;
    for (const auto& [k, v] : values_) keys.push_back(k);
    return keys;
  }
  std::string str(const std::string& k, const std::string& fallback = "") const {
    auto it = values_.find(k);
    return it == values_.end() ? fallback : it->second;
  }
  std::string choice(const std::string& k, const std::vector<std::string>& allowed, const std::string& fallback) const {
    const std::string v = str(k, fallback);
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw Error("--" + k + " = '" + v + "': must be one of " + list);
    }
    return v;
  }
  long integer(const std::string& k, long fallback, long lo, long hi) const {
    if (!has(k)) return fallback;
    const std::string v = str(k);
    char* end = nullptr;
    const long x = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || x < lo || x > hi)
      throw Error("--" + k + " = '" + v + "': must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return x;
  }
  double real(const std::string& k, double fallback, double lo, double hi, bool lo_open = false) const {
    if (!has(k)) return fallback;
    const std::string v = str(k);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !std::isfinite(x) || x < lo || x > hi || (lo_open && x == lo))
      throw Error("--" + k + " = '" + v + "': must be a number in " + (lo_open ? "(" : "[") + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
    return x;
  }

 private:
  std::map<std::string, std::string> values_;
  bool help_ = false;
};

}  // namespace cosil::app
