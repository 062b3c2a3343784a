// cosil/cosil.hpp — the umbrella header: everything that needs only the standard library and Eigen.
// The physics adapters (cosil/adapters/{mujoco,box2d,bullet}) are never included from here.
#pragma once

#include "cosil/core/concepts.hpp"
#include "cosil/core/error.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/core/state_features.hpp"
#include "cosil/core/step.hpp"
#include "cosil/core/version.hpp"
