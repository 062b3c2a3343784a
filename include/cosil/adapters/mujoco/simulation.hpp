// cosil/adapters/mujoco/simulation.hpp — the small layer between the Bumps domains and MuJoCo's C API
// (Debian libmujoco-dev 2.2.2; target cosil::mujoco).
//
// * A model is compiled once from XML text held in memory (through a heap-allocated virtual file system: the
//   Debian package ships no model files, docs/domains.md §8.1) and shared, read-only, by every environment instance;
//   each instance owns its own mjData. The domains never write to the model: per-episode and per-step settings
//   live in mjData (mocap bodies, applied forces), so instances on different threads cannot disturb each other.
// * MuJoCo failures become exceptions: a model that does not compile raises cosil::IoError with MuJoCo's own
//   message; a name missing from the model raises cosil::Error naming it; a simulation that diverges (MuJoCo's
//   bad-qpos/qvel/qacc warnings) raises cosil::Error naming the domain and the warning (MuJoCo's default warning
//   handler also prints it and appends it to MUJOCO_LOG.TXT in the working directory; a program that wants
//   otherwise sets MuJoCo's global mju_user_warning). MuJoCo's global error callback is never relied on: inputs
//   are validated before they reach MuJoCo.
#pragma once

#include <mujoco/mujoco.h>

#include <cstring>
#include <memory>
#include <string>
#include <string_view>

#include "cosil/core/error.hpp"

namespace cosil::mujoco {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::shared_ptr<const mjModel>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Compiles MJCF text (one file, no external assets) into a model; `name` appears in error messages.
inline ModelPtr compile_model(std::string_view xml, std::string_view name) {
  // mjVFS is about 2 MB: never on the stack.
  struct Vfs {
    mjVFS vfs;
    Vfs() { mj_defaultVFS(&vfs); }
    ~Vfs() { mj_deleteVFS(&vfs); }
  };
  auto vfs = std::make_unique<Vfs>();
  const std::string file = std::string(name) + ".xml";
  if (mj_makeEmptyFileVFS(&vfs->vfs, file.c_str(), static_cast<int>(xml.size())) != 0)
    throw IoError("MuJoCo: cannot create the in-memory model file " + file);
  const int index = mj_findFileVFS(&vfs->vfs, file.c_str());
  if (index < 0) throw IoError("MuJoCo: in-memory model file " + file + " not found after creation");
  std::memcpy(vfs->vfs.filedata[index], xml.data(), xml.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(file.c_str(), &vfs->vfs, error, sizeof error);
  if (!m) throw IoError("MuJoCo: model " + std::string(name) + " does not compile: " + error);
  return ModelPtr(m, ModelDeleter{});
}

/// A fresh mjData for `model`.
inline DataPtr make_data(const mjModel* model) {
  mjData* d = mj_makeData(model);
  if (!d) throw IoError("MuJoCo: mj_makeData failed (out of memory?)");
  return DataPtr(d);
}

/// The id of a named model element, or an Error naming what is missing.
inline int id_of(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw Error(std::string("MuJoCo model: no element named '") + name + "'");
  return id;
}

/// Joint name → its qpos slot (every joint of the Bumps models is 1-DoF, but look it up rather than assume).
inline int qpos_of(const mjModel* m, const char* joint) { return m->jnt_qposadr[id_of(m, mjOBJ_JOINT, joint)]; }
/// Joint name → its qvel (DoF) slot.
inline int dof_of(const mjModel* m, const char* joint) { return m->jnt_dofadr[id_of(m, mjOBJ_JOINT, joint)]; }

/// Drives a slide until the position sensor value `sensor` has passed `target` in direction `dir` (±1): before
/// each mj_step, `before_step(d)` sets the controls and forces. The sensor is read after mj_step, i.e. one step
/// stale (MuJoCo computes sensors before integrating); the Bumps domains keep this so that a move stops at the
/// same step as the reference (docs/domains.md §1.5 item 4). Gives up after `max_steps` (a jammed finger cannot hang
/// the program) and returns the number of steps taken.
template <class BeforeStep>
int drive_until_past(const mjModel* m, mjData* d, int sensor, double target, int dir, int max_steps,
                     BeforeStep&& before_step) {
  int steps = 0;
  while (dir > 0 ? d->sensordata[sensor] <= target : d->sensordata[sensor] >= target) {
    before_step(d);
    mj_step(m, d);
    if (++steps >= max_steps) break;
  }
  return steps;
}

/// Throws if MuJoCo flagged the state as diverged since the last reset (checked after every action).
inline void check_stable(const mjData* d, std::string_view domain) {
  static constexpr struct {
    int warning;
    const char* what;
  } bad[] = {{mjWARN_BADQPOS, "bad number in qpos"},
             {mjWARN_BADQVEL, "bad number in qvel"},
             {mjWARN_BADQACC, "bad number in qacc"}};
  for (const auto& b : bad)
    if (d->warning[b.warning].number > 0)
      throw Error(std::string(domain) + ": the MuJoCo simulation diverged (" + b.what + " at time " +
                  std::to_string(d->time) + ")");
}

}  // namespace cosil::mujoco
