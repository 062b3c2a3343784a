# A downstream project: finds an installed cosil with find_package and builds one of its examples.
#   cmake -S tests/consumer -B build/consumer -DCMAKE_PREFIX_PATH=<install prefix> && cmake --build build/consumer
cmake_minimum_required(VERSION 3.20)
project(cosil_consumer LANGUAGES CXX)

find_package(cosil 0.1 CONFIG REQUIRED)
message(STATUS "found cosil ${cosil_VERSION} in ${cosil_DIR}")

add_executable(consumer ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/custom_env.cpp)
target_link_libraries(consumer PRIVATE cosil::cosil)

# The adapters, when the engines are installed here too: their examples must build against the installed headers.
if(TARGET cosil::box2d)
  add_executable(consumer_lunarlander ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/lunarlander.cpp)
  target_link_libraries(consumer_lunarlander PRIVATE cosil::box2d)
endif()
if(TARGET cosil::mujoco)
  add_executable(consumer_bumps ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/bumps.cpp)
  target_link_libraries(consumer_bumps PRIVATE cosil::mujoco)
endif()
if(TARGET cosil::bullet)
  add_executable(consumer_block_picking ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/block_picking.cpp)
  target_link_libraries(consumer_block_picking PRIVATE cosil::bullet)
endif()
set(_adapters "")
foreach(a mujoco box2d bullet)
  if(TARGET cosil::${a})
    string(APPEND _adapters " ${a}=on")
  else()
    string(APPEND _adapters " ${a}=off")
  endif()
endforeach()
message(STATUS "cosil adapters in the consumer:${_adapters}")
