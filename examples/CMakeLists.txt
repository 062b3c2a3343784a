# cosil's programs. Each links cosil plus the project-only flags (warnings; -march=native with COSIL_NATIVE).
function(cosil_add_program name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE cosil cosil_program_flags cosil_native_flags)
endfunction()

cosil_add_program(example_custom_env custom_env.cpp)

# The cosil program: train and evaluate on the paper's domains.
cosil_add_program(cosil_cli cosil/main.cpp cosil/domain_car_flag.cpp cosil/domain_minigrid.cpp)
set_target_properties(cosil_cli PROPERTIES OUTPUT_NAME cosil)
# The physics domains join the program when their adapter is on (cmake/CosilAdapters.cmake).
if(COSIL_HAVE_BOX2D)
  target_sources(cosil_cli PRIVATE cosil/domain_lunarlander.cpp)
  target_link_libraries(cosil_cli PRIVATE cosil::box2d)
endif()
if(COSIL_HAVE_MUJOCO)
  target_sources(cosil_cli PRIVATE cosil/domain_bumps.cpp)
  target_link_libraries(cosil_cli PRIVATE cosil::mujoco)
endif()
if(COSIL_INSTALL)
  install(TARGETS cosil_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# One short program per domain showing the compile-time composition (using Agent = cosil::Learner<...>).
cosil_add_program(example_car_flag car_flag.cpp)
cosil_add_program(example_minigrid_memory minigrid_memory.cpp)
cosil_add_program(example_minigrid_crossing minigrid_crossing.cpp)

# One example per physics adapter, built when the adapter is on.
if(COSIL_HAVE_BOX2D)
  cosil_add_program(example_lunarlander lunarlander.cpp)
  target_link_libraries(example_lunarlander PRIVATE cosil::box2d)
endif()
if(COSIL_HAVE_MUJOCO)
  cosil_add_program(example_bumps bumps.cpp)
  target_link_libraries(example_bumps PRIVATE cosil::mujoco)
endif()
