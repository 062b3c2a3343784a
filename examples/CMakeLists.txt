# cosil's programs. Each links cosil plus the project-only flags (warnings; -march=native with COSIL_NATIVE).
function(cosil_add_program name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE cosil cosil_program_flags cosil_native_flags)
endfunction()

cosil_add_program(example_custom_env custom_env.cpp)
