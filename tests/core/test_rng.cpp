#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "cosil/core/rng.hpp"

using cosil::Rng;

TEST_CASE("Rng: same seed, same stream; other seed, other stream", "[core][rng]") {
  Rng a(42), b(42), c(43);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const auto x = a(), y = b(), z = c();
    CHECK(x == y);
    differs |= (x != z);
  }
  CHECK(differs);
  a.reseed(42);
  Rng d(42);
  CHECK(a() == d());
}

TEST_CASE("Rng: uniform, integer and normal draws have the right moments", "[core][rng]") {
  Rng rng(3);
  const int n = 200000;
  double sum = 0, sum2 = 0, nsum = 0, nsum2 = 0;
  std::vector<int> counts(6, 0);
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    sum += u;
    sum2 += u * u;
    const double g = rng.normal();
    nsum += g;
    nsum2 += g * g;
    const auto k = rng.integer(-2, 3);
    REQUIRE(k >= -2);
    REQUIRE(k <= 3);
    ++counts[static_cast<std::size_t>(k + 2)];
  }
  CHECK(sum / n == Approx(0.5).margin(0.005));
  CHECK(sum2 / n - (sum / n) * (sum / n) == Approx(1.0 / 12).margin(0.002));
  CHECK(nsum / n == Approx(0.0).margin(0.01));
  CHECK(nsum2 / n == Approx(1.0).margin(0.01));
  for (int c : counts) CHECK(c == Approx(n / 6.0).epsilon(0.03));
}

TEST_CASE("Rng: split gives an independent, reproducible stream", "[core][rng]") {
  Rng a(5), b(5);
  Rng sa = a.split(), sb = b.split();
  CHECK(sa() == sb());
  CHECK(sa() != a());
}
