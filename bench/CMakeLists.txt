# cosil-bench: timings of the engine, the update and the environments (see docs/performance.md).
# Build it with the `bench` preset (Release + -march=native) for the recorded figures.
add_executable(cosil-bench cosil_bench.cpp bench_sequence.cpp bench_peak.cpp bench_gemm.cpp bench_update.cpp bench_env.cpp bench_rollout.cpp
               bench_train.cpp)
target_link_libraries(cosil-bench PRIVATE cosil cosil_program_flags cosil_native_flags)
target_compile_definitions(cosil-bench PRIVATE COSIL_COUNT_FLOPS)
# cosil-bench train runs the program of the same build (without it, the command says so)
if(TARGET cosil_cli)
  target_compile_definitions(cosil-bench PRIVATE COSIL_PROGRAM="$<TARGET_FILE:cosil_cli>")
  add_dependencies(cosil-bench cosil_cli)
endif()
# The physics domains' throughput (cosil-bench env) when their adapters are on.
if(COSIL_HAVE_MUJOCO)
  target_link_libraries(cosil-bench PRIVATE cosil::mujoco)
endif()
if(COSIL_HAVE_BOX2D)
  target_link_libraries(cosil-bench PRIVATE cosil::box2d)
endif()
if(COSIL_HAVE_BULLET)
  target_link_libraries(cosil-bench PRIVATE cosil::bullet)
endif()
