// bvh.hpp — the ray-tracing acceleration structure: a bounding volume
// hierarchy over a mesh's triangles (built binary, traversed 8-wide),
// watertight ray/triangle intersection, single and batched ray queries, and
// self-intersection-free secondary ray origins. Shared by mirrors/glass
// (reflected and refracted rays) and shadows (occlusion rays).
#pragma once
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/mesh.hpp"

namespace shadelab {

// A ray origin + t * dir for 0 < t < tmax. dir need not be unit length; t is
// in units of dir. `ignore` names one mesh triangle the ray never hits (the
// one it leaves), or no_triangle. A ray whose origin or dir is not finite,
// or whose dir is zero, hits nothing.
struct Ray {
    glm::vec3 origin{0.0f};
    glm::vec3 dir{0.0f, 0.0f, 1.0f};
    float tmax = INFINITY;
    uint32_t ignore = no_triangle;
};

// The hit point is origin + t * dir = b0 * v0 + b1 * v1 + b2 * v2 with
// b0 = 1 - b1 - b2, (v0, v1, v2) the triangle's vertices in mesh order.
// `triangle` indexes the mesh's triangle list.
struct RayHit {
    float t = INFINITY;
    uint32_t triangle = no_triangle;
    float b1 = 0.0f, b2 = 0.0f;
};

// One node, 32 bytes (two per cache line). Children are adjacent:
// an interior node's are nodes[first] and nodes[first + 1], split on `axis`
// (the left child holds the lower centroids). A leaf (count > 0) holds the
// triangles first .. first + count - 1 of Bvh::triangles.
struct BvhNode {
    glm::vec3 lo;      // bounds min
    uint32_t first;    // interior: left child; leaf: first triangle
    glm::vec3 hi;      // bounds max
    uint16_t count;    // triangles in a leaf; 0 for an interior node
    uint16_t axis;     // interior: split axis 0..2 (traversal visits the near child first)
};
static_assert(sizeof(BvhNode) == 32, "BvhNode is two per 64-byte cache line");

// A triangle's vertices, copied in BVH order so that traversal reads them
// contiguously instead of chasing mesh indices.
struct BvhTriangle {
    glm::vec3 v0, v1, v2;
};

// The leaves are at most this large; the tree is at most bvh_max_depth deep,
// so traversal's fixed stack never overflows.
inline constexpr int bvh_max_leaf = 4;
inline constexpr int bvh_max_depth = 64;

// The tree the queries traverse: the binary SAH tree collapsed to up to
// bvh_width children per node (bvh_wide.cpp), each node holding its
// children's boxes as 8-lane arrays so one ray tests all eight boxes in one
// AVX2 pass, and each leaf one packet of up to 4 triangles in the same
// layout, tested at once (bvh_traverse.cpp). 256 bytes: four cache lines.
inline constexpr int bvh_width = 8;
struct alignas(64) BvhWideNode {
    float bounds[2][3][bvh_width];  // [0 lo, 1 hi][axis][child]; an empty slot is lo = +inf, hi = -inf (never hit)
    uint32_t child[bvh_width];      // a wide node index, or bvh_leaf_bit | packet index
    uint32_t count;                 // slots in use, 1..bvh_width: 0 .. count - 1; the rest are empty
    uint32_t unused[7];
};
static_assert(sizeof(BvhWideNode) == 256, "BvhWideNode is four cache lines");
inline constexpr uint32_t bvh_leaf_bit = 0x80000000u;

// One leaf's triangles, lane by lane. A leaf of fewer than 4 triangles repeats
// its last one in the spare lanes (the same triangle twice changes no answer).
struct alignas(32) BvhPacket {
    float v[3][3][4];  // [vertex][axis][lane]
    uint32_t id[4];    // mesh triangle index
};
static_assert(sizeof(BvhPacket) == 160);

struct Bvh {
    std::vector<BvhNode> nodes;              // nodes[0] is the root; empty when nothing can be hit
    std::vector<BvhTriangle> triangles;      // in leaf order
    std::vector<uint32_t> triangle_ids;      // mesh triangle index of triangles[i]
    std::vector<BvhWideNode> wide;           // wide[0] is the root; empty exactly when nodes is
    std::vector<BvhPacket> packets;          // one per leaf of `nodes`
    // unit_face_normal of every mesh triangle, by mesh index (a zero vector
    // for an index out of range), made once with the tree: a hit's shading
    // reads its geometric normal here instead of recomputing it in double
    // per hit. Exactly the bits unit_face_normal returns.
    std::vector<glm::vec3> face_normals;
    double build_ms = 0.0;                   // wall time of build_bvh (not part of the tree)

    size_t node_count() const { return nodes.size(); }
    size_t triangle_count() const { return triangles.size(); }
    bool empty() const { return nodes.empty(); }
};

// SAH binned build (16 bins per axis over the centroid bounds, leaves of at
// most bvh_max_leaf triangles). Deterministic: the same input gives the same
// tree bit for bit. Left out of the tree (they can never be hit): triangles
// with an index out of range, with a NaN or infinite vertex, or of zero
// area (the double-precision cross product of two edges is exactly zero).
Bvh build_bvh(const std::vector<glm::vec3>& positions, const std::vector<glm::uvec3>& triangles);

// The unit geometric normal of mesh triangle `triangle` (bvh.face_normals),
// which must be in range.
inline const glm::vec3& face_normal(const Bvh& bvh, uint32_t triangle) { return bvh.face_normals[triangle]; }

// The nearest hit with 0 < t < ray.tmax. Equal t is broken by the lower mesh
// triangle index, so the answer never depends on the traversal order (and
// equals a brute-force loop over intersect_triangle).
bool intersect_closest(const Bvh& bvh, const Ray& ray, RayHit& hit);

// Whether any triangle is hit with 0 < t < ray.tmax (shadow rays); stops at
// the first one found.
bool occluded(const Bvh& bvh, const Ray& ray);

// Batched queries: hits[i] (blocked[i]) is exactly what the single query
// gives for rays[i], bit for bit; a miss leaves hits[i] = RayHit{} (t = inf,
// triangle = no_triangle). The spans must be of equal size (only the shorter
// length is used otherwise). Faster than a loop of single queries on coherent
// rays: occluded tries the leaf that blocked the previous ray first (shadow
// rays of neighbouring points are usually blocked by the same triangles).
void intersect_closest(const Bvh& bvh, std::span<const Ray> rays, std::span<RayHit> hits);
void occluded(const Bvh& bvh, std::span<const Ray> rays, std::span<uint8_t> blocked);

// Batched occlusion of rays that share their end point (shadow rays to a
// point light), the origins as arrays (bvh_point.cpp): ray i is
// Ray{origin, light - origin, tmax, ignore[i]} with origin = (ox[i], oy[i],
// oz[i]), and blocked[i] is exactly occluded(bvh, ray i), bit for bit, for
// i < n (n <= 0: nothing). No Ray is stored: the query makes each ray from
// the arrays where it needs it.
void occluded_to_point(const Bvh& bvh, const float* ox, const float* oy, const float* oz, glm::vec3 light, float tmax,
                       const uint32_t* ignore, int n, uint8_t* blocked);

// The watertight ray/triangle test (Woop, Benthin & Wald 2013), both faces.
// On a hit sets t (0 < t < ray.tmax) and the barycentrics b1, b2 of b and c;
// otherwise leaves them alone. A ray through an edge or vertex shared by two
// triangles hits at least one of them; zero-area triangles never hit.
// ray.ignore is not looked at (it names a mesh triangle, this has none).
bool intersect_triangle(const Ray& ray, glm::vec3 a, glm::vec3 b, glm::vec3 c, float& t, float& b1,
                        float& b2);

// A new ray origin for a ray leaving the surface at p (a hit point, best
// computed from barycentrics) to the side geometric_normal points to
// (Wächter & Binder 2019, Ray Tracing Gems ch. 6): p moved 256 * n integer
// ULPs per coordinate, or by 2^-16 * n absolutely where |p| < 2^-5 (the ULPs
// there are too fine for the rounding error of the hit point). The normal
// need not be unit length; a zero or non-finite normal returns p unchanged.
// Note the absolute offset: geometry finer than ~1e-4 near the origin is
// stepped over (the constants assume a scene of size ~1 or larger there).
glm::vec3 offset_ray_origin(glm::vec3 p, glm::vec3 geometric_normal);

// offset_ray_origin(p, g) and offset_ray_origin(p, -g), the same bits, with
// one normalisation (a surface that sends rays to both sides: glass).
void offset_ray_origin_pair(glm::vec3 p, glm::vec3 geometric_normal, glm::vec3& with_normal,
                            glm::vec3& against_normal);

// offset_ray_origin for n points at once, as arrays (the same bits, one
// inlined formula, ray_offset.hpp): (ox, oy, oz)[k] = offset_ray_origin(p[k],
// g[k]). The output arrays must not overlap the inputs.
void offset_ray_origins(int n, const float* px, const float* py, const float* pz, const float* gx, const float* gy,
                        const float* gz, float* ox, float* oy, float* oz);

}  // namespace shadelab
