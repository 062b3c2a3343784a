// cosil/core/error.hpp — the library's error type and argument checks.
//
// Every rejected value names itself: `require(lr > 0, "learning_rate", lr, "must be > 0")` throws
// `cosil::Error("learning_rate = -0.1: must be > 0")`. Errors are exceptions (std::invalid_argument for bad
// input, std::runtime_error for I/O and corrupt files) so a training program can report and exit cleanly.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cosil {

/// Bad input: a wrong dimension, an out-of-range hyperparameter, an unknown name.
class Error : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

/// A file that cannot be read or written, or whose contents are corrupt.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
template <class... Parts>
std::string concat(const Parts&... parts) {
  std::ostringstream out;
  (out << ... << parts);
  return out.str();
}
}  // namespace detail

/// Throws cosil::Error("<name> = <value>: <why>") unless `ok`.
template <class Value>
inline void require(bool ok, std::string_view name, const Value& value, std::string_view why) {
  if (!ok) throw Error(detail::concat(name, " = ", value, ": ", why));
}

}  // namespace cosil
