find_package(Catch2 2.13 REQUIRED)
include(Catch)

# Catch2's main, compiled once.
add_library(cosil_test_main OBJECT main.cpp)
target_link_libraries(cosil_test_main PUBLIC cosil Catch2::Catch2 cosil_program_flags)

# cosil_add_test(NAME src...): one executable per test file; every test case becomes one CTest test.
# Cases tagged [slow] get the CTest label `slow` and are left out of the default run (ctest -LE slow);
# run them with `ctest -L slow` (preset `slow`).
function(cosil_add_test name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:cosil_test_main>)
  target_link_libraries(${name} PRIVATE cosil Catch2::Catch2 cosil_program_flags)
  target_compile_definitions(${name} PRIVATE COSIL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  catch_discover_tests(${name} TEST_SPEC "~[slow]" PROPERTIES LABELS fast)
  set(has_slow OFF)
  foreach(src ${ARGN})
    file(STRINGS ${src} slow_lines REGEX "\\[slow\\]")
    if(slow_lines)
      set(has_slow ON)
    endif()
  endforeach()
  if(has_slow)
    catch_discover_tests(${name} TEST_SPEC "[slow]" TEST_PREFIX "slow:" PROPERTIES LABELS slow)
  endif()
endfunction()

cosil_add_test(test_core core/test_rng.cpp core/test_concepts.cpp core/test_error.cpp core/test_io.cpp)

# Compile-fail checks: each source must NOT compile, and the compiler's message must name the concept.
function(cosil_add_compile_fail_test name source regex)
  add_executable(${name} EXCLUDE_FROM_ALL ${source})
  target_link_libraries(${name} PRIVATE cosil)
  add_test(NAME compile_fail:${name}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target ${name} --config $<CONFIG>)
  # WILL_FAIL: the build must fail; FAIL_REGULAR_EXPRESSION cannot be used for the positive check, so a
  # second test greps the same build's output for the concept's name.
  set_tests_properties(compile_fail:${name} PROPERTIES WILL_FAIL TRUE LABELS fast RESOURCE_LOCK cosil_build_tree)
  add_test(NAME compile_fail:${name}:names_concept
           COMMAND ${CMAKE_COMMAND} -DTARGET=${name} -DBINARY_DIR=${CMAKE_BINARY_DIR} -DREGEX=${regex}
                   -DCONFIG=$<CONFIG> -P ${CMAKE_CURRENT_SOURCE_DIR}/compile_fail/expect_error.cmake)
  set_tests_properties(compile_fail:${name}:names_concept PROPERTIES LABELS fast RESOURCE_LOCK cosil_build_tree)
endfunction()

# GCC: "required for the satisfaction of 'Env<E>'"; Clang: "does not satisfy 'Env'".
cosil_add_compile_fail_test(cf_not_an_env compile_fail/not_an_env.cpp "satisfaction of [^ ]*Env<|does not satisfy [^ ]*Env")
cosil_add_compile_fail_test(cf_not_an_expert compile_fail/not_an_expert.cpp "satisfaction of [^ ]*Expert<|does not satisfy [^ ]*Expert")
# A method with needs_expert (COSIL, DAgger) cannot train without an Expert of a PrivilegedEnv.
cosil_add_compile_fail_test(cf_cosil_without_expert compile_fail/cosil_without_expert.cpp "needs_expert.*PrivilegedEnv.*Expert")
cosil_add_compile_fail_test(cf_dagger_on_plain_env compile_fail/dagger_on_plain_env.cpp "satisfaction of [^ ]*Expert<|does not satisfy [^ ]*Expert")

cosil_add_test(test_nn nn/test_fixtures.cpp nn/test_gradcheck.cpp nn/test_serialize.cpp nn/test_packed.cpp nn/test_gemm.cpp
                      nn/test_lstm_cell.cpp nn/test_gemm_bf16.cpp nn/test_parallel.cpp)

cosil_add_test(test_replay replay/test_episode_replay.cpp)
cosil_add_test(test_envs envs/test_car_flag.cpp envs/test_minigrid.cpp envs/test_check_env.cpp envs/test_block_picking_view.cpp)
cosil_add_test(test_learner learner/test_learner.cpp learner/test_update_reference.cpp learner/test_methods.cpp learner/test_policy.cpp
               learner/test_hybrids.cpp learner/test_asymmetric.cpp learner/test_guard.cpp learner/test_resume.cpp
               learner/test_ppo.cpp learner/test_pixels.cpp learner/test_evaluation.cpp learner/test_threads.cpp)
# The allocation test replaces the global operator new; AddressSanitizer replaces it too, so the test is built
# only without sanitizers (it runs in the README's test command and in CI's first stage).
if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  cosil_add_test(test_alloc alloc/test_no_allocation.cpp)
endif()

# Physics adapters: their tests exist when the adapter is on (the build says which are off and why).
if(COSIL_HAVE_BOX2D)
  cosil_add_test(test_box2d adapters/test_lunar_lander.cpp)
  target_link_libraries(test_box2d PRIVATE cosil::box2d)
endif()
if(COSIL_HAVE_MUJOCO)
  cosil_add_test(test_mujoco adapters/test_bumps.cpp)
  target_link_libraries(test_mujoco PRIVATE cosil::mujoco)
endif()
if(COSIL_HAVE_BULLET)
  cosil_add_test(test_bullet adapters/test_block_picking.cpp)
  target_link_libraries(test_bullet PRIVATE cosil::bullet)
endif()

# The cosil program end to end (every method trains one iteration and evaluates; bad names are refused).
if(TARGET cosil_cli)
  add_test(NAME program:every_method_trains_and_evaluates
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_program.sh $<TARGET_FILE:cosil_cli>)
  set_tests_properties(program:every_method_trains_and_evaluates PROPERTIES LABELS fast)
endif()
# cosil-bench train (the whole training job as one measurement, issue #15) runs the program of the same build.
if(TARGET cosil_cli AND TARGET cosil-bench)
  add_test(NAME bench:train COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_bench_train.sh $<TARGET_FILE:cosil-bench>)
  set_tests_properties(bench:train PROPERTIES LABELS fast)
endif()
# kill -9 at random moments (and during checkpoint writes), then --resume: the same files as a run never killed.
# Three trials in the default run; twenty with the label slow (ctest -L slow), as docs/reliability.md reports.
if(TARGET cosil_cli)
  add_test(NAME program:kill_and_resume COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_kill.sh $<TARGET_FILE:cosil_cli> 3 1)
  set_tests_properties(program:kill_and_resume PROPERTIES LABELS fast)
  add_test(NAME slow:program:kill_and_resume_20 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_kill.sh $<TARGET_FILE:cosil_cli> 20 2)
  set_tests_properties(slow:program:kill_and_resume_20 PROPERTIES LABELS slow)
endif()

# The fuzz targets (tests/fuzz/targets.hpp): their regression corpus replayed and a mutation sweep of the seeds,
# built with COSIL_FUZZING as the libFuzzer harnesses of scripts/fuzz.sh are; and the program writing the seeds.
find_package(tomlplusplus 3 QUIET)
if(TARGET cosil_cli)
  cosil_add_test(test_fuzz_corpus fuzz/test_corpus.cpp)
  target_compile_definitions(test_fuzz_corpus PRIVATE COSIL_FUZZING=1 COSIL_FUZZ_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus")
  target_include_directories(test_fuzz_corpus PRIVATE ${PROJECT_SOURCE_DIR}/apps/cosil)
  if(tomlplusplus_FOUND)  # the sweep-file target
    target_sources(test_fuzz_corpus PRIVATE ${PROJECT_SOURCE_DIR}/apps/cosil/sweep.cpp)
    target_link_libraries(test_fuzz_corpus PRIVATE tomlplusplus::tomlplusplus)
    target_compile_definitions(test_fuzz_corpus PRIVATE COSIL_HAVE_TOMLPLUSPLUS=1)
  endif()
  add_executable(cosil-fuzz-seeds fuzz/make_seeds.cpp)
  target_link_libraries(cosil-fuzz-seeds PRIVATE cosil cosil_program_flags)
  target_include_directories(cosil-fuzz-seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/apps/cosil)
endif()

# cosil sweep end to end (when the program has it: toml++ found, apps/CMakeLists.txt)
if(TARGET cosil_cli AND tomlplusplus_FOUND)
  add_test(NAME program:sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_sweep.sh $<TARGET_FILE:cosil_cli>
                                      ${PROJECT_SOURCE_DIR}/experiments)
  set_tests_properties(program:sweep PROPERTIES LABELS fast)
  # cosil sweep --slurm on a one-node Slurm cluster; skipped (77) without Slurm or root, except under
  # COSIL_REQUIRE_SLURM=1 (CI installs Slurm and sets it). RUN_SERIAL: it starts daemons on fixed ports.
  add_test(NAME program:slurm COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_slurm.sh $<TARGET_FILE:cosil_cli>
                                      ${PROJECT_SOURCE_DIR}/scripts/slurm-single-node.sh)
  set_tests_properties(program:slurm PROPERTIES LABELS fast SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 900)
endif()
