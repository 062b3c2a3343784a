#include <catch2/catch.hpp>

#include "cosil/core/error.hpp"

TEST_CASE("require names the bad value and why", "[core][error]") {
  CHECK_NOTHROW(cosil::require(true, "learning_rate", 0.1, "must be > 0"));
  try {
    cosil::require(false, "learning_rate", -0.5, "must be > 0");
    FAIL("no exception");
  } catch (const cosil::Error& e) {
    CHECK(std::string(e.what()) == "learning_rate = -0.5: must be > 0");
  }
}
