// cosil/core/io.hpp — the generic file I/O every layer may use: atomic writes, whole-file reads, a
// little-endian byte writer and a bounds-checked reader, and CRC-32 (IEEE) checksums.
//
// write_atomically writes a temporary file beside the target, flushes and fsyncs it, then renames it over
// the target, so a reader sees either the old file or the new one, never a torn one.
#pragma once

#include <array>
#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fcntl.h>
#include <fstream>
#include <iterator>
#include <span>
#include <string>
#include <type_traits>
#include <unistd.h>
#include <vector>

#include "cosil/core/error.hpp"

namespace cosil::io {

/// Whether a checksum mismatch refuses a file. Always, except in the fuzzing builds (tests/fuzz, COSIL_FUZZING),
/// where random mutations would otherwise never get past the checksum to the decoders behind it.
#ifdef COSIL_FUZZING
inline constexpr bool verify_checksums = false;
#else
inline constexpr bool verify_checksums = true;
#endif

inline std::uint32_t crc32(const unsigned char* data, std::size_t size, std::uint32_t crc = 0) {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = table[(crc ^ data[i]) & 0xffu] ^ (crc >> 8);
  return ~crc;
}

/// A growing byte buffer with little-endian writers.
struct Bytes {
  std::vector<unsigned char> data;
  void put(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    data.insert(data.end(), c, c + n);
  }
  template <class T>
  void put_le(T value) {
    static_assert(std::is_integral_v<T>);
    for (std::size_t i = 0; i < sizeof(T); ++i) data.push_back(static_cast<unsigned char>((static_cast<std::uint64_t>(value) >> (8 * i)) & 0xffu));
  }
  void put_string(const std::string& s) { put(s.data(), s.size()); }
  /// An IEEE 754 double, bit for bit (NaN payloads and signed zeros included).
  void put_f64(double value) { put_le(std::bit_cast<std::uint64_t>(value)); }
  /// A length-prefixed string.
  void put_text(const std::string& s) {
    put_le<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    put_string(s);
  }
};

/// Flushes a folder's entries (a rename is durable once its folder is synced); best effort.
inline void sync_folder(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, written, flushed and fsynced, then
/// renamed over it. A failure (full disk, unwritable folder) names the path and leaves the old file intact.
inline void write_atomically(const std::filesystem::path& path, const std::vector<unsigned char>& bytes) {
  const auto parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  const auto tmp = parent / (path.filename().string() + ".tmp" + std::to_string(::getpid()));
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw IoError("cannot write " + tmp.string() + ": " + std::strerror(errno));
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 &&
                       ::fsync(::fileno(f)) == 0;
  const int write_error = errno;
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    std::filesystem::remove(tmp, ec);
    throw IoError("write failed: " + tmp.string() + ": " + std::strerror(written ? errno : write_error));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw IoError("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  }
  sync_folder(parent);
}

/// As write_atomically, and the file it replaces is kept as `previous` (a hard link, made before the new file
/// is renamed into place): at every moment `path` is a complete file, old or new, and `previous` is the one
/// before it. A reader that finds `path` corrupt (a disk fault, not a torn write) can fall back to `previous`.
inline void write_atomically_keeping_previous(const std::filesystem::path& path, const std::filesystem::path& previous,
                                              const std::vector<unsigned char>& bytes) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec)) {
    const auto link = previous.string() + ".link" + std::to_string(::getpid());
    ::unlink(link.c_str());
    if (::link(path.c_str(), link.c_str()) != 0) {  // a file system without hard links: a copy does the same
      std::filesystem::copy_file(path, link, std::filesystem::copy_options::overwrite_existing, ec);
      if (ec) throw IoError("cannot keep " + path.string() + " as " + previous.string() + ": " + ec.message());
    }
    std::filesystem::rename(link, previous, ec);
    if (ec) {
      ::unlink(link.c_str());
      throw IoError("cannot keep " + path.string() + " as " + previous.string() + ": " + ec.message());
    }
  }
  write_atomically(path, bytes);
}

inline std::vector<unsigned char> read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + path.string());
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

/// Reads little-endian fields from a byte range and reports truncation with the byte offset.
struct Reader {
  std::span<const unsigned char> data;
  std::size_t pos = 0;
  std::string what;
  std::size_t remaining() const { return data.size() - pos; }
  void need(std::size_t n) const {
    if (n > data.size() - pos)
      throw IoError(what + ": truncated (needs " + std::to_string(pos + n) + " bytes, has " + std::to_string(data.size()) + ")");
  }
  /// A reader must consume its range exactly: bytes left over mean the writer and the reader disagree.
  void expect_end() const {
    if (pos != data.size()) throw IoError(what + ": " + std::to_string(data.size() - pos) + " unexpected bytes at the end");
  }
  template <class T>
  T get_le() {
    need(sizeof(T));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(data[pos + i]) << (8 * i);
    pos += sizeof(T);
    return static_cast<T>(v);
  }
  void get(void* p, std::size_t n) {
    need(n);
    if (n == 0) return;  // p may be an empty vector's null data(), which memcpy must not see (found by fuzzing)
    std::memcpy(p, data.data() + pos, n);
    pos += n;
  }
  double get_f64() { return std::bit_cast<double>(get_le<std::uint64_t>()); }
  /// A length-prefixed string of at most `max_size` bytes (a corrupt length is refused, not allocated).
  std::string get_text(std::size_t max_size = 1 << 20) {
    const auto n = get_le<std::uint32_t>();
    if (n > max_size) throw IoError(what + ": a string of " + std::to_string(n) + " bytes (corrupt; at most " + std::to_string(max_size) + ")");
    need(n);
    std::string s(reinterpret_cast<const char*>(data.data() + pos), n);
    pos += n;
    return s;
  }
  /// A count of items of `item_bytes` bytes each that must still fit in the range (a corrupt count is refused
  /// before anything is allocated for it).
  std::uint64_t get_count(std::size_t item_bytes, const char* of) {
    const auto n = get_le<std::uint64_t>();
    if (item_bytes > 0 && n > remaining() / item_bytes)
      throw IoError(what + ": " + std::to_string(n) + " " + of + " cannot fit in the " + std::to_string(remaining()) + " bytes left (corrupt)");
    return n;
  }
};

}  // namespace cosil::io
