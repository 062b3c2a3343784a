# A downstream project: finds an installed cosil with find_package and builds one of its examples.
#   cmake -S tests/consumer -B build/consumer -DCMAKE_PREFIX_PATH=<install prefix> && cmake --build build/consumer
cmake_minimum_required(VERSION 3.20)
project(cosil_consumer LANGUAGES CXX)

find_package(cosil 0.1 CONFIG REQUIRED)
message(STATUS "found cosil ${cosil_VERSION} in ${cosil_DIR}")

add_executable(consumer ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/custom_env.cpp)
target_link_libraries(consumer PRIVATE cosil::cosil)
