// cosil/nn/packed.hpp — the packed, time-major layout of a batch of sequences of different lengths.
//
// The idea of PyTorch's PackedSequence: the B sequences are sorted by length (longest first), and time step
// t holds one column for each sequence still running at t, i.e. the first batch_size(t) sequences. Columns
// are stored step after step, so the whole batch is one (features × total) matrix with no padding, and the
// columns of step t form one contiguous block [offset(t), offset(t) + batch_size(t)). Padded steps cost
// nothing anywhere: not in the embedders, not in the recurrence, not in the heads or the losses.
//
// `rank` maps a sequence's position in the original batch to its position in the sorted order. Sorting is
// stable, so equal lengths keep their original order and the layout is deterministic.
#pragma once

#include <algorithm>
#include <numeric>
#include <vector>

#include "cosil/core/error.hpp"

namespace cosil::nn {

class PackedLayout {
 public:
  PackedLayout() = default;
  explicit PackedLayout(const std::vector<int>& lengths) { assign(lengths); }

  /// (Re)builds the layout for sequences of the given lengths (each ≥ 1). Reuses its storage: after the first
  /// call with the largest B and T, no allocation.
  void assign(const std::vector<int>& lengths) {
    const int b = static_cast<int>(lengths.size());
    require(b >= 1, "number of sequences", b, "must be >= 1");
    order_.resize(lengths.size());
    std::iota(order_.begin(), order_.end(), 0);
    // A stable insertion sort by decreasing length: std::stable_sort allocates a temporary buffer on every call,
    // and a batch is only B (≈ 32) sequences.
    for (std::size_t i = 1; i < order_.size(); ++i) {
      const int x = order_[i];
      std::size_t j = i;
      for (; j > 0 && lengths[static_cast<std::size_t>(order_[j - 1])] < lengths[static_cast<std::size_t>(x)]; --j) order_[j] = order_[j - 1];
      order_[j] = x;
    }
    sorted_lengths_.resize(lengths.size());
    rank_.resize(lengths.size());
    for (int r = 0; r < b; ++r) {
      const int len = lengths[static_cast<std::size_t>(order_[r])];
      require(len >= 1, "sequence length", len, "must be >= 1");
      sorted_lengths_[r] = len;
      rank_[static_cast<std::size_t>(order_[r])] = r;
    }
    steps_ = sorted_lengths_.front();
    batch_sizes_.assign(static_cast<std::size_t>(steps_), 0);
    offsets_.assign(static_cast<std::size_t>(steps_) + 1, 0);
    int active = b;
    for (int t = 0; t < steps_; ++t) {
      while (active > 0 && sorted_lengths_[active - 1] <= t) --active;
      batch_sizes_[t] = active;
      offsets_[t + 1] = offsets_[t] + active;
    }
  }

  int sequences() const { return static_cast<int>(sorted_lengths_.size()); }
  int steps() const { return steps_; }              ///< the longest length
  int total() const { return offsets_.empty() ? 0 : offsets_.back(); }  ///< Σ lengths = number of columns
  int batch_size(int t) const { return batch_sizes_[t]; }
  int offset(int t) const { return offsets_[t]; }
  /// Column of step t of the sequence ranked r (r < batch_size(t)).
  int column(int t, int r) const { return offsets_[t] + r; }
  int sorted_length(int r) const { return sorted_lengths_[r]; }
  /// Original index of the sequence ranked r, and rank of original sequence i.
  int original(int r) const { return order_[r]; }
  int rank(int i) const { return rank_[i]; }

 private:
  std::vector<int> order_, rank_, sorted_lengths_, batch_sizes_, offsets_;
  int steps_ = 0;
};

}  // namespace cosil::nn

namespace cosil::nn {

/// Splits the sorted sequences into `parts` contiguous rank ranges of about equal total length: the
/// recurrences of different sequences are independent, so each thread runs the whole time loop for its
/// range with no synchronisation between steps. `bounds` gets parts + 1 entries. With `shares` (parts + 1
/// cumulative fractions, 0 … 1: SplitBalance::cumulative) range k ends where the total length first reaches
/// shares[k + 1] of the whole, so a faster thread gets more of it.
inline void partition_by_length(const PackedLayout& layout, int parts, std::vector<int>& bounds,
                                const double* shares = nullptr) {
  const int b = layout.sequences();
  parts = std::max(1, std::min(parts, b));
  bounds.assign(static_cast<std::size_t>(parts) + 1, b);
  bounds[0] = 0;
  const long total = layout.total();
  long cumulative = 0;
  int k = 1;
  auto reached = [&](int k) {
    return shares ? static_cast<double>(cumulative) >= shares[k] * static_cast<double>(total) : cumulative * parts >= total * k;
  };
  for (int r = 0; r < b && k < parts; ++r) {
    cumulative += layout.sorted_length(r);
    while (k < parts && reached(k)) bounds[static_cast<std::size_t>(k++)] = r + 1;
  }
}

}  // namespace cosil::nn

namespace cosil::nn {

/// Padded time-major (features × T·B, column t·B + b = step t of sequence b) → packed (features × total).
/// Steps beyond a sequence's length are ignored.
template <class Padded, class Packed>
void pack(const PackedLayout& layout, const Padded& padded, Packed&& packed) {
  const int B = layout.sequences();
  for (int t = 0; t < layout.steps(); ++t)
    for (int r = 0; r < layout.batch_size(t); ++r) packed.col(layout.column(t, r)) = padded.col(t * B + layout.original(r));
}

/// Packed → padded time-major; padded steps are set to zero.
template <class Packed, class Padded>
void unpack(const PackedLayout& layout, const Packed& packed, int padded_steps, Padded&& padded) {
  const int B = layout.sequences();
  padded.setZero();
  for (int t = 0; t < std::min(padded_steps, layout.steps()); ++t)
    for (int r = 0; r < layout.batch_size(t); ++r) padded.col(t * B + layout.original(r)) = packed.col(layout.column(t, r));
}

}  // namespace cosil::nn
