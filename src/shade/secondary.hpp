// secondary.hpp — mirror, glass and dissolve rays from a primary span.
#pragma once
#include <cstdint>

#include "shade/shade_rows.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// Traces the rays the n points of a primary span send on (depth by depth,
// up to frame.opt.max_depth) and adds what they bring to the span's radiance.
void trace_secondary(const ShadeFrame& frame, RowScratch& sc, float* const* a, const uint32_t* const* ids, int n,
                     int worker);

// The directions and Fresnel weights of a block of m surfaces' rays, as
// arrays of m floats, one per slot (secondary.cpp builds each depth's rays
// this way; g++ vectorises the loop). In: the unit direction d a surface is
// seen along, its shading normal n, its geometric normal g (either side) and
// its material's index of refraction. Out: g and n turned to face d (gf,
// and -gf), cos θi, the reflected direction r about the faced normal, a flag
// (1) where r points behind the face and must be redone about gf
// (reflect_dir, one by one: rare), and for glass in air the refracted
// direction t, a flag (1) where it refracts (not totally reflected, and
// through the face) and the reflected fraction by the Fresnel model.
// Bit for bit the scalar formulas of optics.hpp (test).
enum BendSlot { BEND_DX, BEND_DY, BEND_DZ, BEND_NX, BEND_NY, BEND_NZ, BEND_GX, BEND_GY, BEND_GZ, BEND_NI,
                BEND_GFX, BEND_GFY, BEND_GFZ, BEND_BACK_X, BEND_BACK_Y, BEND_BACK_Z, BEND_COS,
                BEND_RX, BEND_RY, BEND_RZ, BEND_REDO, BEND_TX, BEND_TY, BEND_TZ, BEND_REFRACTS, BEND_F,
                BEND_DUX, BEND_DUY, BEND_DUZ, BEND_NUX, BEND_NUY, BEND_NUZ, BEND_UNITS_OK,
                BEND_PRESENT, BEND_SI, BEND_ST, BEND_ETA, BEND_SLOTS };  // from BEND_DUX on: scratch
void bend_rays(FresnelModel model, int m, float* const* s);

}  // namespace shadelab
