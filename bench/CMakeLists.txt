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
# cosil-bench-libs: the products on cosil's kernels against libxsmm and oneDNN (docs/performance.md); only where
# both are installed (scripts/setup-debian.sh --bench), never a dependency of the library or its tests.
find_path(COSIL_LIBXSMM_INCLUDE libxsmm.h)
find_library(COSIL_LIBXSMM_LIB NAMES libxsmm.a xsmm)
find_library(COSIL_LIBXSMM_NOBLAS_LIB NAMES libxsmmnoblas.a xsmmnoblas)
find_path(COSIL_DNNL_INCLUDE dnnl.hpp)
find_library(COSIL_DNNL_LIB dnnl)
if(COSIL_LIBXSMM_INCLUDE AND COSIL_LIBXSMM_LIB AND COSIL_LIBXSMM_NOBLAS_LIB AND COSIL_DNNL_INCLUDE AND COSIL_DNNL_LIB)
  add_executable(cosil-bench-libs bench_kernel_libs.cpp)
  target_include_directories(cosil-bench-libs SYSTEM PRIVATE ${COSIL_LIBXSMM_INCLUDE} ${COSIL_DNNL_INCLUDE})
  target_link_libraries(cosil-bench-libs PRIVATE cosil cosil_program_flags cosil_native_flags ${COSIL_LIBXSMM_LIB}
                        ${COSIL_LIBXSMM_NOBLAS_LIB} ${COSIL_DNNL_LIB} ${CMAKE_DL_LIBS} Threads::Threads)
  message(STATUS "cosil: cosil-bench-libs on (libxsmm ${COSIL_LIBXSMM_LIB}, oneDNN ${COSIL_DNNL_LIB})")
else()
  message(STATUS "cosil: cosil-bench-libs off (needs libxsmm-dev and libdnnl-dev: scripts/setup-debian.sh --bench)")
endif()
