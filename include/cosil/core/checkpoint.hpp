// cosil/core/checkpoint.hpp — the checkpoint file: named sections, each with its own checksum, so that a run can
// be resumed exactly (docs/reliability.md §1) and a damaged file names the part that is damaged.
//
// Layout (version 1), integers little-endian:
//
//   offset  size  field
//   0       8     magic "COSILCKP"
//   8       4     format version (1)
//   12      4     number of sections N (at most 4096)
//   then N times:   u32 name length L (1..255), L bytes of name, u64 payload size P, u32 CRC-32 of name and
//                   payload, P bytes of payload
//   end−4   4     CRC-32 (IEEE) of every byte before it
//
// Who writes what: an Agent writes its networks, optimiser moments, counters and random streams under "agent.*"
// (write_checkpoint), the training loop its schedule, replay buffer, random streams and rows under "train.*".
// A section's payload is read with io::Reader, which refuses to read past its end and must consume it exactly.
// Nothing in a file is trusted before its checksums are: the reader checks the whole file first, and every
// count read from a payload is bounded by the bytes that are left (io::Reader::get_count), so no input makes it
// allocate without bound.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/core/io.hpp"
#include "cosil/core/rng.hpp"

namespace cosil {

inline constexpr char checkpoint_file_magic[8] = {'C', 'O', 'S', 'I', 'L', 'C', 'K', 'P'};
inline constexpr std::uint32_t checkpoint_file_version = 1;
inline constexpr std::uint32_t checkpoint_max_sections = 4096;

/// Collects sections, then encodes the file.
class CheckpointWriter {
 public:
  /// A new, empty section named `name`; a name used twice is a programming error and refused.
  io::Bytes& section(std::string name) {
    require(!name.empty() && name.size() < 256, "checkpoint section name length", name.size(), "must be in [1, 255]");
    for (const auto& s : sections_) require(s.first != name, "checkpoint section", name, "is written twice");
    sections_.emplace_back(std::move(name), io::Bytes{});
    return sections_.back().second;
  }

  std::vector<unsigned char> encode() const {
    io::Bytes b;
    b.put(checkpoint_file_magic, 8);
    b.put_le<std::uint32_t>(checkpoint_file_version);
    b.put_le<std::uint32_t>(static_cast<std::uint32_t>(sections_.size()));
    for (const auto& [name, payload] : sections_) {
      b.put_le<std::uint32_t>(static_cast<std::uint32_t>(name.size()));
      b.put_string(name);
      b.put_le<std::uint64_t>(payload.data.size());
      const auto* n = reinterpret_cast<const unsigned char*>(name.data());
      b.put_le<std::uint32_t>(io::crc32(payload.data.data(), payload.data.size(), io::crc32(n, name.size())));
      b.put(payload.data.data(), payload.data.size());
    }
    b.put_le<std::uint32_t>(io::crc32(b.data.data(), b.data.size()));
    return std::move(b.data);
  }

 private:
  std::vector<std::pair<std::string, io::Bytes>> sections_;
};

/// A checkpoint file, validated whole when it is read: magic, version, section table, every section's checksum
/// and the file's. Throws IoError naming the file and what is wrong.
class CheckpointReader {
 public:
  CheckpointReader(std::vector<unsigned char> bytes, std::string what) : bytes_(std::move(bytes)), what_(std::move(what)) {
    io::Reader r{bytes_, 0, what_};
    char magic[8];
    r.get(magic, 8);
    if (std::memcmp(magic, checkpoint_file_magic, 8) != 0) {
      if (bytes_.size() >= 8 && std::memcmp(bytes_.data(), "COSILPAR", 8) == 0)
        throw IoError(what_ + ": a parameter file (a policy, or a checkpoint of cosil 0.x without optimiser state), not a "
                              "resumable checkpoint");
      throw IoError(what_ + ": not a cosil checkpoint (bad magic)");
    }
    const auto version = r.get_le<std::uint32_t>();
    if (version != checkpoint_file_version)
      throw IoError(what_ + ": checkpoint format version " + std::to_string(version) + ", this build reads version " +
                    std::to_string(checkpoint_file_version));
    const auto count = r.get_le<std::uint32_t>();
    if (count > checkpoint_max_sections)
      throw IoError(what_ + ": " + std::to_string(count) + " sections (corrupt; at most " + std::to_string(checkpoint_max_sections) + ")");
    for (std::uint32_t k = 0; k < count; ++k) {
      const auto len = r.get_le<std::uint32_t>();
      if (len == 0 || len > 255) throw IoError(what_ + ": section " + std::to_string(k) + " has a name of " + std::to_string(len) + " bytes (corrupt)");
      r.need(len);
      Section s;
      s.name.assign(reinterpret_cast<const char*>(bytes_.data() + r.pos), len);
      r.pos += len;
      const auto size = r.get_le<std::uint64_t>();
      const auto crc = r.get_le<std::uint32_t>();
      if (size > r.remaining())
        throw IoError(what_ + ": truncated (section '" + s.name + "' needs " + std::to_string(size) + " bytes, " +
                      std::to_string(r.remaining()) + " are left)");
      s.offset = r.pos;
      s.size = static_cast<std::size_t>(size);
      r.pos += s.size;
      const auto* n = reinterpret_cast<const unsigned char*>(s.name.data());
      if (io::verify_checksums && crc != io::crc32(bytes_.data() + s.offset, s.size, io::crc32(n, s.name.size())))
        throw IoError(what_ + ": section '" + s.name + "' is corrupt (checksum mismatch)");
      for (const auto& other : sections_)
        if (other.name == s.name) throw IoError(what_ + ": section '" + s.name + "' appears twice (corrupt)");
      sections_.push_back(std::move(s));
    }
    r.need(4);
    const std::size_t body = r.pos;
    const auto stored = r.get_le<std::uint32_t>();
    if (r.pos != bytes_.size()) throw IoError(what_ + ": " + std::to_string(bytes_.size() - r.pos) + " unexpected bytes after the checksum");
    if (io::verify_checksums && stored != io::crc32(bytes_.data(), body)) throw IoError(what_ + ": checksum mismatch (file corrupt)");
  }

  static CheckpointReader read(const std::filesystem::path& path) {
    if (!std::filesystem::exists(path)) throw IoError("no checkpoint " + path.string());
    return CheckpointReader(io::read_all(path), path.string());
  }

  const std::string& what() const { return what_; }
  bool has(std::string_view name) const { return find(name) != nullptr; }
  /// A reader over section `name`'s payload; an IoError naming the section when the file has none.
  io::Reader section(std::string_view name) const {
    const Section* s = find(name);
    if (s == nullptr) throw IoError(what_ + ": no section '" + std::string(name) + "' (a checkpoint of another method or build?)");
    return io::Reader{std::span<const unsigned char>(bytes_.data() + s->offset, s->size), 0, what_ + " [" + s->name + "]"};
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& s : sections_) n.push_back(s.name);
    return n;
  }

 private:
  struct Section {
    std::string name;
    std::size_t offset = 0, size = 0;
  };
  const Section* find(std::string_view name) const {
    for (const auto& s : sections_)
      if (s.name == name) return &s;
    return nullptr;
  }
  std::vector<unsigned char> bytes_;
  std::string what_;
  std::vector<Section> sections_;
};

/// A random stream's whole state (Rng::state()).
inline void put_rng(io::Bytes& b, const Rng& rng) {
  const Rng::State s = rng.state();
  for (const auto w : s.words) b.put_le<std::uint64_t>(w);
  b.put_f64(s.spare_normal);
  b.put_le<std::uint8_t>(s.has_spare_normal ? 1 : 0);
}
inline void get_rng(io::Reader& r, Rng& rng) {
  Rng::State s;
  for (auto& w : s.words) w = r.get_le<std::uint64_t>();
  s.spare_normal = r.get_f64();
  const auto spare = r.get_le<std::uint8_t>();
  if (spare > 1) throw IoError(r.what + ": a random stream's flag is " + std::to_string(spare) + " (corrupt)");
  s.has_spare_normal = spare == 1;
  if ((s.words[0] | s.words[1] | s.words[2] | s.words[3]) == 0)
    throw IoError(r.what + ": a random stream of all zeros (corrupt: xoshiro256** never reaches it)");
  rng.set_state(s);
}

}  // namespace cosil
