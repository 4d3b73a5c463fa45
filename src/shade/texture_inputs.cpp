// texture_inputs.cpp — texture maps into the shading inputs (texture_inputs.hpp).
#include "shade/texture_inputs.hpp"

#include "raster/screen_gradients.hpp"
#include "scene/tangent_frame.hpp"
#include "scene/texture_filter.hpp"
#include "shade/normal_map.hpp"

namespace shadelab {

namespace {

// What a run needs to find each pixel's footprint: the corners' texture
// coordinates (as uv0 + b1·e1 + b2·e2) and the triangle's plane gradients.
struct RunFootprint {
    glm::vec2 uv0{0.0f}, e1{0.0f}, e2{0.0f};
    ScreenGradients g;
};

RunFootprint run_uvs(const Mesh& mesh, glm::uvec3 tri) {
    RunFootprint r;
    if (!mesh.texcoords.empty()) {
        r.uv0 = mesh.texcoords[tri.x];
        r.e1 = mesh.texcoords[tri.y] - r.uv0;
        r.e2 = mesh.texcoords[tri.z] - r.uv0;
    }
    return r;
}

RunFootprint run_footprint(const ShadeFrame& job, glm::uvec3 tri) {
    RunFootprint r = run_uvs(job.mesh, tri);
    const auto& clip = job.vertices.clip;
    r.g = screen_gradients(clip[tri.x], clip[tri.y], clip[tri.z], job.W, job.H);
    return r;
}

// The footprint of the pixel with depth key q and barycentrics (b1, b2):
// uv and its exact screen derivatives (chain rule through b1, b2).
inline UvFootprint footprint_at(const RunFootprint& r, float q, float b1, float b2) {
    const BarycentricDerivatives d = barycentric_derivatives(r.g, q, b1, b2);
    return {r.uv0 + b1 * r.e1 + b2 * r.e2, d.b1x * r.e1 + d.b2x * r.e2, d.b1y * r.e1 + d.b2y * r.e2};
}

inline glm::vec4 texel(const ShadeFrame& job, const TextureMap& map, const UvFootprint& f) {
    return sample_texture(*job.mesh.textures[map.texture], map, f, job.settings.filter, job.settings.anisotropy);
}

inline void scale3(float* const* a, int r, int g, int b, int k, glm::vec3 by) {
    a[r][k] *= by.r, a[g][k] *= by.g, a[b][k] *= by.b;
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
    const RunFootprint r = run_footprint(job, tri);
    const UvDerivatives duv = bend_frame(mesh, m, tri);
    const float* q = job.vis.q.data() + first;
    for (int k = k0; k < k1; ++k) {
        const float b1 = a[B1][k], b2 = a[B2][k];
        texture_point(job, m, tri, duv, footprint_at(r, q[k], b1, b2), b1, b2, a, k, extended);
    }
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
        const RunFootprint r = run_footprint(job, mesh.triangles[t]);
        const float* q = job.vis.q.data() + first;
        for (int k = k0; k < k1; ++k) {
            const glm::vec3 c(texel(job, m.map_kd, footprint_at(r, q[k], a[B1][k], a[B2][k])));
            scale3(a, OR, OG, OB, k, c);
        }
    }
    for (int k = k0; k < k1; ++k) a[OR][k] += a[KSR][k], a[OG][k] += a[KSG][k], a[OB][k] += a[KSB][k];
}

}  // namespace shadelab
