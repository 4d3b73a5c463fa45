// bvh.cpp — SAH-binned BVH build, the watertight ray/triangle test and
// robust secondary-ray origins (the traversal is in bvh_traverse.cpp).
//
// A note on floating-point contraction, which every numeric argument below
// depends on: g++ contracts a*b - c*d into fma(a, b, -(c*d)) in C++ even in
// ISO mode (-ffp-contract=fast is its default and the Makefile keeps it), and
// may do so differently in different inlining contexts. A fused value has a
// different rounding than the plain one, and is not antisymmetric:
// fma(a, b, -(c*d)) != -fma(c, d, -(a*b)). So wherever a result must be the
// same everywhere it is computed (a vertex's sheared position, an edge
// function) it is written either as an explicit std::fma (one rounding,
// defined) or with products that are exact (two floats multiplied in
// double), which contraction cannot change.
#include "trace/bvh.hpp"
#include "trace/bvh_wide.hpp"
#include "trace/ray_offset.hpp"
#include "trace/watertight.hpp"
#include "base/basics.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/vector_math.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <limits>

namespace shadelab {

namespace {

using watertight::RayShear;
using watertight::make_shear;
using watertight::hit_sheared;

// Zero area: the double cross product of two edges is exactly zero (repeated
// vertices, exactly collinear ones). Such a triangle can still pass the
// sheared test, since shearing rounds its collinear vertices apart, so it is
// rejected up front. Not inlined: one compiled copy, so the build and
// intersect_triangle classify every triangle alike.
[[gnu::noinline]] bool zero_area(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
    const glm::dvec3 e1 = glm::dvec3(b) - glm::dvec3(a), e2 = glm::dvec3(c) - glm::dvec3(a);
    const glm::dvec3 n = glm::cross(e1, e2);
    return n.x == 0.0 && n.y == 0.0 && n.z == 0.0;
}

bool hittable(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c) {
    return all_finite(a) && all_finite(b) && all_finite(c) && !zero_area(a, b, c);
}

// ---------------------------------------------------------------------------
// Build.

inline constexpr int bin_count = 16;
// From this depth on, nodes are split at the object median: that halves the
// count per level, so even 2^32 triangles reach leaves before bvh_max_depth.
inline constexpr int median_depth = bvh_max_depth - 33;
// SAH costs relative to one triangle test (Wald 2007 uses similar ratios).
inline constexpr double traversal_cost = 1.0;

struct Box {
    glm::vec3 lo{std::numeric_limits<float>::infinity()};
    glm::vec3 hi{-std::numeric_limits<float>::infinity()};
    void grow(const glm::vec3& p) { lo = glm::min(lo, p); hi = glm::max(hi, p); }
    void grow(const Box& b) { lo = glm::min(lo, b.lo); hi = glm::max(hi, b.hi); }
    // Half the surface area, in double (float overflows for extents ~1e19).
    double half_area() const {
        if (!(lo.x <= hi.x)) return 0.0;
        const glm::dvec3 e = glm::dvec3(hi) - glm::dvec3(lo);
        return e.x * e.y + e.y * e.z + e.z * e.x;
    }
};

struct Prim {
    Box box;
    glm::vec3 centroid;  // of the box; 0.5 lo + 0.5 hi cannot overflow
    uint32_t id;         // mesh triangle index
};

struct Split {
    int axis = -1;      // -1: no SAH split found
    int bin = 0;        // left side: bins 0..bin
    double cost = std::numeric_limits<double>::infinity();
};

// Bin index of a centroid coordinate; double so huge extents stay finite.
inline int bin_of(float c, double lo, double scale) {
    const double k = (static_cast<double>(c) - lo) * scale;
    return std::clamp(static_cast<int>(k), 0, bin_count - 1);
}

// Binned SAH: Wald 2007, "On fast construction of SAH-based bounding volume hierarchies".
// The best binned SAH split of prims over their centroid bounds cb.
Split find_split(const Prim* prims, size_t n, const Box& cb, double parent_area) {
    struct Bin { Box box; uint32_t count = 0; };
    std::array<std::array<Bin, bin_count>, 3> bins{};
    std::array<double, 3> lo{}, scale{};
    for (int a = 0; a < 3; ++a) {
        lo[a] = cb.lo[a];
        const double extent = static_cast<double>(cb.hi[a]) - cb.lo[a];
        // (1 - 2^-20): the top centroid lands in the last bin, not one past it.
        scale[a] = extent > 0.0 ? bin_count * (1.0 - 0x1p-20) / extent : 0.0;
    }
    for (size_t i = 0; i < n; ++i) {
        for (int a = 0; a < 3; ++a) {
            Bin& b = bins[a][bin_of(prims[i].centroid[a], lo[a], scale[a])];
            b.box.grow(prims[i].box);
            ++b.count;
        }
    }
    Split best;
    for (int a = 0; a < 3; ++a) {
        if (scale[a] == 0.0) continue;  // all centroids equal on this axis
        // Sweep from the right to get the right-hand areas, then from the left.
        std::array<double, bin_count> right_area{};
        std::array<uint32_t, bin_count> right_count{};
        Box acc;
        uint32_t count = 0;
        for (int k = bin_count - 1; k > 0; --k) {
            acc.grow(bins[a][k].box);
            count += bins[a][k].count;
            right_area[k] = acc.half_area();
            right_count[k] = count;
        }
        acc = Box{};
        count = 0;
        for (int k = 0; k + 1 < bin_count; ++k) {
            acc.grow(bins[a][k].box);
            count += bins[a][k].count;
            if (count == 0 || right_count[k + 1] == 0) continue;
            // Surface area heuristic (Goldsmith & Salmon 1987, MacDonald &
            // Booth 1990): C = C_trav + (A_L N_L + A_R N_R) / A, with a
            // triangle test costing 1.
            const double cost = traversal_cost + (acc.half_area() * count + right_area[k + 1] * right_count[k + 1]) /
                                                     parent_area;
            if (cost < best.cost) best = {a, k, cost};  // strict: ties keep the lower axis/bin
        }
    }
    return best;
}

// Splits prims [0, n) at the object median along the axis of the largest
// centroid extent; (centroid, id) is a strict total order, so which prims
// go left does not depend on nth_element's internals. Returns the left size.
size_t median_split(Prim* prims, size_t n, const Box& cb) {
    const glm::vec3 e = cb.hi - cb.lo;
    const int axis = e.x >= e.y ? (e.x >= e.z ? 0 : 2) : (e.y >= e.z ? 1 : 2);
    const size_t mid = n / 2;
    std::nth_element(prims, prims + mid, prims + n, [axis](const Prim& p, const Prim& q) {
        return p.centroid[axis] < q.centroid[axis] || (p.centroid[axis] == q.centroid[axis] && p.id < q.id);
    });
    return mid;
}

struct Task {
    uint32_t node;
    size_t begin, end;
    int depth;
};

void make_leaf(Bvh& bvh, BvhNode& node, const std::vector<glm::vec3>& positions,
               const std::vector<glm::uvec3>& triangles, const Prim* prims, size_t n) {
    node.first = static_cast<uint32_t>(bvh.triangles.size());
    node.count = static_cast<uint16_t>(n);
    node.axis = 0;
    for (size_t i = 0; i < n; ++i) {
        const glm::uvec3 t = triangles[prims[i].id];
        bvh.triangles.push_back({positions[t.x], positions[t.y], positions[t.z]});
        bvh.triangle_ids.push_back(prims[i].id);
    }
}

// The triangles that can be hit, with their boxes and centroids.
std::vector<Prim> hittable_prims(const std::vector<glm::vec3>& positions, const std::vector<glm::uvec3>& triangles) {
    std::vector<Prim> prims;
    prims.reserve(triangles.size());
    const size_t nv = positions.size();
    for (size_t i = 0; i < triangles.size() && i < no_triangle; ++i) {
        const glm::uvec3 t = triangles[i];
        if (t.x >= nv || t.y >= nv || t.z >= nv) continue;
        const glm::vec3 &a = positions[t.x], &b = positions[t.y], &c = positions[t.z];
        if (!hittable(a, b, c)) continue;
        Prim p;
        p.box.grow(a), p.box.grow(b), p.box.grow(c);
        p.centroid = 0.5f * p.box.lo + 0.5f * p.box.hi;
        p.id = static_cast<uint32_t>(i);
        prims.push_back(p);
    }
    return prims;
}

// Bvh::face_normals: unit_face_normal of each triangle whose vertex
// indices are in range.
std::vector<glm::vec3> face_normal_table(const std::vector<glm::vec3>& positions,
                                         const std::vector<glm::uvec3>& triangles) {
    std::vector<glm::vec3> normals(triangles.size(), glm::vec3(0.0f));
    const size_t nv = positions.size();
    for (size_t i = 0; i < triangles.size(); ++i) {
        const glm::uvec3 t = triangles[i];
        if (t.x < nv && t.y < nv && t.z < nv) normals[i] = unit_face_normal(positions[t.x], positions[t.y], positions[t.z]);
    }
    return normals;
}

}  // namespace

// ---------------------------------------------------------------------------

Bvh build_bvh(const std::vector<glm::vec3>& positions, const std::vector<glm::uvec3>& triangles) {
    const auto start = std::chrono::steady_clock::now();
    Bvh bvh;
    std::vector<Prim> prims = hittable_prims(positions, triangles);
    if (!prims.empty()) {
        bvh.nodes.reserve(2 * prims.size());
        bvh.triangles.reserve(prims.size());
        bvh.triangle_ids.reserve(prims.size());
        bvh.nodes.push_back({});
        // Depth first, left child before right (a LIFO of pending nodes).
        std::vector<Task> todo{{0, 0, prims.size(), 0}};
        while (!todo.empty()) {
            const Task task = todo.back();
            todo.pop_back();
            Prim* p = prims.data() + task.begin;
            const size_t n = task.end - task.begin;
            Box bounds, cb;
            for (size_t i = 0; i < n; ++i) bounds.grow(p[i].box), cb.grow(p[i].centroid);
            bvh.nodes[task.node].lo = bounds.lo;
            bvh.nodes[task.node].hi = bounds.hi;
            if (n == 1) {
                make_leaf(bvh, bvh.nodes[task.node], positions, triangles, p, n);
                continue;
            }
            size_t left = 0;
            int axis = 0;
            if (task.depth < median_depth) {
                // A leaf of up to bvh_max_leaf triangles is one 4-lane packet test
                // (bvh_traverse.cpp), no dearer than one triangle test, while a
                // split costs at least traversal_cost = 1 more: always a leaf.
                if (n <= bvh_max_leaf) {
                    make_leaf(bvh, bvh.nodes[task.node], positions, triangles, p, n);
                    continue;
                }
                const double area = bounds.half_area();
                const Split s = area > 0.0 ? find_split(p, n, cb, area) : Split{};
                if (s.axis >= 0) {
                    axis = s.axis;
                    const double lo = cb.lo[axis];
                    const double extent = static_cast<double>(cb.hi[axis]) - cb.lo[axis];
                    const double scale = bin_count * (1.0 - 0x1p-20) / extent;
                    left = static_cast<size_t>(std::partition(p, p + n, [&](const Prim& q) {
                                                   return bin_of(q.centroid[axis], lo, scale) <= s.bin;
                                               }) - p);
                }
            } else if (n <= bvh_max_leaf) {
                make_leaf(bvh, bvh.nodes[task.node], positions, triangles, p, n);
                continue;
            }
            if (left == 0 || left == n) {  // no SAH split (coincident centroids) or past median_depth
                left = median_split(p, n, cb);
                const glm::vec3 e = cb.hi - cb.lo;
                axis = e.x >= e.y ? (e.x >= e.z ? 0 : 2) : (e.y >= e.z ? 1 : 2);
            }
            const auto child = static_cast<uint32_t>(bvh.nodes.size());
            bvh.nodes.push_back({});
            bvh.nodes.push_back({});
            BvhNode& node = bvh.nodes[task.node];
            node.first = child;
            node.count = 0;
            node.axis = static_cast<uint16_t>(axis);
            // Right pushed first so the left subtree is built (and laid out) first.
            todo.push_back({child + 1, task.begin + left, task.end, task.depth + 1});
            todo.push_back({child, task.begin, task.begin + left, task.depth + 1});
        }
    }
    build_wide_bvh(bvh);
    bvh.face_normals = face_normal_table(positions, triangles);
    bvh.build_ms = ms_since(start);
    return bvh;
}

bool intersect_triangle(const Ray& ray, glm::vec3 a, glm::vec3 b, glm::vec3 c, float& t, float& b1, float& b2) {
    RayShear s;
    if (!make_shear(ray, s) || !hittable(a, b, c)) return false;
    return hit_sheared(s, a, b, c, ray.tmax, t, b1, b2);
}

// Ray origin offset: Wächter & Binder 2019, Ray Tracing Gems ch. 6
// (the formula: ray_offset.hpp).
glm::vec3 offset_ray_origin(glm::vec3 p, glm::vec3 geometric_normal) { return ray_offset::offset(p, geometric_normal); }

void offset_ray_origin_pair(glm::vec3 p, glm::vec3 geometric_normal, glm::vec3& with_normal,
                            glm::vec3& against_normal) {
    ray_offset::offset_pair(p, geometric_normal, with_normal, against_normal);
}

}  // namespace shadelab
