// cosil/nn/gemm_tiles.hpp — the matrix product's micro-kernel and its blocking (cosil/nn/gemm_kernels.hpp), written
// once for every instruction set. Included several times on purpose (no include guard): gemm_kernels.hpp compiles
// it through cosil/nn/simd_tiles.hpp inside each namespace of cosil/nn/simd.hpp (which defines `Vec` there), in a
// region compiled for that namespace's target. Nothing else may include it.

/// This instruction set's matrix product C = alpha·op(A)·op(B) (+ C), for m a whole number of vectors.
struct GemmKernels {
  /// Vectors of rows per tile: 4 with 32 registers (4 × 6 accumulators + 4 rows of A + a broadcast = 29),
  /// else 2 (2 × 6 + 2 + 1 = 15).
  template <class S>
  static constexpr int row_vectors = Vec<S>::registers >= 32 ? 4 : 2;
  /// Columns per tile (the narrower tiles 4, 2, 1 take a strip's last columns).
  static constexpr int columns = 6;
  /// The depth of one pass over a tile (its 6 columns of op(B): 6 KB of floats, in L1) and the rows of one
  /// block of op(A) (256 × 256 floats: 256 KB, in L2).
  static constexpr Index depth_block = 256;
  static constexpr Index row_block = 256;

  /// C[:, j] += alpha·Σ_q a[:, q]·op(B)[q, j] over q < k, for MP vectors of rows × NP columns; with `add` false,
  /// C[:, j] = alpha·Σ… (C is not read: a product with beta = 0 needs no zeroing pass over C first).
  /// a: op(A), column-major, at the tile's first row (column stride lda). b: op(B) at (q = 0, the tile's first
  /// column), read in place — op(B)[q, j] = b[j·ldb + q] (TB false) or b[q·ldb + j] (TB true: op(B) = Bᵀ, whose
  /// NP values of one q are consecutive). c: C at the tile's corner (column stride ldc).
  template <class S, int MP, int NP, bool TB>
  static void tile(const S* a, Index lda, const S* b, Index ldb, Index k, S alpha, bool add, S* c, Index ldc) {
    using V = Vec<S>;
    using P = typename V::Type;
    constexpr int ps = V::size;
    P acc[MP][NP];
    for (int p = 0; p < MP; ++p)
      for (int j = 0; j < NP; ++j) acc[p][j] = V::broadcast(S(0));
    if constexpr (TB) {
      for (Index q = 0; q < k; ++q, a += lda, b += ldb) {
        P av[MP];
        for (int p = 0; p < MP; ++p) av[p] = V::load(a + p * ps);
        for (int j = 0; j < NP; ++j) {
          const P bb = V::broadcast(b[j]);
          for (int p = 0; p < MP; ++p) acc[p][j] = V::fma(av[p], bb, acc[p][j]);
        }
      }
    } else {
      const S* bs[NP];
      for (int j = 0; j < NP; ++j) bs[j] = b + j * ldb;
      for (Index q = 0; q < k; ++q, a += lda) {
        P av[MP];
        for (int p = 0; p < MP; ++p) av[p] = V::load(a + p * ps);
        for (int j = 0; j < NP; ++j) {
          const P bb = V::broadcast(bs[j][q]);
          for (int p = 0; p < MP; ++p) acc[p][j] = V::fma(av[p], bb, acc[p][j]);
        }
      }
    }
    // fma(acc, alpha, +0) rounds as a store after zeroing C would (−0 included), so `add` false changes no bit
    const P al = V::broadcast(alpha), zero = V::broadcast(S(0));
    for (int j = 0; j < NP; ++j)
      for (int p = 0; p < MP; ++p) {
        S* cj = c + j * ldc + p * ps;
        V::store(cj, V::fma(acc[p][j], al, add ? V::load(cj) : zero));
      }
  }

  /// The rows of the tile that starts i rows into a block of mc rows (mc a whole number of vectors): tiles of
  /// row_vectors vectors while they fit, then one of 2 vectors, then of 1.
  template <class S>
  static Index tile_rows(Index mc, Index i) {
    constexpr Index ps = Vec<S>::size, full = row_vectors<S> * ps;
    const Index left = mc - i;
    return left >= full ? full : left >= 2 * ps ? 2 * ps : ps;
  }

  /// Copies rows [i0, i0 + mc) × depth [q0, q0 + kc) of op(A) = A (ta false) or Aᵀ into `packed`, tile by tile,
  /// each tile's rows contiguous step after step: the tile at row i reads packed + i·kc with a column stride of
  /// its height, one stream of consecutive vectors (in place, the columns of A lie lda apart, and a strided
  /// stream fills few sets of L1).
  template <class S>
  static void pack_block(const S* a, Index lda, bool ta, Index i0, Index q0, Index mc, Index kc, S* packed) {
    for (Index i = 0, h = 0; i < mc; i += h) {
      h = tile_rows<S>(mc, i);
      S* tile_start = packed + i * kc;
      if (ta) {
        for (Index r = 0; r < h; ++r) {
          const S* row = a + (i0 + i + r) * lda + q0;  // op(A)[i0 + i + r, q0 + q] = A[q0 + q, i0 + i + r]
          for (Index q = 0; q < kc; ++q) tile_start[q * h + r] = row[q];
        }
      } else {
        for (Index q = 0; q < kc; ++q) std::copy_n(a + (q0 + q) * lda + i0 + i, h, tile_start + q * h);
      }
    }
  }

  /// The whole of op(A) (m × k, m a whole number of vectors) packed as `multiply` reads it when it is handed a
  /// prepacked operand: depth slab q0 at packed + q0·m, its row block i0 at + i0·kc, as pack_block lays it out.
  template <class S>
  static void pack(const S* a, Index lda, bool ta, Index m, Index k, S* packed) {
    for (Index q0 = 0; q0 < k; q0 += depth_block) {
      const Index kc = std::min(depth_block, k - q0);
      for (Index i0 = 0; i0 < m; i0 += row_block) pack_block(a, lda, ta, i0, q0, std::min(row_block, m - i0), kc, packed + q0 * m + i0 * kc);
    }
  }

  /// The tiles of one strip of NP columns over mc rows: op(A) packed (ap, as pack_block writes it) or, when ap is
  /// null, read in place (a, column stride lda).
  template <class S, int NP, bool TB>
  static void strip(Index mc, Index kc, S alpha, bool add, const S* ap, const S* a, Index lda, const S* b, Index ldb, S* c,
                    Index ldc) {
    constexpr Index ps = Vec<S>::size;
    for (Index i = 0; i < mc;) {
      const Index h = tile_rows<S>(mc, i);
      const S* at = ap != nullptr ? ap + i * kc : a + i;
      const Index stride = ap != nullptr ? h : lda;
      if (h == 4 * ps) {
        if constexpr (row_vectors<S> >= 4) tile<S, 4, NP, TB>(at, stride, b, ldb, kc, alpha, add, c + i, ldc);
      } else if (h == 2 * ps) {
        tile<S, 2, NP, TB>(at, stride, b, ldb, kc, alpha, add, c + i, ldc);
      } else {
        tile<S, 1, NP, TB>(at, stride, b, ldb, kc, alpha, add, c + i, ldc);
      }
      i += h;
    }
  }

  /// The largest packed tile of op(A) (tile rows × depth block) read tile by tile over all the strips (L1 is 32 KB
  /// or more on the CPUs of these sets; 48 KB on Zen 5): the input projections' 64 × 128 floats. Deeper tiles are
  /// read strip by strip (measured on Zen 5: 1.04× for the input projection, about 0.98× for the weight
  /// gradient's 64 × 256 tiles read tile by tile).
  static constexpr Index l1_tile_bytes = 32 * 1024;

  /// Columns from which a product packs op(A) block by block: below it, the copy would cost as much as the few
  /// tiles that read it, and op(A) = A is read in place.
  static constexpr Index pack_min_columns = 16;

  /// C (m × n) = alpha·op(A)·op(B) + beta·C, beta 0 or 1 (`accumulate`), for m a multiple of the vector size; with
  /// beta 0, C is only written (the first depth block stores, the others add). op(A) = A or Aᵀ (ta; A with column
  /// stride lda), or, when `prepacked` is not null, op(A) as `pack` wrote it; op(B) read in place as in `tile`.
  /// Every entry of C sums over q in the same order whatever m, n, the packing and the rows and columns around
  /// it (depth blocks of depth_block, each added into C): splitting C by rows or columns (the threads of
  /// cosil/nn/gemm.hpp) changes no bit.
  template <class S, bool TB>
  static void multiply(bool accumulate, Index m, Index n, Index k, S alpha, const S* a, Index lda, bool ta, const S* prepacked,
                       const S* b, Index ldb, S* c, Index ldc) {
    static thread_local std::vector<S, CacheAligned<S>> block;  // one row block × depth block, grow-only
    if (k == 0) {  // no depth block: C = beta·C
      if (!accumulate)
        for (Index j = 0; j < n; ++j) std::fill_n(c + j * ldc, m, S(0));
      return;
    }
    const bool pack_here = prepacked == nullptr && (ta || n >= pack_min_columns);
    if (pack_here && block.size() < static_cast<std::size_t>(row_block * depth_block)) block.resize(static_cast<std::size_t>(row_block * depth_block));
    for (Index q0 = 0; q0 < k; q0 += depth_block) {
      const Index kc = std::min(depth_block, k - q0);
      const S* bq = TB ? b + q0 * ldb : b + q0;
      const bool add = accumulate || q0 > 0;
      for (Index i0 = 0; i0 < m; i0 += row_block) {
        const Index mc = std::min(row_block, m - i0);
        const S* ap = nullptr;
        if (prepacked != nullptr) {
          ap = prepacked + q0 * m + i0 * kc;
        } else if (pack_here) {
          pack_block(a, lda, ta, i0, q0, mc, kc, block.data());
          ap = block.data();
        }
        const S* ai = a + q0 * lda + i0;  // read in place (only when ap is null: ta is false)
        // the strips of op(B) over rows [r, r + rows) of the block (ap, ai at its row r)
        auto strips = [&](Index r, Index rows, const S* apr, const S* air) {
          for (Index j = 0; j < n;) {
            const Index left = n - j;
            const S* bj = TB ? bq + j : bq + j * ldb;
            S* cij = c + j * ldc + i0 + r;
            if (left >= columns) {
              strip<S, columns, TB>(rows, kc, alpha, add, apr, air, lda, bj, ldb, cij, ldc);
              j += columns;
            } else if (left >= 4) {
              strip<S, 4, TB>(rows, kc, alpha, add, apr, air, lda, bj, ldb, cij, ldc);
              j += 4;
            } else if (left >= 2) {
              strip<S, 2, TB>(rows, kc, alpha, add, apr, air, lda, bj, ldb, cij, ldc);
              j += 2;
            } else {
              strip<S, 1, TB>(rows, kc, alpha, add, apr, air, lda, bj, ldb, cij, ldc);
              j += 1;
            }
          }
        };
        if (ap != nullptr && row_vectors<S> * Vec<S>::size * kc * static_cast<Index>(sizeof(S)) <= l1_tile_bytes) {
          // a packed tile that fits L1 is read from there by all the strips: tile by tile, each over every strip
          // (the same sums as strip by strip: only the order in which C's entries are computed changes)
          for (Index i = 0, h = 0; i < mc; i += h) {
            h = tile_rows<S>(mc, i);
            strips(i, h, ap + i * kc, nullptr);
          }
        } else {  // else strip by strip, each over every tile (a strip's op(B) stays in L1)
          strips(0, mc, ap, ai);
        }
      }
    }
  }
};
