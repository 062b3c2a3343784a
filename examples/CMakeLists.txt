# The examples: short programs that show compile-time composition and deployment (cosil_add_program is defined
# in the top-level CMakeLists.txt).
cosil_add_program(example_custom_env custom_env.cpp)

# One short program per domain showing the compile-time composition (using Agent = cosil::Learner<...>).
cosil_add_program(example_car_flag car_flag.cpp)
cosil_add_program(example_minigrid_memory minigrid_memory.cpp)
cosil_add_program(example_minigrid_crossing minigrid_crossing.cpp)
# A trained Minigrid policy against its state expert on fresh episodes (how often it agrees, whether it succeeds).
cosil_add_program(example_expert_agreement expert_agreement.cpp)

# One example per physics adapter, built when the adapter is on.
if(COSIL_HAVE_BOX2D)
  cosil_add_program(example_lunarlander lunarlander.cpp)
  target_link_libraries(example_lunarlander PRIVATE cosil::box2d)
endif()
if(COSIL_HAVE_MUJOCO)
  cosil_add_program(example_bumps bumps.cpp)
  target_link_libraries(example_bumps PRIVATE cosil::mujoco)
endif()
if(COSIL_HAVE_BULLET)
  cosil_add_program(example_block_picking block_picking.cpp)
  target_link_libraries(example_block_picking PRIVATE cosil::bullet)
endif()
