// shared_positions.cpp — the distinct positions of a mesh (shared_positions.hpp).
#include "raster/shared_positions.hpp"

#include <bit>
#include <cstring>

#include "base/parallel.hpp"

namespace shadelab {

namespace {

struct PositionBits {
    uint32_t x, y, z;
    bool operator==(const PositionBits&) const = default;
};

inline PositionBits bits_of(const glm::vec3& p) {
    PositionBits b;
    std::memcpy(&b, &p, sizeof b);
    return b;
}

// A multiplicative hash of the three words (Knuth's golden-ratio constant
// and two odd companions), its top bits the table index.
inline size_t hash_of(const PositionBits& b, int shift) {
    const uint64_t h = (b.x * 0x9e3779b97f4a7c15ull) ^ (b.y * 0xc2b2ae3d27d4eb4full) ^ (b.z * 0x165667b19e3779f9ull);
    return static_cast<size_t>(h >> shift);
}

}  // namespace

bool may_share_positions(size_t vertices, size_t triangles) {
    return vertices >= min_parallel_items && vertices > triangles;
}

void share_positions(const std::vector<glm::vec3>& positions, size_t triangles, SharedPositions& out) {
    const size_t n = positions.size();
    out.for_positions = positions.data(), out.for_vertices = n, out.for_triangles = triangles;
    out.positions.clear();
    out.position_of.resize(n);
    // Open addressing, linear probing, at most half full; an entry is a
    // distinct position's index + 1 (0: empty).
    const size_t size = std::bit_ceil(2 * n + 2);
    const int shift = 64 - std::countr_zero(size);
    std::vector<uint32_t> table(size, 0);
    for (size_t i = 0; i < n; ++i) {
        const PositionBits key = bits_of(positions[i]);
        size_t at = hash_of(key, shift);
        while (table[at] != 0 && !(bits_of(out.positions[table[at] - 1]) == key)) at = (at + 1) & (size - 1);
        if (table[at] == 0) {
            out.positions.push_back(positions[i]);
            table[at] = static_cast<uint32_t>(out.positions.size());
        }
        out.position_of[i] = table[at] - 1;
    }
    out.shares = 3 * out.positions.size() <= 2 * n;
    if (!out.shares) out.positions.clear(), out.position_of.clear();
}

bool positions_unchanged(const std::vector<glm::vec3>& positions, const SharedPositions& s, size_t b, size_t e) {
    const glm::vec3* now = positions.data();
    const glm::vec3* then = s.positions.data();
    const uint32_t* of = s.position_of.data();
    uint32_t differ = 0;
    for (size_t i = b; i < e; ++i) {
        const glm::vec3 &p = now[i], &q = then[of[i]];
        differ |= (std::bit_cast<uint32_t>(p.x) ^ std::bit_cast<uint32_t>(q.x)) |
                  (std::bit_cast<uint32_t>(p.y) ^ std::bit_cast<uint32_t>(q.y)) |
                  (std::bit_cast<uint32_t>(p.z) ^ std::bit_cast<uint32_t>(q.z));
    }
    return differ == 0;
}

void renumber_triangles(const std::vector<glm::uvec3>& triangles, SharedPositions& s, size_t b, size_t e) {
    const uint32_t* of = s.position_of.data();
    for (size_t t = b; t < e; ++t) s.triangles[t] = {of[triangles[t].x], of[triangles[t].y], of[triangles[t].z]};
}

}  // namespace shadelab
