// cosil/core/version.hpp — the library version (kept in step with CMakeLists.txt's project()).
#pragma once

#define COSIL_VERSION_MAJOR 0
#define COSIL_VERSION_MINOR 1
#define COSIL_VERSION_PATCH 0
#define COSIL_VERSION_STRING "0.1.0"

namespace cosil {
inline constexpr const char* version = COSIL_VERSION_STRING;
}
