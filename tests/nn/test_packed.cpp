#include <catch2/catch.hpp>

#include "cosil/nn/packed.hpp"
#include "cosil/nn/types.hpp"

using cosil::nn::PackedLayout;

TEST_CASE("PackedLayout sorts by length and shrinks the active batch", "[nn][packed]") {
  const PackedLayout layout(std::vector<int>{3, 5, 1, 5});
  CHECK(layout.sequences() == 4);
  CHECK(layout.steps() == 5);
  CHECK(layout.total() == 14);
  // sorted (stable): lengths 5 (seq 1), 5 (seq 3), 3 (seq 0), 1 (seq 2)
  CHECK(layout.original(0) == 1);
  CHECK(layout.original(1) == 3);
  CHECK(layout.original(2) == 0);
  CHECK(layout.original(3) == 2);
  CHECK(layout.rank(2) == 3);
  const std::vector<int> sizes{4, 3, 3, 2, 2};
  for (int t = 0; t < 5; ++t) CHECK(layout.batch_size(t) == sizes[static_cast<std::size_t>(t)]);
  CHECK(layout.offset(3) == 10);
  CHECK(layout.column(4, 1) == 13);
  CHECK_THROWS_AS(PackedLayout(std::vector<int>{2, 0}), cosil::Error);
  CHECK_THROWS_AS(PackedLayout(std::vector<int>{}), cosil::Error);
}

TEST_CASE("pack and unpack are inverse on valid steps and zero the padding", "[nn][packed]") {
  const PackedLayout layout(std::vector<int>{2, 4, 3});
  Eigen::MatrixXd padded(2, 4 * 3);
  for (int c = 0; c < padded.cols(); ++c) padded.col(c).setConstant(c + 1);
  Eigen::MatrixXd packed(2, layout.total()), back(2, 4 * 3);
  cosil::nn::pack(layout, padded, packed);
  cosil::nn::unpack(layout, packed, 4, back);
  for (int t = 0; t < 4; ++t)
    for (int b = 0; b < 3; ++b) {
      const int len = std::vector<int>{2, 4, 3}[static_cast<std::size_t>(b)];
      if (t < len) CHECK(back.col(t * 3 + b) == padded.col(t * 3 + b));
      else CHECK(back.col(t * 3 + b).isZero(0.0));
    }
}

TEST_CASE("partition_by_length balances the total length", "[nn][packed]") {
  const PackedLayout layout(std::vector<int>{10, 10, 10, 10, 5, 5, 5, 5});
  std::vector<int> bounds;
  cosil::nn::partition_by_length(layout, 2, bounds);
  REQUIRE(bounds.size() == 3);
  CHECK(bounds[0] == 0);
  CHECK(bounds[1] == 3);  // 30 of 60 steps
  CHECK(bounds[2] == 8);
}
