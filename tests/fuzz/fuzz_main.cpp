// The libFuzzer entry point of one target (COSIL_FUZZ_TARGET, a name of tests/fuzz/targets.hpp); built and run by
// scripts/fuzz.sh with clang-14 -fsanitize=fuzzer,address,undefined.
#include <cstddef>
#include <cstdint>

#include "fuzz/targets.hpp"

#ifndef COSIL_FUZZ_TARGET
#error "define COSIL_FUZZ_TARGET, e.g. -DCOSIL_FUZZ_TARGET=\"checkpoint\""
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cosil::fuzz::run_target(COSIL_FUZZ_TARGET, data, size);
  return 0;
}
