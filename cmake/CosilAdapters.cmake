# Optional physics adapters. Each COSIL_WITH_<X> is AUTO (build when the Debian package is found), ON (fail
# the configure if it is missing) or OFF. One status line says which adapters are on and why the others are off.
set(_cosil_adapter_report "")

# mode: CONFIG or MODULE (how find_package looks for the engine).
function(_cosil_adapter name option package mode hint found_var)
  set(${found_var} OFF PARENT_SCOPE)
  if(${option} STREQUAL "OFF")
    set(_cosil_adapter_report "${_cosil_adapter_report} ${name}=off(${option}=OFF)" PARENT_SCOPE)
    return()
  endif()
  if(${option} STREQUAL "ON")
    find_package(${package} ${mode} REQUIRED)
  else()
    find_package(${package} ${mode} QUIET)
  endif()
  string(TOUPPER ${package} _upper)
  if(${package}_FOUND OR ${_upper}_FOUND)
    set(${found_var} ON PARENT_SCOPE)
    set(_cosil_adapter_report "${_cosil_adapter_report} ${name}=on" PARENT_SCOPE)
  else()
    set(_cosil_adapter_report "${_cosil_adapter_report} ${name}=off(${hint} not found)" PARENT_SCOPE)
  endif()
endfunction()

# MuJoCo's CMake package needs qhull's package (libqhull-dev) as well.
_cosil_adapter(mujoco COSIL_WITH_MUJOCO mujoco CONFIG "libmujoco-dev/libqhull-dev" COSIL_HAVE_MUJOCO)
_cosil_adapter(box2d COSIL_WITH_BOX2D box2d CONFIG "libbox2d-dev" COSIL_HAVE_BOX2D)
# Bullet through CMake's own FindBullet module: Debian's BulletConfig.cmake sets relative include paths and names
# a library only libbullet-extras-dev has (domains.md §8.3).
_cosil_adapter(bullet COSIL_WITH_BULLET Bullet MODULE "libbullet-dev" COSIL_HAVE_BULLET)

string(STRIP "${_cosil_adapter_report}" _cosil_adapter_report)
message(STATUS "cosil adapters: ${_cosil_adapter_report}")

# The adapter targets: cosil::mujoco, cosil::box2d, cosil::bullet (each = cosil + the engine).
if(COSIL_HAVE_MUJOCO)
  add_library(cosil_mujoco INTERFACE)
  add_library(cosil::mujoco ALIAS cosil_mujoco)
  target_link_libraries(cosil_mujoco INTERFACE cosil mujoco::mujoco)
  target_compile_definitions(cosil_mujoco INTERFACE COSIL_HAVE_MUJOCO=1)
endif()
if(COSIL_HAVE_BOX2D)
  add_library(cosil_box2d INTERFACE)
  add_library(cosil::box2d ALIAS cosil_box2d)
  target_link_libraries(cosil_box2d INTERFACE cosil box2d::box2d)
  target_compile_definitions(cosil_box2d INTERFACE COSIL_HAVE_BOX2D=1)
endif()
if(COSIL_HAVE_BULLET)
  # FindBullet's variables are not targets: found inside _cosil_adapter they ended with its scope
  find_package(Bullet MODULE REQUIRED)
  add_library(cosil_bullet INTERFACE)
  add_library(cosil::bullet ALIAS cosil_bullet)
  target_include_directories(cosil_bullet INTERFACE ${BULLET_INCLUDE_DIRS})
  target_link_libraries(cosil_bullet INTERFACE cosil ${BULLET_LIBRARIES})
  target_compile_definitions(cosil_bullet INTERFACE COSIL_HAVE_BULLET=1)
endif()
