// Running a shell command from the program: the words of a command line quoted for /bin/sh, and a command's
// output and exit status (cosil plot runs gnuplot, cosil sweep --slurm runs scontrol and sbatch).
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <sys/wait.h>
#include <utility>

#include "cosil/core/error.hpp"

namespace cosil::app {

/// A word for /bin/sh: single-quoted ('\'' for a quote inside), so that nothing in it is expanded.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs `command` with /bin/sh; returns its standard output and error, joined, and its exit status (128 when it
/// did not exit normally).
inline std::pair<std::string, int> run_capturing(const std::string& command) {
  std::FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) throw Error("cannot run " + command + ": " + std::strerror(errno));
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = ::pclose(p);
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : 128};
}

}  // namespace cosil::app
