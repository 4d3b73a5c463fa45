// mesh.cpp — combining meshes and measuring them.
#include "shadelab/mesh.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace shadelab {

void append_mesh(Mesh& dst, const Mesh& src) {
    const size_t base_vertex = dst.positions.size();
    const size_t base_material = dst.materials.size();
    if (base_vertex + src.positions.size() > std::numeric_limits<uint32_t>::max() ||
        base_material + src.materials.size() > std::numeric_limits<uint32_t>::max())
        throw std::length_error("append_mesh: more than 2^32 vertices or materials");

    // Texcoords are per vertex or absent: when only one side has them, the
    // other side's vertices get (0,0) so the arrays stay parallel.
    const bool dst_tex = !dst.texcoords.empty(), src_tex = !src.texcoords.empty();
    if (src_tex && !dst_tex) dst.texcoords.assign(base_vertex, glm::vec2(0.0f));
    dst.positions.insert(dst.positions.end(), src.positions.begin(), src.positions.end());
    dst.normals.insert(dst.normals.end(), src.normals.begin(), src.normals.end());
    if (src_tex)
        dst.texcoords.insert(dst.texcoords.end(), src.texcoords.begin(), src.texcoords.end());
    else if (dst_tex)
        dst.texcoords.resize(dst.positions.size(), glm::vec2(0.0f));

    const auto dv = static_cast<uint32_t>(base_vertex);
    const auto dm = static_cast<uint32_t>(base_material);
    dst.triangles.reserve(dst.triangles.size() + src.triangles.size());
    for (const auto& t : src.triangles) dst.triangles.push_back(t + glm::uvec3(dv));
    dst.material_of.reserve(dst.material_of.size() + src.material_of.size());
    for (uint32_t m : src.material_of) dst.material_of.push_back(m + dm);
    // Texture indices move by the textures already there.
    const int dt = static_cast<int>(dst.textures.size());
    for (Material m : src.materials) {
        for (TextureMap* map : {&m.map_ka, &m.map_kd, &m.map_ks, &m.map_ns, &m.map_d, &m.map_ke, &m.bump, &m.norm})
            if (map->present()) map->texture += dt;
        dst.materials.push_back(std::move(m));
    }
    dst.textures.insert(dst.textures.end(), src.textures.begin(), src.textures.end());
}

Bounds mesh_bounds(const Mesh& mesh) {
    Bounds b;
    for (const auto& p : mesh.positions) {
        const glm::dvec3 d(p);
        b.min = glm::min(b.min, d);
        b.max = glm::max(b.max, d);
    }
    return b;
}

}  // namespace shadelab
