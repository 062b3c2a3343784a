// cosil/adapters/mujoco/bumps_model.hpp — the MuJoCo models of Bumps-1D and Bumps-2D (docs/domains.md §1.8, §2.8),
// generated from one description: the reference's "gripah" finger above two bumps. Lengths are the reference's
// units (one Bumps-1D cell = 8, one Bumps-2D cell = 16).
//
// The reference's model rebuilt from primitives, in world-aligned frames (the reference nests rotated frames;
// the world-frame geometry below is what they produce):
// * base: a slide along x (and one along y in 2-D); in 2-D the wrist also has a yaw hinge about the vertical,
//   which the domain sets kinematically before every step;
// * wrist at 6.95 below the base, the two finger hinges 5.5 below the wrist, both about world +y, range ±60°,
//   damping 8 (1-D) or 20 (2-D); masses and inertias are the reference's; a site on the wrist is the sensed point;
// * finger tips: the reference tip meshes are not available (§9 item 8). The narrow tip (parked away, never
//   touching) is a box over its mesh's bounding box; the wide tip is a convex prism over its bounding box
//   (x −2.9 … −0.2 from the hinge line, 6.92 … 15 below it, 1.5 thick) with the lower corner on the −x side
//   chamfered (bottom edge from x = −0.7, side from 11.5 below the hinge). A plain box digs its corner into a
//   dome met from the right, stalls, then flings off it, and the residual swing reads RIGHT on the next, empty
//   cell; with the chamfer the tip rides over. The θ outcomes of this model are validated against the intended
//   physics (§1.5) over random moves by tests/adapters/test_bumps.cpp;
// * bumps: a cylinder plus a sphere of the same radius (4, or 3 for Bumps-2D's small bump): exact. They are
//   immovable mocap bodies placed at reset. (Bumps-2D's are static in the reference; Bumps-1D's sit on slide
//   joints there, but their simulated position is never read — pushes are logical — and a shoved bump would only
//   corrupt the later θ readings.)
// * visual-only parts (floor, base cylinder) do not collide; the two finger tips, siblings on the wrist, do not
//   collide with each other;
// * the wide finger has no stiffness in the model: the domains apply its torsional spring (50 soft, 10000 hard)
//   as the generalised force −k·q before every step — exactly MuJoCo's explicit joint spring — so that the
//   compiled model is never written to and is shared read-only by every environment.
#pragma once

#include <sstream>
#include <string>

namespace cosil::mujoco {

/// What differs between the two Bumps models.
struct BumpsModel {
  const char* name;
  double timestep;
  double gravity_z;
  double base_height;     ///< 34.8 (1-D): tip bottom at 7.35; 33 (2-D): tip bottom at 5.55
  bool planar;            ///< 2-D: a y slide and the wrist's yaw hinge
  double finger_damping;  ///< 8 (1-D), 20 (2-D)
  double bump2_radius;    ///< 4 (1-D, two equal bumps), 3 (2-D's small bump)

  static BumpsModel one_d() { return {"cosil-bumps-1d", 0.002, 0.0, 34.8, false, 8.0, 4.0}; }
  static BumpsModel two_d() { return {"cosil-bumps-2d", 0.02, -9.81, 33.0, true, 20.0, 3.0}; }
};

/// The MJCF text of a Bumps model.
inline std::string bumps_mjcf(const BumpsModel& m) {
  std::ostringstream x;
  x.precision(10);
  const auto bump = [&](const char* name, double r) {
    x << "    <body name=\"" << name << "\" mocap=\"true\">\n"
      << "      <geom type=\"cylinder\" size=\"" << r << " " << r / 2 << "\" pos=\"0 0 " << r / 2 << "\"/>\n"
      << "      <geom type=\"sphere\" size=\"" << r << "\" pos=\"0 0 " << r << "\"/>\n"
      << "    </body>\n";
  };
  const auto finger = [&](const char* name, const char* inertia, const char* mass, const char* tip) {
    x << "        <body name=\"" << name << "\" pos=\"0 0 -5.5\">\n"
      << "          <joint name=\"hinge:" << name << "\" type=\"hinge\" axis=\"0 1 0\" limited=\"true\" "
      << "range=\"-1.0472 1.0472\" damping=\"" << m.finger_damping << "\"/>\n"
      << "          <inertial pos=\"0 0 0\" mass=\"" << mass << "\" diaginertia=\"" << inertia << "\"/>\n"
      << "          " << tip << "\n"
      << "        </body>\n";
  };
  x << "<mujoco model=\"" << m.name << "\">\n"
    << "  <compiler angle=\"radian\"/>\n"
    << "  <option timestep=\"" << m.timestep << "\" integrator=\"Euler\" gravity=\"0 0 " << m.gravity_z << "\"/>\n"
    << "  <asset>\n"
    << "    <mesh name=\"wide-tip\" vertex=\"-2.9 -0.75 -6.92  -0.2 -0.75 -6.92  -0.2 -0.75 -15  -0.7 -0.75 -15  "
       "-2.9 -0.75 -11.5  -2.9 0.75 -6.92  -0.2 0.75 -6.92  -0.2 0.75 -15  -0.7 0.75 -15  -2.9 0.75 -11.5\"/>\n"
    << "  </asset>\n"
    << "  <default>\n"
    << "    <joint armature=\"1\" damping=\"1\"/>\n"
    << "    <geom contype=\"1\" conaffinity=\"1\" condim=\"3\" friction=\"1 0.1 0.1\"/>\n"
    << "  </default>\n"
    << "  <worldbody>\n"
    << "    <geom name=\"floor\" type=\"plane\" size=\"240 240 1\" contype=\"0\" conaffinity=\"0\"/>\n"
    << "    <body name=\"gripah-base\" pos=\"0 0 " << m.base_height << "\">\n"
    << "      <joint name=\"slide:gripah-base-x\" type=\"slide\" axis=\"1 0 0\" limited=\"false\"/>\n";
  if (m.planar) x << "      <joint name=\"slide:gripah-base-y\" type=\"slide\" axis=\"0 1 0\" limited=\"false\"/>\n";
  x << "      <geom name=\"base\" type=\"cylinder\" size=\"5 1\" zaxis=\"1 0 0\" mass=\"0.01\" contype=\"0\" "
       "conaffinity=\"0\"/>\n"
    << "      <body name=\"wrist\" pos=\"0 0 -6.95\">\n";
  // The reference's yaw axis is world −z; with it, the reference's yaw values (0, −π/2) mean the same here.
  if (m.planar)
    x << "        <joint name=\"hinge:gripah-base\" type=\"hinge\" axis=\"0 0 -1\" limited=\"true\" "
         "range=\"-3.14159265 3.14159265\"/>\n";
  x << "        <inertial pos=\"0 0 0\" mass=\"0.18\" diaginertia=\"1 1 1\"/>\n"
    << "        <site name=\"gripah-center\" pos=\"0 0 0\"/>\n";
  finger("wide-finger", "1 0.99 1.01", "0.0167", "<geom name=\"wide-tip\" type=\"mesh\" mesh=\"wide-tip\" mass=\"0\"/>");
  finger("narrow-finger", "1 0.97 1.03", "0.016641",
         "<geom name=\"narrow-tip\" type=\"box\" pos=\"1.27 0 -10.795\" size=\"1.47 0.75 4.215\" mass=\"0\"/>");
  x << "      </body>\n"
    << "    </body>\n";
  bump("bump1", 4.0);
  bump("bump2", m.bump2_radius);
  x << "  </worldbody>\n"
    << "  <contact>\n"
    << "    <exclude body1=\"wide-finger\" body2=\"narrow-finger\"/>\n"
    << "  </contact>\n"
    << "  <actuator>\n"
    << "    <velocity name=\"velocity:x\" joint=\"slide:gripah-base-x\" kv=\"100\"/>\n";
  if (m.planar) x << "    <velocity name=\"velocity:y\" joint=\"slide:gripah-base-y\" kv=\"100\"/>\n";
  x << "    <velocity name=\"velocity:narrow-finger\" joint=\"hinge:narrow-finger\" kv=\"100\"/>\n"
    << "    <position name=\"position:narrow-finger\" joint=\"hinge:narrow-finger\" kp=\"100\"/>\n"
    << "  </actuator>\n"
    << "  <sensor>\n"
    << "    <framepos name=\"gripah-center\" objtype=\"site\" objname=\"gripah-center\"/>\n"
    << "  </sensor>\n"
    << "</mujoco>\n";
  return x.str();
}

}  // namespace cosil::mujoco
