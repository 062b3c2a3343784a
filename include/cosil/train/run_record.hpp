// cosil/train/run_record.hpp — the configuration of a run as text: `run.cfg` (one `key=value` per line) and
// JSON members for summary.json, both generated from the one field list of each configuration
// (visit_fields(LearnerConfig&), visit_fields(TrainConfig&)). Reading is strict: an unknown key, a missing key,
// a repeated key or a value that does not parse is refused with the file, the line and the key.
#pragma once

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/core/io.hpp"
#include "cosil/learner/config.hpp"

namespace cosil::record {

// ---- one value as text ---------------------------------------------------------------------------------------
/// The shortest text that reads back as exactly `v` (0.9, not 0.90000000000000002).
inline std::string format(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
inline std::string format(int v) { return std::to_string(v); }
inline std::string format(long v) { return std::to_string(v); }
inline std::string format(std::uint64_t v) { return std::to_string(v); }
inline std::string format(const std::string& v) { return v; }
inline std::string format(const std::optional<double>& v) { return v ? format(*v) : std::string(); }
/// The learner's choice enums (AlphaMode, DivergenceForm): their names, and all_values(E{}) lists them.
template <class E>
  requires std::is_enum_v<E> && requires(E e) { to_string(e); all_values(e); }
std::string format(E e) {
  return to_string(e);
}

/// Parses `text` into `out`; false when it is not a complete value of that type.
inline bool parse(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (*end != '\0' || errno == ERANGE || !std::isfinite(v)) return false;
  out = v;
  return true;
}
template <class I>
  requires std::is_integral_v<I>
bool parse(const std::string& text, I& out) {
  if (text.empty() || (std::is_unsigned_v<I> && text[0] == '-')) return false;
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (*end != '\0' || errno == ERANGE) return false;
  if (v < static_cast<long long>(std::numeric_limits<I>::min()) ||
      (v > 0 && static_cast<unsigned long long>(v) > static_cast<unsigned long long>(std::numeric_limits<I>::max())))
    return false;
  out = static_cast<I>(v);
  return true;
}
inline bool parse(const std::string& text, std::string& out) {
  out = text;
  return true;
}
inline bool parse(const std::string& text, std::optional<double>& out) {
  if (text.empty()) {
    out.reset();
    return true;
  }
  double v = 0;
  if (!parse(text, v)) return false;
  out = v;
  return true;
}
template <class E>
  requires std::is_enum_v<E> && requires(E e) { to_string(e); all_values(e); }
bool parse(const std::string& text, E& out) {
  for (E m : all_values(E{}))
    if (text == to_string(m)) {
      out = m;
      return true;
    }
  return false;
}

/// A JSON value for summary.json.
inline std::string json(double v) { return std::isfinite(v) ? format(v) : "null"; }
template <class I>
  requires std::is_integral_v<I>
std::string json(I v) {
  return std::to_string(v);
}
inline std::string json(const std::string& v) {
  std::string s = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') s += '\\';
    s += c;
  }
  return s + "\"";
}
inline std::string json(const std::optional<double>& v) { return v ? json(*v) : "null"; }
template <class E>
  requires std::is_enum_v<E> && requires(E e) { to_string(e); all_values(e); }
std::string json(E e) {
  return json(std::string(to_string(e)));
}

// ---- a whole configuration -------------------------------------------------------------------------------------
/// Appends `key=value` lines for every field of `config` (anything with visit_fields).
template <class C>
void append_lines(const C& config, std::string& out) {
  visit_fields(config, [&](const char* name, const auto& value, const char*) { out += std::string(name) + "=" + format(value) + "\n"; });
}

/// `"name": value` members, comma separated, for every field of `config`.
template <class C>
std::string json_members(const C& config) {
  std::string out;
  visit_fields(config, [&](const char* name, const auto& value, const char*) {
    out += (out.empty() ? "" : ", ") + std::string("\"") + name + "\": " + json(value);
  });
  return out;
}

/// The key=value pairs of a run.cfg, each with its line number.
struct KeyValues {
  std::filesystem::path file;
  std::map<std::string, std::pair<std::string, int>> values;  // key → (value, line)
  std::map<std::string, bool> used;

  static KeyValues read(const std::filesystem::path& file) {
    KeyValues kv;
    kv.file = file;
    const auto bytes = io::read_all(file);
    require(bytes.size() <= (1u << 20), "run.cfg size", bytes.size(), "bytes exceeds 1 MiB (not a run.cfg)");
    std::istringstream in(std::string(bytes.begin(), bytes.end()));
    std::string line;
    int number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (line.empty() || line[0] == '#') continue;
      const auto eq = line.find('=');
      if (eq == std::string::npos || eq == 0)
        throw IoError(file.string() + ":" + std::to_string(number) + ": malformed line '" + line + "' (expected key=value)");
      const std::string key = line.substr(0, eq);
      if (kv.values.count(key)) throw IoError(file.string() + ":" + std::to_string(number) + ": key '" + key + "' repeated");
      kv.values[key] = {line.substr(eq + 1), number};
    }
    return kv;
  }

  /// Reads a key under the name a field had before it was renamed (files written by older versions).
  void rename(const std::string& old_key, const std::string& new_key) {
    auto it = values.find(old_key);
    if (it == values.end() || values.count(new_key)) return;
    values[new_key] = it->second;
    values.erase(it);
  }

  /// A key that files written before it existed lack: absent, it reads as `value` (the behaviour those runs had).
  void absent_means(const std::string& key, const std::string& value) {
    if (!values.count(key)) values[key] = {value, 0};
  }

  /// The raw value of `key`; an error naming it when absent.
  const std::string& text(const std::string& key) {
    auto it = values.find(key);
    if (it == values.end()) throw IoError(file.string() + ": missing key '" + key + "'");
    used[key] = true;
    return it->second.first;
  }

  template <class T>
  void get(const std::string& key, T& out) {
    const std::string& v = text(key);
    if (!parse(v, out))
      throw IoError(file.string() + ":" + std::to_string(values[key].second) + ": key '" + key + "' has a malformed value '" + v + "'");
  }

  /// Fills every field of `config` from its key.
  template <class C>
  void fill(C& config) {
    visit_fields(config, [&](const char* name, auto& value, const char*) { get(name, value); });
  }

  /// Refuses any key that no field read.
  void refuse_unknown() const {
    for (const auto& [key, value] : values)
      if (!used.count(key))
        throw IoError(file.string() + ":" + std::to_string(value.second) + ": unknown key '" + key + "'");
  }
};

}  // namespace cosil::record
