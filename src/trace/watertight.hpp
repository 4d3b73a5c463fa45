// watertight.hpp — the scalar watertight ray/triangle test (Woop, Benthin &
// Wald 2013) and its per-ray shear, shared by the build's intersect_triangle
// (bvh.cpp) and the traversal (bvh_traverse.cpp), whose 4-lane version must
// compute exactly the same bits. Internal to src/trace.
//
// Floating-point contraction: see the note at the top of bvh.cpp. Every
// rounding here is either an explicit std::fma or a product of two floats in
// double (exact), so the value does not depend on how g++ inlines or fuses.
#pragma once
#include <cmath>

#include "trace/bvh.hpp"
#include "base/basics.hpp"
#include "shadelab/vector_math.hpp"

namespace shadelab::watertight {

// ---------------------------------------------------------------------------
// Watertight ray/triangle intersection (Woop, Benthin & Wald, "Watertight
// Ray/Triangle Intersection", JCGT 2(1), 2013).
//
// The ray is turned into the +z axis of a sheared space: translate by the
// origin, permute axes so z is the largest |dir| component, shear x and y so
// dir becomes (0, 0, 1). Then the hit test is 2-D: is (0, 0) inside the
// projected triangle? That is decided by the signs of three 2-D edge
// functions, each a function of one edge's two sheared vertices only. A
// vertex's sheared position is computed by the same operations whichever
// triangle it belongs to, so two triangles sharing an edge evaluate that edge
// on bit-identical inputs and get exactly opposite values: the ray is on one
// side of the edge or exactly on it for both, and never slips between them.

// Per-ray constants of the sheared space.
struct RayShear {
    glm::vec3 org;
    int kx, ky, kz;  // permuted axes; kz = largest |dir| component
    float sx, sy;    // shear: x' = x - sx z, y' = y - sy z
    double sz;       // z' = z / dir_kz, so that z' of the hit is t
};


// Whether the ray can hit anything at all: finite origin and direction, a
// nonzero direction, tmax > 0. The one rule make_shear applies; a batched
// query checks it up front and shears a ray only when it reaches a leaf.
inline bool can_hit(const Ray& ray) {
    if (!all_finite(ray.origin) || !all_finite(ray.dir) || !(ray.tmax > 0.0f)) return false;
    const glm::vec3 ad = glm::abs(ray.dir);
    return std::max(ad.x, std::max(ad.y, ad.z)) > 0.0f;
}

// False for a ray that can hit nothing (can_hit): non-finite origin or dir,
// zero dir, NaN or non-positive tmax.
inline bool make_shear(const Ray& ray, RayShear& s) {
    if (!can_hit(ray)) return false;
    const glm::vec3 d = ray.dir;
    const glm::vec3 ad = glm::abs(d);
    // Largest component; ties go to the lower axis (any fixed rule would do):
    // x if it is >= y and z, else y if it is > x and >= z, else z. Written
    // without branches (a random ray's largest axis is a coin toss, and the
    // branches were mispredicted about once per ray).
    const int x_wins = (ad.x >= ad.y) & (ad.x >= ad.z);
    const int y_wins = (ad.x < ad.y) & (ad.y >= ad.z);
    s.kz = 2 - 2 * x_wins - y_wins;
    // Swapping x and y where dir_kz < 0 keeps the winding of the projected
    // triangle (the paper does it for back-face culling; here it only keeps
    // det > 0 for the front face, which nothing relies on).
    const int flip = d[s.kz] < 0.0f;
    const int next = s.kz == 2 ? 0 : s.kz + 1, after = next == 2 ? 0 : next + 1;
    s.kx = flip ? after : next;
    s.ky = flip ? next : after;
    s.org = ray.origin;
    s.sx = d[s.kx] / d[s.kz];  // |sx|, |sy| <= 1: kz is the largest component
    s.sy = d[s.ky] / d[s.kz];
    // In double: 1/dir_kz overflows float for a subnormal dir_kz.
    s.sz = 1.0 / static_cast<double>(d[s.kz]);
    return true;
}

// The 2-D sheared position of a vertex p. Translation is one float
// subtraction, the shear one explicit fma: the same bits for p in every
// triangle, whatever the compiler inlines or contracts.
struct Sheared {
    float x, y, z;  // z: the unsheared, translated kz coordinate
};
inline Sheared shear(const RayShear& s, const glm::vec3& p) {
    const glm::vec3 q = p - s.org;
    const float z = q[s.kz];
    return {std::fma(-s.sx, z, q[s.kx]), std::fma(-s.sy, z, q[s.ky]), z};
}

// The 2-D edge function of the directed edge p -> q at the origin:
// q.x p.y - q.y p.x (twice the signed area of (0, p, q), negated).
// Computed in double: a product of two floats has at most 48 significant
// bits, so both products are exact and the difference is rounded once.
// Hence (1) its sign is the exact sign (rounding to nearest preserves sign,
// and the products cannot underflow in double, so it is 0 only when the exact
// value is) and (2) the reversed edge q -> p gives exactly the negated value
// (x - y rounds to -(y - x)). (2) is what makes shared edges watertight.
// The paper computes this in float and redoes it in double when a float
// value is exactly 0, because a float value may round to 0 while the exact
// one is not; in float, without contraction, the sign is otherwise right
// (rounding is monotonic, so fl(ab) >= fl(cd) when ab >= cd). Under g++'s
// contraction the float sign can be wrong, so this always takes the
// paper's double path; on x86-64 scalar double costs the same as float.
inline double edge_function(const Sheared& p, const Sheared& q) {
    return static_cast<double>(q.x) * p.y - static_cast<double>(q.y) * p.x;
}

// Watertight test: Woop, Benthin & Wald 2013 (JCGT 2(1)); the core, ray's shear precomputed.
// tmax is exclusive.
inline bool hit_sheared(const RayShear& s, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, float tmax,
                        float& t, float& b1, float& b2) {
    const Sheared A = shear(s, a), B = shear(s, b), C = shear(s, c);
    // U weighs a (edge b->c), V weighs b (edge c->a), W weighs c (edge a->b).
    const double U = edge_function(B, C);
    const double V = edge_function(C, A);
    const double W = edge_function(A, B);
    // Inside when all three share a sign, either sign (both faces). A value
    // of exactly 0 counts as inside for both signs (closed triangles): the
    // tie rule for a ray exactly on a shared edge or vertex is "every
    // triangle touching it is hit", so none is missed, and intersect_closest
    // then picks one by (t, lower triangle index).
    if ((U < 0.0 || V < 0.0 || W < 0.0) && (U > 0.0 || V > 0.0 || W > 0.0)) return false;
    // Same-sign terms: no cancellation, |det| >= max(|U|, |V|, |W|).
    const double det = U + V + W;
    // det == 0: all three are 0, the projection is degenerate (the ray lies
    // in the triangle's plane, or the triangle has no area). NaN (a vertex or
    // origin so far out that q overflowed) fails the test as well.
    if (!(std::abs(det) > 0.0)) return false;
    // Barycentric interpolation of the sheared z gives the hit's t, scaled
    // by det: T = U z'_a + V z'_b + W z'_c. Explicit fmas: one defined
    // rounding in every context, so the BVH and a brute-force loop agree.
    const double za = s.sz * A.z, zb = s.sz * B.z, zc = s.sz * C.z;
    const double T = std::fma(U, za, std::fma(V, zb, W * zc));
    const double inv_det = 1.0 / det;
    // t in float decides the range test: a t below the smallest float is 0
    // (no hit, as at the origin) and one beyond the largest is infinite.
    const float tt = static_cast<float>(T * inv_det);
    if (!(tt > 0.0f && tt < tmax)) return false;
    t = tt;
    b1 = static_cast<float>(V * inv_det);
    b2 = static_cast<float>(W * inv_det);
    return true;
}

}  // namespace shadelab::watertight
