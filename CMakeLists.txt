cmake_minimum_required(VERSION 3.20)
project(cosil VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Cross-Observability Soft Imitation Learning: header-only C++20 RL under partial observability")

# Top-level detection (as nlohmann/json does): tests, examples and benchmarks default on only when cosil is
# the project being built, not when it is added with add_subdirectory() or FetchContent.
if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(COSIL_IS_TOP_LEVEL ON)
else()
  set(COSIL_IS_TOP_LEVEL OFF)
endif()

option(COSIL_BUILD_TESTS "Build the Catch2 tests" ${COSIL_IS_TOP_LEVEL})
option(COSIL_BUILD_PROGRAMS "Build the cosil program (apps/cosil)" ${COSIL_IS_TOP_LEVEL})
option(COSIL_BUILD_EXAMPLES "Build the examples" ${COSIL_IS_TOP_LEVEL})
option(COSIL_BUILD_BENCHMARKS "Build the cosil-bench program" ${COSIL_IS_TOP_LEVEL})
option(COSIL_INSTALL "Generate the install and export rules" ${COSIL_IS_TOP_LEVEL})
option(COSIL_NATIVE "Add -march=native to examples and benchmarks (never to the exported target)" OFF)
option(COSIL_WERROR "Treat warnings as errors in cosil's own programs and tests (CI)" OFF)
set(COSIL_WITH_MUJOCO AUTO CACHE STRING "Build the MuJoCo adapter (ON, OFF or AUTO = when libmujoco-dev is found)")
set(COSIL_WITH_BOX2D AUTO CACHE STRING "Build the Box2D adapter (ON, OFF or AUTO = when libbox2d-dev is found)")
set(COSIL_WITH_BULLET AUTO CACHE STRING "Build the Bullet adapter (ON, OFF or AUTO = when libbullet-dev is found)")
foreach(opt COSIL_WITH_MUJOCO COSIL_WITH_BOX2D COSIL_WITH_BULLET)
  set_property(CACHE ${opt} PROPERTY STRINGS AUTO ON OFF)
endforeach()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES AND COSIL_IS_TOP_LEVEL)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# ---- the library: one INTERFACE target --------------------------------------------------------------
add_library(cosil INTERFACE)
add_library(cosil::cosil ALIAS cosil)
target_compile_features(cosil INTERFACE cxx_std_20)
target_include_directories(cosil INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(cosil INTERFACE Eigen3::Eigen Threads::Threads)

# ---- optional physics adapters -------------------------------------------------------------------------
# Each adapter is its own INTERFACE target, built when its Debian package is found (AUTO) or demanded (ON).
include(cmake/CosilAdapters.cmake)

# ---- flags for cosil's own programs (never exported) ---------------------------------------------------
add_library(cosil_program_flags INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(cosil_program_flags INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${COSIL_WERROR}>:-Werror>
    # GCC 12 reports false positives inside its own headers: -Wrestrict in std::string's operator+ (GCC bug
    # 105651) and -Wmaybe-uninitialized in the AVX-512 intrinsics that Eigen uses under -march=native
    $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict -Wno-maybe-uninitialized>)
endif()
add_library(cosil_native_flags INTERFACE)
if(COSIL_NATIVE)
  target_compile_options(cosil_native_flags INTERFACE -march=native)
endif()
# What the programs were built with, reported by `cosil-bench` and in each run's summary.json.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _cosil_bt)
set(COSIL_BUILD_FLAGS "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_cosil_bt}}")
if(COSIL_NATIVE)
  string(APPEND COSIL_BUILD_FLAGS " -march=native")
endif()
string(STRIP "${COSIL_BUILD_FLAGS}" COSIL_BUILD_FLAGS)
target_compile_definitions(cosil_program_flags INTERFACE "COSIL_BUILD_FLAGS=\"${COSIL_BUILD_FLAGS}\"")

# cosil's programs: each links cosil plus the project-only flags (warnings; -march=native with COSIL_NATIVE).
function(cosil_add_program name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE cosil cosil_program_flags cosil_native_flags)
endfunction()

if(COSIL_BUILD_PROGRAMS)
  add_subdirectory(apps)
endif()
if(COSIL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(COSIL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(COSIL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# ---- install and export (find_package(cosil CONFIG)) -------------------------------------------------
if(COSIL_INSTALL)
  include(CMakePackageConfigHelpers)
  set(COSIL_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/cosil)  # header-only: architecture independent
  install(DIRECTORY include/cosil DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(TARGETS cosil EXPORT cosilTargets)
  install(EXPORT cosilTargets NAMESPACE cosil:: DESTINATION ${COSIL_CMAKE_DIR})
  configure_package_config_file(cmake/cosilConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/cosilConfig.cmake
    INSTALL_DESTINATION ${COSIL_CMAKE_DIR})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cosilConfigVersion.cmake
    COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cosilConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/cosilConfigVersion.cmake
    DESTINATION ${COSIL_CMAKE_DIR})
  install(FILES LICENSE README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
endif()
