// bvh_wide.cpp — the binary SAH tree collapsed into 8-wide nodes.
//
// Each wide node takes a binary node's two children and keeps opening the
// interior child of largest surface area (the one a random ray is most
// likely to enter) until it has eight children or only leaves are left
// (Wald, Benthin & Boulos 2008, "Getting rid of packets"; Embree's BVH8 is
// collapsed the same way). So a ray takes about a third of the node visits
// of the binary tree, each one 8-lane box test, and the binary boxes
// themselves are reused unchanged: the wide tree bounds exactly what the
// binary one does. The fewer levels matter most on a tree larger than the
// caches: each level is one dependent fetch that the ray waits for.
#include "trace/bvh_wide.hpp"

#include <array>
#include <limits>

namespace shadelab {

namespace {

double half_area(const BvhNode& n) {
    const glm::dvec3 e = glm::dvec3(n.hi) - glm::dvec3(n.lo);
    return e.x * e.y + e.y * e.z + e.z * e.x;
}

uint32_t add_packet(Bvh& bvh, const BvhNode& leaf) {
    BvhPacket p{};
    for (int lane = 0; lane < 4; ++lane) {
        // Spare lanes repeat the last triangle: same id, same hit.
        const uint32_t i = leaf.first + static_cast<uint32_t>(lane < leaf.count ? lane : leaf.count - 1);
        const BvhTriangle& t = bvh.triangles[i];
        const glm::vec3 v[3] = {t.v0, t.v1, t.v2};
        for (int k = 0; k < 3; ++k)
            for (int a = 0; a < 3; ++a) p.v[k][a][lane] = v[k][a];
        p.id[lane] = bvh.triangle_ids[i];
    }
    bvh.packets.push_back(p);
    return static_cast<uint32_t>(bvh.packets.size() - 1);
}

// The up to bvh_width binary nodes a wide node over binary node b holds.
int gather_children(const Bvh& bvh, uint32_t b, std::array<uint32_t, bvh_width>& kids) {
    const BvhNode& n = bvh.nodes[b];
    if (n.count > 0) {  // only the root can be a leaf here
        kids[0] = b;
        return 1;
    }
    kids[0] = n.first, kids[1] = n.first + 1;
    int count = 2;
    while (count < bvh_width) {
        int open = -1;
        double best = -1.0;
        for (int i = 0; i < count; ++i) {
            const BvhNode& c = bvh.nodes[kids[i]];
            if (c.count == 0 && half_area(c) > best) best = half_area(c), open = i;  // strict: ties keep the first
        }
        if (open < 0) break;
        const uint32_t first = bvh.nodes[kids[open]].first;
        kids[open] = first;
        kids[count++] = first + 1;
    }
    return count;
}

// Appends the wide node over binary node b and, depth first, its subtree.
// Recursion depth is at most the binary depth (< bvh_max_depth).
uint32_t add_wide(Bvh& bvh, uint32_t b) {
    std::array<uint32_t, bvh_width> kids{};
    const int count = gather_children(bvh, b, kids);
    const auto at = static_cast<uint32_t>(bvh.wide.size());
    BvhWideNode node{};
    node.count = static_cast<uint32_t>(count);
    for (int c = 0; c < bvh_width; ++c) {
        for (int a = 0; a < 3; ++a) {
            node.bounds[0][a][c] = std::numeric_limits<float>::infinity();
            node.bounds[1][a][c] = -std::numeric_limits<float>::infinity();
        }
        node.child[c] = bvh_leaf_bit;  // never followed: the empty box is never hit
    }
    bvh.wide.push_back(node);
    for (int c = 0; c < count; ++c) {
        const BvhNode& n = bvh.nodes[kids[c]];
        const uint32_t ref = n.count > 0 ? bvh_leaf_bit | add_packet(bvh, n) : add_wide(bvh, kids[c]);
        BvhWideNode& w = bvh.wide[at];  // after the recursion: the vector may have moved
        for (int a = 0; a < 3; ++a) w.bounds[0][a][c] = n.lo[a], w.bounds[1][a][c] = n.hi[a];
        w.child[c] = ref;
    }
    return at;
}

}  // namespace

void build_wide_bvh(Bvh& bvh) {
    bvh.wide.clear();
    bvh.packets.clear();
    if (bvh.nodes.empty()) return;
    bvh.wide.reserve(bvh.nodes.size() / 4 + 1);
    bvh.packets.reserve(bvh.nodes.size() / 2 + 1);
    add_wide(bvh, 0);
}

}  // namespace shadelab
