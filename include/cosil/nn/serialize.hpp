// cosil/nn/serialize.hpp — saving and loading a network's parameters.
//
// The cosil parameter file (version 1), all integers little-endian:
//
//   offset  size  field
//   0       8     magic "COSILPAR"
//   8       4     format version (1)
//   12      4     scalar size in bytes: 4 (float32) or 8 (float64)
//   16      4     number of tensors K
//   then K times:   u32 name length L, L bytes of name (UTF-8), u32 rows, u32 cols,
//                   rows·cols scalars in row-major order (PyTorch's order for a rows × cols tensor)
//   end−4   4     CRC-32 (IEEE) of every byte before it
//
// Loading checks, in order, and names what is wrong: the magic, the version, truncation, trailing bytes and the
// checksum (inspect_parameters), then the scalar type, the tensor count and each tensor's name and shape. Files
// are written atomically (cosil/core/io.hpp), so a crash never leaves a half-written file.
//
// `save_npz` writes the same tensors as a NumPy .npz archive (one .npy per tensor, named by the tensor's
// name), readable with numpy.load for inspection or for loading into PyTorch.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <unistd.h>
#include <string>
#include <vector>

#include "cosil/core/io.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {


inline constexpr char parameter_file_magic[8] = {'C', 'O', 'S', 'I', 'L', 'P', 'A', 'R'};
inline constexpr std::uint32_t parameter_file_version = 1;

template <class S>
std::vector<unsigned char> encode_parameters(const ParameterList<S>& list) {
  static_assert(std::is_same_v<S, float> || std::is_same_v<S, double>);
  io::Bytes b;
  b.put(parameter_file_magic, 8);
  b.put_le<std::uint32_t>(parameter_file_version);
  b.put_le<std::uint32_t>(sizeof(S));
  b.put_le<std::uint32_t>(static_cast<std::uint32_t>(list.size()));
  for (const auto& ref : list) {
    const auto& v = ref.parameter->value;
    b.put_le<std::uint32_t>(static_cast<std::uint32_t>(ref.name.size()));
    b.put_string(ref.name);
    b.put_le<std::uint32_t>(static_cast<std::uint32_t>(v.rows()));
    b.put_le<std::uint32_t>(static_cast<std::uint32_t>(v.cols()));
    for (Index i = 0; i < v.rows(); ++i)
      for (Index j = 0; j < v.cols(); ++j) {
        const S x = v(i, j);
        b.put(&x, sizeof(S));  // IEEE 754, little-endian hosts (checked at load through the checksum)
      }
  }
  const std::uint32_t crc = io::crc32(b.data.data(), b.data.size());
  b.put_le<std::uint32_t>(crc);
  return b.data;
}

template <class S>
void save_parameters(const std::filesystem::path& path, const ParameterList<S>& list) {
  io::write_atomically(path, encode_parameters(list));
}

/// One tensor of a parameter file, as listed by `inspect_parameters`.
struct TensorInfo {
  std::string name;
  Index rows = 0, cols = 0;
  std::size_t offset = 0;  ///< byte offset of its values in the file
};

/// What a parameter file holds: its scalar size (4 or 8) and its tensors' names and shapes, in order.
struct ParameterFileInfo {
  std::uint32_t scalar_size = 0;
  std::vector<TensorInfo> tensors;
  /// The tensor named `name`, or nullptr.
  const TensorInfo* find(const std::string& name) const {
    for (const auto& t : tensors)
      if (t.name == name) return &t;
    return nullptr;
  }
};

/// Lists a parameter file's tensors without loading them, after checking the magic, the version, the scalar
/// size, truncation, trailing bytes and the checksum: decode_parameters loads through it, and a reader (cosil::Policy)
/// can build the network the file was saved from.
inline ParameterFileInfo inspect_parameters(std::span<const unsigned char> bytes, const std::string& what) {
  io::Reader r{bytes, 0, what};
  char magic[8];
  r.get(magic, 8);
  if (std::memcmp(magic, "COSILCKP", 8) == 0)
    throw IoError(what + ": a training checkpoint (cosil/core/checkpoint.hpp), not a parameter file; the deployable policy is policy.cosil");
  if (std::memcmp(magic, parameter_file_magic, 8) != 0) throw IoError(what + ": not a cosil parameter file (bad magic)");
  const auto version = r.get_le<std::uint32_t>();
  if (version != parameter_file_version)
    throw IoError(what + ": format version " + std::to_string(version) + ", this build reads version " + std::to_string(parameter_file_version));
  ParameterFileInfo info;
  info.scalar_size = r.get_le<std::uint32_t>();
  if (info.scalar_size != 4 && info.scalar_size != 8)
    throw IoError(what + ": scalar size " + std::to_string(info.scalar_size) + " (corrupt; 4 or 8 expected)");
  const auto count = r.get_le<std::uint32_t>();
  if (count > (bytes.size() - r.pos) / 12)  // each tensor needs at least its name length and shape: 12 bytes
    throw IoError(what + ": truncated or corrupt (" + std::to_string(count) + " tensors cannot fit in " + std::to_string(bytes.size()) +
                  " bytes)");
  for (std::uint32_t k = 0; k < count; ++k) {
    const auto len = r.get_le<std::uint32_t>();
    if (len > 4096) throw IoError(what + ": tensor " + std::to_string(k) + " has a name of " + std::to_string(len) + " bytes (corrupt)");
    TensorInfo t;
    t.name.assign(len, '\0');
    r.get(t.name.data(), len);
    const auto rows = r.get_le<std::uint32_t>(), cols = r.get_le<std::uint32_t>();
    const std::uint64_t values = static_cast<std::uint64_t>(rows) * cols * info.scalar_size;
    if (values > bytes.size() - r.pos)
      throw IoError(what + ": truncated (tensor '" + t.name + "' needs " + std::to_string(values) + " more bytes)");
    t.offset = r.pos;
    r.pos += static_cast<std::size_t>(values);
    t.rows = static_cast<Index>(rows);
    t.cols = static_cast<Index>(cols);
    info.tensors.push_back(std::move(t));
  }
  r.need(4);
  const std::size_t body = r.pos;
  const auto stored = r.get_le<std::uint32_t>();
  if (r.pos != bytes.size()) throw IoError(what + ": " + std::to_string(bytes.size() - r.pos) + " unexpected bytes after the checksum");
  if (io::verify_checksums && stored != io::crc32(bytes.data(), body)) throw IoError(what + ": checksum mismatch (file corrupt)");
  return info;
}

/// Loads into `list`, whose names and shapes must match the file's exactly. Nothing is changed unless the
/// whole file is valid.
/// `info` is inspect_parameters(bytes, what), for a reader that has inspected the file already.
template <class S>
void decode_parameters(std::span<const unsigned char> bytes, const ParameterFileInfo& info, const ParameterList<S>& list,
                       const std::string& what) {
  if (info.scalar_size != sizeof(S))
    throw IoError(what + ": holds " + (info.scalar_size == 4 ? "float32" : "float64") + " values, the network is " +
                  (sizeof(S) == 4 ? "float32" : "float64"));
  if (info.tensors.size() != list.size())
    throw IoError(what + ": holds " + std::to_string(info.tensors.size()) + " tensors, the network has " + std::to_string(list.size()));
  for (std::size_t k = 0; k < list.size(); ++k) {
    const auto& t = info.tensors[k];
    const auto& expected = list[k];
    if (t.name != expected.name)
      throw IoError(what + ": tensor " + std::to_string(k) + " is '" + t.name + "', the network expects '" + expected.name + "'");
    const auto& v = expected.parameter->value;
    if (t.rows != v.rows() || t.cols != v.cols())
      throw IoError(what + ": tensor '" + t.name + "' is " + std::to_string(t.rows) + "x" + std::to_string(t.cols) +
                    ", the network's is " + std::to_string(v.rows()) + "x" + std::to_string(v.cols()));
  }
  for (std::size_t k = 0; k < list.size(); ++k) {
    auto& v = list[k].parameter->value;
    const unsigned char* src = bytes.data() + info.tensors[k].offset;
    for (Index i = 0; i < v.rows(); ++i)  // row-major in the file, column-major in memory
      for (Index j = 0; j < v.cols(); ++j, src += sizeof(S)) std::memcpy(&v(i, j), src, sizeof(S));
  }
}

template <class S>
void decode_parameters(std::span<const unsigned char> bytes, const ParameterList<S>& list, const std::string& what) {
  decode_parameters(bytes, inspect_parameters(bytes, what), list, what);
}

template <class S>
void load_parameters(const std::filesystem::path& path, const ParameterList<S>& list) {
  decode_parameters(io::read_all(path), list, path.string());
}

/// NumPy .npz (an uncompressed zip of .npy files), one array per tensor, float32 or float64, C order.
template <class S>
void save_npz(const std::filesystem::path& path, const ParameterList<S>& list) {
  io::Bytes zip, central;
  std::uint16_t entries = 0;
  for (const auto& ref : list) {
    const auto& v = ref.parameter->value;
    io::Bytes npy;
    npy.put("\x93NUMPY\x01\x00", 8);
    std::string header = std::string("{'descr': '<") + (sizeof(S) == 4 ? "f4" : "f8") +
                         "', 'fortran_order': False, 'shape': (" + std::to_string(v.rows()) + ", " + std::to_string(v.cols()) + "), }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    npy.put_le<std::uint16_t>(static_cast<std::uint16_t>(header.size()));
    npy.put_string(header);
    for (Index i = 0; i < v.rows(); ++i)
      for (Index j = 0; j < v.cols(); ++j) {
        const S x = v(i, j);
        npy.put(&x, sizeof(S));
      }
    const std::string name = ref.name + ".npy";
    const std::uint32_t crc = io::crc32(npy.data.data(), npy.data.size());
    const auto offset = static_cast<std::uint32_t>(zip.data.size());
    const auto size = static_cast<std::uint32_t>(npy.data.size());
    // local file header (stored, no compression)
    zip.put_le<std::uint32_t>(0x04034b50);
    zip.put_le<std::uint16_t>(20);
    zip.put_le<std::uint16_t>(0);
    zip.put_le<std::uint16_t>(0);
    zip.put_le<std::uint16_t>(0);
    zip.put_le<std::uint16_t>(0x21);
    zip.put_le<std::uint32_t>(crc);
    zip.put_le<std::uint32_t>(size);
    zip.put_le<std::uint32_t>(size);
    zip.put_le<std::uint16_t>(static_cast<std::uint16_t>(name.size()));
    zip.put_le<std::uint16_t>(0);
    zip.put_string(name);
    zip.put(npy.data.data(), npy.data.size());
    // central directory entry
    central.put_le<std::uint32_t>(0x02014b50);
    central.put_le<std::uint16_t>(20);
    central.put_le<std::uint16_t>(20);
    central.put_le<std::uint16_t>(0);
    central.put_le<std::uint16_t>(0);
    central.put_le<std::uint16_t>(0);
    central.put_le<std::uint16_t>(0x21);
    central.put_le<std::uint32_t>(crc);
    central.put_le<std::uint32_t>(size);
    central.put_le<std::uint32_t>(size);
    central.put_le<std::uint16_t>(static_cast<std::uint16_t>(name.size()));
    central.put_le<std::uint16_t>(0);
    central.put_le<std::uint16_t>(0);
    central.put_le<std::uint16_t>(0);
    central.put_le<std::uint16_t>(0);
    central.put_le<std::uint32_t>(0);
    central.put_le<std::uint32_t>(offset);
    central.put_string(name);
    ++entries;
  }
  const auto central_offset = static_cast<std::uint32_t>(zip.data.size());
  zip.put(central.data.data(), central.data.size());
  zip.put_le<std::uint32_t>(0x06054b50);
  zip.put_le<std::uint16_t>(0);
  zip.put_le<std::uint16_t>(0);
  zip.put_le<std::uint16_t>(entries);
  zip.put_le<std::uint16_t>(entries);
  zip.put_le<std::uint32_t>(static_cast<std::uint32_t>(central.data.size()));
  zip.put_le<std::uint32_t>(central_offset);
  zip.put_le<std::uint16_t>(0);
  io::write_atomically(path, zip.data);
}

}  // namespace cosil::nn
