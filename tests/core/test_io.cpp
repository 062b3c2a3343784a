// Atomic writes (cosil/core/io.hpp) when the disk refuses: a write that fails part-way — here through the file
// size limit (RLIMIT_FSIZE), which fails a write() the way a full disk does — is reported naming the path, and the
// file it was to replace is intact, as is the previous one kept beside a checkpoint.
#include <catch2/catch.hpp>

#include <csignal>
#include <filesystem>
#include <string>
#include <sys/resource.h>
#include <vector>

#include "cosil/core/io.hpp"

using namespace cosil;
namespace fs = std::filesystem;

namespace {
/// Lowers the soft file-size limit for its lifetime (writes beyond it fail with EFBIG, SIGXFSZ ignored).
struct FileSizeLimit {
  rlimit before{};
  void (*handler)(int) = nullptr;
  explicit FileSizeLimit(rlim_t bytes) {
    REQUIRE(::getrlimit(RLIMIT_FSIZE, &before) == 0);
    handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit lower = before;
    lower.rlim_cur = bytes;
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &lower) == 0);
  }
  ~FileSizeLimit() {
    ::setrlimit(RLIMIT_FSIZE, &before);
    std::signal(SIGXFSZ, handler);
  }
};
}  // namespace

TEST_CASE("a write the disk refuses names the path and leaves the old file intact", "[io]") {
  const auto dir = fs::temp_directory_path() / "cosil_test_io_full";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<unsigned char> old_bytes(1000, 'a'), new_bytes(1 << 20, 'b');
  io::write_atomically(dir / "progress.csv", old_bytes);
  io::write_atomically_keeping_previous(dir / "checkpoint.cosil", dir / "checkpoint.prev.cosil", old_bytes);
  {
    const FileSizeLimit limit(64 * 1024);  // the new file does not fit
    CHECK_THROWS_WITH(io::write_atomically(dir / "progress.csv", new_bytes),
                      Catch::Contains("write failed") && Catch::Contains((dir / "progress.csv").string()));
    CHECK_THROWS_WITH(io::write_atomically_keeping_previous(dir / "checkpoint.cosil", dir / "checkpoint.prev.cosil", new_bytes),
                      Catch::Contains("checkpoint.cosil"));
  }
  CHECK(io::read_all(dir / "progress.csv") == old_bytes);
  CHECK(io::read_all(dir / "checkpoint.cosil") == old_bytes);
  CHECK(io::read_all(dir / "checkpoint.prev.cosil") == old_bytes);
  // no temporary file is left behind
  for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
  // an unwritable folder is named too
  CHECK_THROWS_WITH(io::write_atomically("/proc/cosil_cannot_write_here/file", old_bytes), Catch::Contains("/proc/cosil_cannot_write_here"));
  fs::remove_all(dir);
}
