// shade_inputs.hpp — filling one point of a SoA block with what the
// kernels read (internal): material terms, the extended kernel's terms,
// the brushing tangent. Shared by the primary spans and the pre-passes
// (shade_rows.cpp) and by the hits of secondary rays (secondary.cpp).
#pragma once
#include "shade/shade_rows.hpp"
#include "shadelab/geometry.hpp"

namespace shadelab {

// Fills the material slots of a SoA block for point k.
inline void put_material(float* const* a, int k, const PackedMaterial& m) {
    a[KAR][k] = m.ka.r, a[KAG][k] = m.ka.g, a[KAB][k] = m.ka.b;
    a[KDR][k] = m.kd.r, a[KDG][k] = m.kd.g, a[KDB][k] = m.kd.b;
    a[KSR][k] = m.ks.r, a[KSG][k] = m.ks.g, a[KSB][k] = m.ks.b;
    a[NS][k] = m.ns;
}

// The integer slots of point k.
inline void put_ids(uint32_t* const* ids, int k, uint32_t material, uint32_t triangle, uint32_t seed) {
    ids[SEED][k] = seed, ids[TRI][k] = triangle, ids[MAT][k] = material;
}

// The extended kernel's material slots, and the integer slots, of point k.
inline void put_extended(float* const* a, uint32_t* const* ids, int k, const PackedMaterial& m, uint32_t material,
                         uint32_t triangle, uint32_t seed) {
    a[ALT][k] = m.alpha_t, a[ALB][k] = m.alpha_b;
    a[KTR][k] = m.kt.r, a[KTG][k] = m.kt.g, a[KTB][k] = m.kt.b;
    a[KER][k] = m.ke.r, a[KEG][k] = m.ke.g, a[KEB][k] = m.ke.b;
    a[KEBOTH][k] = m.ke_both;
    put_ids(ids, k, material, triangle, seed);
}

// put_material's material slots for points [0, n), whose materials are
// material[k], one slot group at a time: each loop keeps its ten slot
// pointers in registers, where one point at a time reloads all 20 (the
// secondary rays' hits, secondary.cpp). The same stores, so the same values
// (test: SecondaryHits.MaterialColumnsArePutMaterialsPointByPoint).
inline void put_base_materials(float* const* a, const uint32_t* material, int n, const PackedMaterial* mats) {
    float *const kar = a[KAR], *const kag = a[KAG], *const kab = a[KAB], *const kdr = a[KDR], *const kdg = a[KDG],
                 *const kdb = a[KDB], *const ksr = a[KSR], *const ksg = a[KSG], *const ksb = a[KSB],
                 *const ns = a[NS];
    for (int k = 0; k < n; ++k) {
        const PackedMaterial& m = mats[material[k]];
        kar[k] = m.ka.r, kag[k] = m.ka.g, kab[k] = m.ka.b;
        kdr[k] = m.kd.r, kdg[k] = m.kd.g, kdb[k] = m.kd.b;
        ksr[k] = m.ks.r, ksg[k] = m.ks.g, ksb[k] = m.ks.b;
        ns[k] = m.ns;
    }
}

// ... and put_extended's material slots, which only the extended kernel reads.
inline void put_extended_materials(float* const* a, const uint32_t* material, int n, const PackedMaterial* mats) {
    float *const alt = a[ALT], *const alb = a[ALB], *const ktr = a[KTR], *const ktg = a[KTG], *const ktb = a[KTB],
                 *const ker = a[KER], *const keg = a[KEG], *const keb = a[KEB], *const keboth = a[KEBOTH];
    for (int k = 0; k < n; ++k) {
        const PackedMaterial& m = mats[material[k]];
        alt[k] = m.alpha_t, alb[k] = m.alpha_b;
        ktr[k] = m.kt.r, ktg[k] = m.kt.g, ktb[k] = m.kt.b;
        ker[k] = m.ke.r, keg[k] = m.ke.g, keb[k] = m.ke.b;
        keboth[k] = m.ke_both;
    }
}

// The brushing direction at a point: the interpolated tangent turned by
// the material's anisor about the normal, made orthogonal to the normal.
inline glm::vec3 brushing_tangent(glm::vec3 t, glm::vec3 n, const PackedMaterial& m) {
    const glm::vec3 turned = m.cos_rot * t + m.sin_rot * glm::cross(n, t);
    const glm::vec3 in_plane = turned - n * glm::dot(n, turned);
    const float len2 = glm::dot(in_plane, in_plane);
    return len2 > tiny_length2 ? in_plane * inverse_length(len2) : fallback_tangent(n);
}

// The brushing tangent at barycentrics (b0, b1, b2) of triangle `tri` with
// shading normal n: the vertex tangents interpolated (or, on a mesh
// without them, the fallback of vertex_tangents), turned by anisor. Zero
// for an isotropic material, which never reads it.
inline glm::vec3 tangent_at(const Mesh& mesh, glm::uvec3 tri, float b0, float b1, float b2, glm::vec3 n,
                            const PackedMaterial& m) {
    if (!(m.alpha_t > 0.0f)) return glm::vec3(0.0f);
    const glm::vec3 raw = mesh.tangents.empty()
                              ? fallback_tangent(n)
                              : b0 * mesh.tangents[tri.x] + b1 * mesh.tangents[tri.y] + b2 * mesh.tangents[tri.z];
    return brushing_tangent(raw, n, m);
}

}  // namespace shadelab
