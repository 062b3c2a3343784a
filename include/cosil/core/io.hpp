// cosil/core/io.hpp — the generic file I/O every layer may use: atomic writes, whole-file reads, a
// little-endian byte writer and a bounds-checked reader, and CRC-32 (IEEE) checksums.
//
// write_atomically writes a temporary file beside the target, flushes and fsyncs it, then renames it over
// the target, so a reader sees either the old file or the new one, never a torn one.
#pragma once

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <type_traits>
#include <unistd.h>
#include <vector>

#include "cosil/core/error.hpp"

namespace cosil::io {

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
};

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
}

inline std::vector<unsigned char> read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + path.string());
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(in), {});
}

/// Reads little-endian fields and reports truncation with the byte offset.
struct Reader {
  const std::vector<unsigned char>& data;
  std::size_t pos = 0;
  std::string what;
  void need(std::size_t n) const {
    if (pos + n > data.size())
      throw IoError(what + ": truncated (needs " + std::to_string(pos + n) + " bytes, has " + std::to_string(data.size()) + ")");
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
    std::memcpy(p, data.data() + pos, n);
    pos += n;
  }
};

}  // namespace cosil::io
