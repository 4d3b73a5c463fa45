// soa.hpp — the structure-of-arrays blocks the shade stage works in: one
// float array per slot (position, normal, material terms, outputs ...) for
// a row's span or a batch of points, and per-thread scratch that holds them.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "trace/bvh.hpp"

namespace shadelab {

// Slots of a SoA block: the ShadePoints arrays (those after NS only for
// the extended kernel), the kernel's outputs, the barycentrics, the whole
// row (background included) before encoding, and what shadow and
// secondary rays need: geometric normal, light sample
// positions and weights, where the point is seen from; and a texture map's
// passes over a run (shade/texture_passes.hpp): its coordinates (s, t), level
// of detail, anisotropic probe count and axis, and the filtered texels.
enum SoaSlot { PX, PY, PZ, NX, NY, NZ, KAR, KAG, KAB, KDR, KDG, KDB, KSR, KSG, KSB, NS,
               TX, TY, TZ, ALT, ALB, KTR, KTG, KTB, KER, KEG, KEB, KEBOTH,
               OR, OG, OB, B1, B2, ROW_R, ROW_G, ROW_B,
               GX, GY, GZ, LPX, LPY, LPZ, LW, EX, EY, EZ,
               TEX_S, TEX_T, TEX_LOD, TEX_PROBES, TEX_AXS, TEX_AXT, TEX_R, TEX_G, TEX_B, SLOTS };
// The lighting of a block reuses the texture passes' scratch (free once the
// block's inputs are made, texture_inputs.cpp) for the unit view vectors its
// area-light samples share (direct_light.cpp).
enum LightingScratch { VIEW_X = TEX_R, VIEW_Y = TEX_G, VIEW_Z = TEX_B };
// Per-point integer slots: the seed of its sample sequence, its triangle
// (no_triangle: none), its material, and scratch for the seed of one light.
enum IdSlot { SEED, TRI, MAT, LIGHT_SEED, ID_SLOTS };

// A ray waiting to be traced (mirror, glass, dissolve), with the share of
// its pixel's radiance it carries.
struct PendingRay {
    glm::vec3 origin, dir, weight;
    uint32_t pixel, ignore, seed;
};

// A surface a secondary ray found (or a primary point that sends rays on).
struct RaySurface {
    glm::vec3 p, n, g;  // position, shading normal, geometric (front) normal
    glm::vec3 dir;      // the unit direction the surface is seen along
    uint32_t triangle, material, pixel, seed;
    glm::vec3 weight;   // the share of the pixel's radiance it stands for
};

// The first `need` elements of a worker's scratch vector. Scratch only
// grows, so after the first block nothing is allocated.
template <class T>
T* grown(std::vector<T>& v, size_t need) {
    if (v.size() < need) v.resize(need);
    return v.data();
}

// Point k of the three consecutive slots slot, slot + 1, slot + 2 of a
// block's SoA arrays (a position, normal or direction) as one vector.
inline glm::vec3 load3(float* const* a, int slot, int k) { return {a[slot][k], a[slot + 1][k], a[slot + 2][k]}; }

// Per-thread scratch for the shading of one row (or one lighting batch).
struct RowScratch {
    size_t stride = 0;       // floats per slot: the longest row (or lighting batch)
    std::vector<float> soa;  // every SoaSlot array, one block
    std::vector<uint32_t> ids;  // every IdSlot array
    float* arr(int k) { return soa.data() + static_cast<size_t>(k) * stride; }
    uint32_t* id(int k) { return ids.data() + static_cast<size_t>(k) * stride; }
    // secondary rays: the hits of one depth are shaded as a SoA block too
    std::vector<float> hit_soa;
    std::vector<uint32_t> hit_ids;
    std::vector<PendingRay> rays, next_rays;
    std::vector<RaySurface> surfaces;  // the hits of one chunk of rays
    std::vector<float> spawn;          // their next rays as arrays (secondary.cpp, spawn_rays)
    std::vector<int> senders;          // which of them send rays on (spawn_rays)
    std::vector<uint32_t> spawn_seeds; // the seeds of their next rays (spawn_rays)
    // batched BVH queries (direct_light.cpp, secondary.cpp): one block's
    // rays, their answers and the slot each belongs to; they only grow
    std::vector<Ray> query_rays;
    std::vector<RayHit> query_hits;
    std::vector<uint8_t> query_blocked;
    std::vector<int> query_point;
    // shadow rays to one point light as arrays (direct_light.cpp,
    // occluded_to_point): origins x, y, z (3 arrays of stride length) and ignore
    std::vector<float> query_origins;
    std::vector<uint32_t> query_ignore;
    // the block's shadow-ray origins (x, y, z arrays), once per block (direct_light.cpp)
    std::vector<float> ray_origins;
    // the visibility (0 or 1) of each shadowed light at the block's points,
    // one array per light, traced before the lights are added (direct_light.cpp)
    std::vector<float> shadow_vis;
    // The Phong paths' per-span constants (Ka, Kd, Ks rgb and Ns; on the
    // traced path also the extended terms, the eye and a zero tangent), one
    // array after another, uniform_length floats each, for a span of one
    // material (shade_rows.cpp, uniform_slots): filled once, read by every
    // span of that material, instead of up to 25 stores a pixel.
    // uniform_values (uniform_count of them) is what they hold (compared bit
    // for bit: scratch outlives a frame, and a later frame may number its
    // materials differently).
    std::vector<float> uniform;
    size_t uniform_length = 0;
    int uniform_count = 0;
    float uniform_values[25] = {};
};

}  // namespace shadelab
