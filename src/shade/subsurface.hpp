// subsurface.hpp — subsurface scattering with probe rays (King, Kulla,
// Conty & Fajardo 2013, "BSSRDF importance sampling"), the traced path's
// term for materials with a medium under the `dipole` and `burley` models.
#pragma once
#include <cstdint>

#include "shade/shade_rows.hpp"

namespace shadelab {

// Adds, into the OR, OG, OB slots of the n points of SoA block `a`, the
// light that enters the medium near each point with a medium and leaves at
// it:  L_o = Ft(θo) Σ_hits R(|x_i − p|) Ft(θ_i) E(x_i) / pdf(x_i) / N,
// E the direct light of the point, directional and area lights at the probe hit
// x_i (with shadow rays where they cast them). Returns the rays traced.
uint64_t add_subsurface(const ShadeFrame& frame, float* const* a, const uint32_t* const* ids, int n);

}  // namespace shadelab
