// texture_inputs.cpp — texture maps into the shading inputs (texture_inputs.hpp).
#include "shade/texture_inputs.hpp"

#include "raster/screen_gradients.hpp"
#include "scene/tangent_frame.hpp"
#include "scene/texture_filter.hpp"
#include "shade/normal_map.hpp"
#include "shade/texture_passes.hpp"

namespace shadelab {

namespace {

RunFootprint run_uvs(const Mesh& mesh, glm::uvec3 tri) {
    RunFootprint r;
    if (!mesh.texcoords.empty()) {
        r.uv0 = mesh.texcoords[tri.x];
        r.e1 = mesh.texcoords[tri.y] - r.uv0;
        r.e2 = mesh.texcoords[tri.z] - r.uv0;
    }
    return r;
}

// Triangle t's texture coordinates (through the mesh's triangles) and the
// screen derivatives of its corners (through those indexing the clip records).
RunFootprint run_footprint(const ShadeFrame& job, uint32_t t) {
    RunFootprint r = run_uvs(job.mesh, job.mesh.triangles[t]);
    const auto& clip = job.vertices.clip;
    const glm::uvec3 c = corner_triangles(job.vertices, job.mesh.triangles)[t];
    r.g = screen_gradients(clip[c.x], clip[c.y], clip[c.z], job.W, job.H);
    return r;
}

inline glm::vec4 texel(const ShadeFrame& job, const TextureMap& map, const UvFootprint& f) {
    return sample_texture(*job.mesh.textures[map.texture], map, f, job.settings.filter, job.settings.anisotropy);
}

inline void scale3(float* const* a, int r, int g, int b, int k, glm::vec3 by) {
    a[r][k] *= by.r, a[g][k] *= by.g, a[b][k] *= by.b;
}

// x[k] *= by[k] over a run: the vectorised half of applying a map (the
// arrays as __restrict parameters, see shade_rows.cpp).
inline void multiply_run(float* __restrict x, const float* __restrict by, int k0, int k1) {
    for (int k = k0; k < k1; ++k) x[k] *= by[k];
}

// Slots first, first + 1, first + 2 (an RGB triple) times the fetched texels.
inline void scale_run(float* const* a, int first, int k0, int k1) {
    multiply_run(a[first], a[TEX_R], k0, k1);
    multiply_run(a[first + 1], a[TEX_G], k0, k1);
    multiply_run(a[first + 2], a[TEX_B], k0, k1);
}

inline void add_specular(float* __restrict r, float* __restrict g, float* __restrict b, const float* __restrict sr,
                         const float* __restrict sg, const float* __restrict sb, int k0, int k1) {
    for (int k = k0; k < k1; ++k) r[k] += sr[k], g[k] += sg[k], b[k] += sb[k];
}

// The normal at pixel k bent by the material's normal map (tangent space,
// interpolated vertex frames) or bump map (Blinn's perturbation with the
// triangle's dP/du, dP/dv).
void bend_normal(const ShadeFrame& job, const Material& m, glm::uvec3 tri, const UvDerivatives& duv,
                 const UvFootprint& f, float b1, float b2, float* const* a, int k) {
    const glm::vec3 n(a[NX][k], a[NY][k], a[NZ][k]);
    glm::vec3 bent = n;
    if (m.norm.present() && !job.mesh.tangent_frames.empty()) {
        const auto& tf = job.mesh.tangent_frames;
        const glm::vec4 frame = (1.0f - b1 - b2) * tf[tri.x] + b1 * tf[tri.y] + b2 * tf[tri.z];
        bent = normal_from_map(n, frame, glm::vec3(texel(job, m.norm, f)));
    }
    if (m.bump.present() && duv.usable) {
        const Texture& height = *job.mesh.textures[m.bump.texture];
        bent = normal_from_bump(bent, glm::vec3(duv.dpdu), glm::vec3(duv.dpdv), height_gradient(height, m.bump, f.uv));
    }
    a[NX][k] = bent.x, a[NY][k] = bent.y, a[NZ][k] = bent.z;
}

}  // namespace

namespace {

// The UV derivatives of triangle t when a bump or normal map needs them.
UvDerivatives bend_frame(const Mesh& mesh, const Material& m, glm::uvec3 tri) {
    if (!(m.norm.present() || m.bump.present()) || mesh.texcoords.empty()) return {};
    return uv_derivatives(glm::dvec3(mesh.positions[tri.x]), glm::dvec3(mesh.positions[tri.y]),
                          glm::dvec3(mesh.positions[tri.z]), glm::dvec2(mesh.texcoords[tri.x]),
                          glm::dvec2(mesh.texcoords[tri.y]), glm::dvec2(mesh.texcoords[tri.z]));
}

// The normals of a run bent by the normal map (its texels already in
// TEX_R..TEX_B when `mapped`) and then the bump map, pixel by pixel (they
// are rare and their arithmetic does not vectorise).
void bend_run(const ShadeFrame& job, const Material& m, glm::uvec3 tri, const RunFootprint& r, bool mapped, int k0,
              int k1, float* const* a) {
    const UvDerivatives duv = bend_frame(job.mesh, m, tri);
    const bool bumped = m.bump.present() && duv.usable;
    const auto& tf = job.mesh.tangent_frames;
    for (int k = k0; k < k1; ++k) {
        const float b1 = a[B1][k], b2 = a[B2][k];
        const glm::vec3 n(a[NX][k], a[NY][k], a[NZ][k]);
        glm::vec3 bent = n;
        if (mapped) {
            const glm::vec4 frame = (1.0f - b1 - b2) * tf[tri.x] + b1 * tf[tri.y] + b2 * tf[tri.z];
            bent = normal_from_map(n, frame, glm::vec3(a[TEX_R][k], a[TEX_G][k], a[TEX_B][k]));
        }
        if (bumped) {
            const Texture& height = *job.mesh.textures[m.bump.texture];
            const glm::vec2 uv = r.uv0 + b1 * r.e1 + b2 * r.e2;
            bent = normal_from_bump(bent, glm::vec3(duv.dpdu), glm::vec3(duv.dpdv), height_gradient(height, m.bump, uv));
        }
        a[NX][k] = bent.x, a[NY][k] = bent.y, a[NZ][k] = bent.z;
    }
}

// Every map of material m at point k (footprint f, barycentrics b1, b2).
void texture_point(const ShadeFrame& job, const Material& m, glm::uvec3 tri, const UvDerivatives& duv,
                   const UvFootprint& f, float b1, float b2, float* const* a, int k, bool extended) {
    // Without a map_Ka the ambient is modulated by map_Kd too, as
    // GL_MODULATE does in the Gouraud and flat modes.
    const glm::vec3 kd = m.map_kd.present() ? glm::vec3(texel(job, m.map_kd, f)) : glm::vec3(1.0f);
    scale3(a, KDR, KDG, KDB, k, kd);
    scale3(a, KAR, KAG, KAB, k, m.map_ka.present() ? glm::vec3(texel(job, m.map_ka, f)) : kd);
    if (m.map_ks.present()) scale3(a, KSR, KSG, KSB, k, glm::vec3(texel(job, m.map_ks, f)));
    if (m.map_ns.present()) a[NS][k] *= texel(job, m.map_ns, f).r;
    if (extended && m.map_ke.present()) scale3(a, KER, KEG, KEB, k, glm::vec3(texel(job, m.map_ke, f)));
    if (m.norm.present() || m.bump.present()) bend_normal(job, m, tri, duv, f, b1, b2, a, k);
}

}  // namespace

void texture_phong_run(const ShadeFrame& job, uint32_t t, int k0, int k1, size_t first, float* const* a,
                       bool extended) {
    const Mesh& mesh = job.mesh;
    const Material& m = mesh.materials[mesh.material_of[t]];
    if (!m.textured()) return;
    const glm::uvec3 tri = mesh.triangles[t];
    const RunFootprint r = run_footprint(job, t);
    const float* q = job.vis.q.data() + first;
    // One check per map per run; each present map is two passes over the run
    // (texture_passes.hpp) and a vectorised multiply.
    const auto read = [&](const TextureMap& map) {
        texel_run(*mesh.textures[map.texture], map, r, job.settings.filter, job.settings.anisotropy, k0, k1, q, a);
    };
    if (m.map_kd.present()) {
        read(m.map_kd);
        scale_run(a, KDR, k0, k1);
        // Without a map_Ka the ambient is modulated by map_Kd too, as
        // GL_MODULATE does in the Gouraud and flat modes.
        if (!m.map_ka.present()) scale_run(a, KAR, k0, k1);
    }
    if (m.map_ka.present()) read(m.map_ka), scale_run(a, KAR, k0, k1);
    if (m.map_ks.present()) read(m.map_ks), scale_run(a, KSR, k0, k1);
    if (m.map_ns.present()) read(m.map_ns), multiply_run(a[NS], a[TEX_R], k0, k1);
    if (extended && m.map_ke.present()) read(m.map_ke), scale_run(a, KER, k0, k1);
    if (!(m.norm.present() || m.bump.present())) return;
    const bool mapped = m.norm.present() && !mesh.tangent_frames.empty();
    if (mapped) read(m.norm);
    bend_run(job, m, tri, r, mapped, k0, k1, a);
}

void texture_hit(const ShadeFrame& job, uint32_t t, float b1, float b2, float* const* a, int k) {
    const Mesh& mesh = job.mesh;
    const Material& m = mesh.materials[mesh.material_of[t]];
    if (!m.textured()) return;
    const glm::uvec3 tri = mesh.triangles[t];
    const RunFootprint r = run_uvs(mesh, tri);
    const UvFootprint f{r.uv0 + b1 * r.e1 + b2 * r.e2, glm::vec2(0.0f), glm::vec2(0.0f)};
    texture_point(job, m, tri, bend_frame(mesh, m, tri), f, b1, b2, a, k, job.opt.extended);
}

void modulate_run(const ShadeFrame& job, uint32_t t, int k0, int k1, size_t first, float* const* a) {
    const Mesh& mesh = job.mesh;
    const Material& m = mesh.materials[mesh.material_of[t]];
    if (m.map_kd.present()) {
        const RunFootprint r = run_footprint(job, t);
        texel_run(*mesh.textures[m.map_kd.texture], m.map_kd, r, job.settings.filter, job.settings.anisotropy, k0,
                  k1, job.vis.q.data() + first, a);
        scale_run(a, OR, k0, k1);
    }
    add_specular(a[OR], a[OG], a[OB], a[KSR], a[KSG], a[KSB], k0, k1);
}

}  // namespace shadelab
