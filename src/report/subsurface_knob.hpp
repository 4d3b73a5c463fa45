// subsurface_knob.hpp — knob 11 of the accuracy report: the subsurface
// models (diffuse, dipole, burley, walk at few samples) against the random
// walk at many, on a marble bunny and a skin Suzanne.
#pragma once
#include "shadelab/report.hpp"

namespace shadelab {

// The models the knob renders, from the working folder (the repository
// root, as `make report` runs): the shared third-party meshes and the MTL
// files of models/ that give them a medium.
inline constexpr const char* subsurface_knob_bunny = "../shared/models/bunny/stanford-bunny.obj";
inline constexpr const char* subsurface_knob_suzanne = "../shared/models/suzanne/suzanne.obj";

// Walks per point of the knob's reference image.
inline constexpr int subsurface_reference_walks = 64;

// The knob at `side` x `side` pixels. Variant 0 is the marble bunny
// (models/marble.mtl), 1 the skin Suzanne (models/skin.mtl); each is lit
// by one point light from behind and one from the side, with shadows, so
// what reaches the camera has mostly travelled under the surface. When a
// mesh is absent the knob says so in Knob::unavailable and renders nothing.
Knob subsurface_knob(int side);

}  // namespace shadelab
