// cosil/train/run_folder.hpp — one run per folder. A training run holds `DIR/.lock` (its process id and host)
// while it writes DIR; a second run on the same folder is refused naming the owner, and a lock whose process is
// gone (the run was killed, even by SIGKILL) is stale and taken over. On a shared file system (a cluster) a lock
// held from another host cannot be checked from here: it is refused naming that host and process, and is removed
// by hand once that run is known to be gone. The program also refuses to start over a
// folder that already holds a run's files unless told to overwrite (cosil train --overwrite).
#pragma once

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/types.h>
#include <system_error>
#include <unistd.h>
#include <utility>
#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/core/io.hpp"

namespace cosil {

/// The files a run writes into its folder (cosil/train/trainer.hpp, the program's run.cfg).
inline constexpr const char* run_files[] = {"run.cfg", "progress.csv", "summary.json", "policy.cosil", "checkpoint.cosil",
                                            "checkpoint.prev.cosil"};

/// Creates `dir` (and its parents), naming the path when it cannot.
inline void create_run_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw IoError("cannot create the run folder " + dir.string() + ": " + (ec ? ec.message() : "not a directory"));
}

/// Refuses a folder holding any run file unless `overwrite`; with it, removes them, so that nothing of the old
/// run is mistaken for the new one's.
inline void require_fresh_run_folder(const std::filesystem::path& dir, bool overwrite) {
  for (const char* f : run_files) {
    const auto path = dir / f;
    if (!std::filesystem::exists(path)) continue;
    if (!overwrite)
      throw Error("--out " + dir.string() + " already holds a run (" + f + "); pass --overwrite to replace it, or choose another folder");
    std::error_code ec;
    std::filesystem::remove(path, ec);
    if (ec) throw IoError("cannot remove " + path.string() + ": " + ec.message());
  }
}

/// Holds `dir/.lock` for this process while alive. Re-entrant: a lock this process already holds is shared
/// (the program locks the folder before writing run.cfg, the trainer again while it trains).
class RunFolderLock {
 public:
  explicit RunFolderLock(const std::filesystem::path& dir) : path_(dir / ".lock") {
    create_run_folder(dir);
    // the pid goes into a private file first, which link() then puts in place atomically: a lock is never seen
    // without its owner's pid
    const std::string pid = std::to_string(::getpid());
    const std::string owner = pid + "@" + host();
    const auto mine = dir / (".lock." + pid);
    io::write_atomically(mine, std::vector<unsigned char>(owner.begin(), owner.end()));
    struct Remove {
      std::filesystem::path p;
      ~Remove() { ::unlink(p.c_str()); }
    } remove_mine{mine};
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (::link(mine.c_str(), path_.c_str()) == 0) {
        owner_ = true;
        remove_stale_temporaries(dir);
        return;
      }
      if (errno != EEXIST) throw IoError("cannot create the lock file " + path_.string() + ": " + std::strerror(errno));
      const auto [holder, holder_host] = read_owner(path_);
      if (!holder_host.empty() && holder_host != host())
        throw Error("run folder " + dir.string() + " is locked by process " + std::to_string(holder) + " on host " + holder_host +
                    " (" + path_.string() + "), which cannot be checked from " + host() +
                    "; wait for that run to end, or remove the lock file if it is known to be gone");
      if (holder == static_cast<long>(::getpid())) return;  // ours already
      if (holder > 0 && alive(holder))
        throw Error("run folder " + dir.string() + " is in use by process " + std::to_string(holder) + " (" + path_.string() +
                    "); wait for it to end, or choose another --out");
      ::unlink(path_.c_str());  // stale (its process is gone) or unreadable: take it over
    }
    throw IoError("cannot take the lock file " + path_.string() + " (another process keeps creating it)");
  }
  ~RunFolderLock() {
    if (owner_) ::unlink(path_.c_str());
  }
  RunFolderLock(const RunFolderLock&) = delete;
  RunFolderLock& operator=(const RunFolderLock&) = delete;

  /// Who may hold `dir`'s lock now: "process PID" (alive on this host) or "process PID on host HOST" (another
  /// host's, which cannot be checked from here); empty when the folder is free or its lock is stale.
  static std::string holder(const std::filesystem::path& dir) {
    const auto [pid, owner_host] = read_owner(dir / ".lock");
    if (pid <= 0) return "";
    if (!owner_host.empty() && owner_host != host()) return "process " + std::to_string(pid) + " on host " + owner_host;
    return alive(pid) ? "process " + std::to_string(pid) : "";
  }

 private:
  /// The temporary files of atomic writes (NAME.tmpPID, NAME.linkPID, cosil/core/io.hpp) and of locking
  /// (.lock.PID) that a killed process left behind: no reader takes them for results, but they would pile up.
  static void remove_stale_temporaries(const std::filesystem::path& dir) {
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
      const std::string name = entry.path().filename().string();
      struct Mark {
        const char* text;
        bool whole_prefix;  // the name starts with it (.lock.PID), or it follows the file's name (NAME.tmpPID)
      };
      for (const Mark mark : {Mark{".tmp", false}, Mark{".link", false}, Mark{".lock.", true}}) {
        const auto at = name.rfind(mark.text);
        if (at == std::string::npos || (at == 0) != mark.whole_prefix) continue;
        const std::string digits = name.substr(at + std::strlen(mark.text));
        if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) continue;
        const long pid = std::stol(digits);
        if (pid != static_cast<long>(::getpid()) && !alive(pid)) std::filesystem::remove(entry.path(), ec);
      }
    }
  }
  /// This machine's name (a lock names the host its process runs on).
  static std::string host() {
    char name[256] = {};
    if (::gethostname(name, sizeof name - 1) != 0 || name[0] == '\0') return "unknown-host";
    return name;
  }
  /// The lock's "PID@HOST" (a lock of an older version holds the PID alone: this host); {-1, ""} when unreadable.
  static std::pair<long, std::string> read_owner(const std::filesystem::path& lock) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(lock, ec)) return {-1, ""};
    try {
      const auto bytes = io::read_all(lock);
      const std::string text(bytes.begin(), bytes.end());
      const auto at = text.find('@');
      std::size_t used = 0;
      const long pid = std::stol(text.substr(0, at), &used);
      if (used != (at == std::string::npos ? text.size() : at)) return {-1, ""};
      return {pid, at == std::string::npos ? "" : text.substr(at + 1)};
    } catch (const std::exception&) {
      return {-1, ""};  // unreadable: stale
    }
  }
  /// Whether process `pid` still runs. A zombie (killed, not yet reaped: its parent died too, and in a container
  /// the first process may never reap it) holds no lock, though kill(pid, 0) still finds it.
  static bool alive(long pid) {
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM) return false;
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string text;
    if (!std::getline(stat, text)) return true;  // no /proc: trust kill()
    const auto close = text.rfind(')');
    return close == std::string::npos || close + 2 >= text.size() || (text[close + 2] != 'Z' && text[close + 2] != 'X');
  }

  std::filesystem::path path_;
  bool owner_ = false;
};

}  // namespace cosil
