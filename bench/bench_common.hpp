// Shared helpers of cosil-bench: argument parsing, timing, machine load, JSON output.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <unistd.h>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cosil/core/error.hpp"

#ifndef COSIL_BUILD_FLAGS
#define COSIL_BUILD_FLAGS "unknown"
#endif

namespace cosil::bench {

/// --key value options with defaults; unknown options and missing values are errors that name them.
class Options {
 public:
  Options(int argc, char** argv, int first, std::map<std::string, std::string> defaults)
      : values_(std::move(defaults)) {
    for (int i = first; i < argc; ++i) {
      std::string key = argv[i];
      if (key == "--help" || key == "-h") {
        help_ = true;
        continue;
      }
      if (key.rfind("--", 0) != 0) throw Error("unexpected argument '" + key + "'");
      key = key.substr(2);
      if (!values_.count(key)) throw Error("unknown option --" + key);
      if (i + 1 >= argc) throw Error("option --" + key + " needs a value");
      values_[key] = argv[++i];
    }
  }
  bool help() const { return help_; }
  const std::string& str(const std::string& key) const { return values_.at(key); }
  int integer(const std::string& key, int lo, int hi) const {
    const std::string& v = str(key);
    std::size_t used = 0;
    int x = 0;
    try {
      x = std::stoi(v, &used);
    } catch (...) {
      used = 0;
    }
    if (used != v.size() || x < lo || x > hi)
      throw Error("--" + key + " = " + v + ": must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return x;
  }
  std::string choice(const std::string& key, const std::vector<std::string>& allowed) const {
    const std::string& v = str(key);
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : "|") + a;
      throw Error("--" + key + " = " + v + ": must be one of " + list);
    }
    return v;
  }
  std::string usage() const {
    std::string u;
    for (const auto& [k, v] : values_) u += "  --" + k + " (default " + v + ")\n";
    return u;
  }

 private:
  std::map<std::string, std::string> values_;
  bool help_ = false;
};

inline double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// (busy jiffies of the machine, jiffies of this process): as the PyTorch scripts, to estimate the load
/// that other processes put on the machine during a timed loop.
struct CpuSample {
  long long machine_busy = 0, self = 0;
  static CpuSample take() {
    CpuSample s;
    std::ifstream stat("/proc/stat");
    std::string cpu;
    long long v[8] = {};
    stat >> cpu;
    for (auto& x : v) stat >> x;
    s.machine_busy = v[0] + v[1] + v[2] + v[5] + v[6] + v[7];
    std::ifstream self("/proc/self/stat");
    std::string content((std::istreambuf_iterator<char>(self)), {});
    std::istringstream rest(content.substr(content.rfind(')') + 2));
    std::string field;
    for (int i = 0; i < 11; ++i) rest >> field;
    long long ut = 0, st = 0;
    rest >> ut >> st;
    s.self = ut + st;
    return s;
  }
};

inline double other_load(const CpuSample& a, const CpuSample& b, double wall) {
  const double hz = static_cast<double>(sysconf(_SC_CLK_TCK));
  const double cpus = static_cast<double>(sysconf(_SC_NPROCESSORS_ONLN));
  return std::max(0.0, ((b.machine_busy - a.machine_busy) - (b.self - a.self)) / hz / (cpus * wall));
}

/// A JSON object written field by field on one line.
class JsonLine {
 public:
  JsonLine& field(const std::string& k, const std::string& v) {
    std::string e;
    for (char c : v) {
      if (c == '"' || c == '\\') e += '\\';
      e += c;
    }
    return raw(k, "\"" + e + "\"");
  }
  JsonLine& field(const std::string& k, const char* v) { return field(k, std::string(v)); }
  JsonLine& field(const std::string& k, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return raw(k, buf);
  }
  JsonLine& field(const std::string& k, int v) { return raw(k, std::to_string(v)); }
  JsonLine& field(const std::string& k, long v) { return raw(k, std::to_string(v)); }
  JsonLine& raw(const std::string& k, const std::string& v) {
    out_ += (out_.empty() ? "{" : ", ") + ("\"" + k + "\": " + v);
    return *this;
  }
  std::string str() const { return out_ + "}"; }

 private:
  std::string out_;
};

}  // namespace cosil::bench
