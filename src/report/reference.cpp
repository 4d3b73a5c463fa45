// reference.cpp — reference images: exact visibility, the renderer's kernel.
//
// Every reference here is "a camera ray per pixel centre, an exact hit,
// then shade.hpp": the hit points are packed into the same ShadePoints
// structure of arrays the renderer fills, with the same packed materials
// and light arrays (render.cpp), and lit by the kernel the effect plan
// selects. So a difference between a reference and a render is a
// difference of visibility and interpolation, never of the reflection model.
#include "report/reference.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "scene/texture_filter.hpp"
#include "shade/light_arrays.hpp"
#include "shade/material.hpp"
#include "shade/shade.hpp"
#include "scene/area_light.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/render.hpp"
#include "raster/transform.hpp"

namespace shadelab {

namespace {

struct Hit {
    bool hit = false;
    glm::dvec3 p{0.0}, n{0.0};
    uint32_t material = 0;
    glm::vec3 texel{1.0f};  // multiplies Ka and Kd (a box-filtered map_Kd)
};

// The scene's settings seen from `origin`: camera and lights moved by
// -origin in double, so that positions near a far-away scene become small
// numbers before they are rounded to float.
RenderSettings recentred(const RenderSettings& s, glm::dvec3 origin) {
    RenderSettings r = s;
    r.camera.eye -= origin;
    r.camera.target -= origin;
    for (PointLight& l : r.point_lights) l.position = glm::vec3(glm::dvec3(l.position) - origin);
    return r;
}

// The kernel the renderer's plain path would use for this scene.
ShadeKernel plain_kernel(const EffectPlan& plan) {
    return select_kernel({plan.reflection, plan.ambient, plan.diffuse, plan.specular, plan.normalized});
}

// Shades hit_at(x, row) for every pixel, a row at a time, through the
// kernel; pixels without a hit get the background. Positions are passed
// to the kernel relative to `origin`.
template <class HitFn>
LinearImage shade_pixels(const Scene& scene, glm::dvec3 origin, HitFn&& hit_at) {
    const RenderSettings& s = scene.settings;
    const int W = s.width, H = s.height;
    const EffectPlan plan = make_plan(scene);
    const ShadeKernel kernel = plain_kernel(plan);
    Scene moved;
    moved.settings = recentred(s, origin);
    std::vector<float> light_data;
    const LightArrays lights =
        make_light_arrays(moved.settings, plan.active_point_lights, plan.active_directional_lights, light_data);
    std::vector<PackedMaterial> materials;
    for (const Material& m : scene.mesh.materials) materials.push_back(pack_material(m, plan.normalized, plan.reflection));
    if (materials.empty()) materials.push_back(pack_material(default_material(), plan.normalized, plan.reflection));

    constexpr int slots = 19;  // the 16 ShadePoints arrays and the 3 outputs
    std::vector<float> soa(static_cast<size_t>(slots) * W);
    float* a[slots];
    for (int k = 0; k < slots; ++k) a[k] = soa.data() + static_cast<size_t>(k) * W;
    const ShadePoints points{a[0], a[1], a[2],  a[3],  a[4],  a[5],  a[6],  a[7],
                             a[8], a[9], a[10], a[11], a[12], a[13], a[14], a[15]};
    std::vector<uint8_t> covered(W);
    LinearImage out(static_cast<size_t>(W) * H);
    for (int row = 0; row < H; ++row) {
        for (int x = 0; x < W; ++x) {
            const Hit h = hit_at(x, row);
            covered[x] = h.hit;
            const glm::vec3 p = h.hit ? glm::vec3(h.p - origin) : glm::vec3(0.0f);
            const glm::vec3 n = h.hit ? glm::vec3(h.n) : glm::vec3(0.0f);
            const PackedMaterial& m = materials[std::min<size_t>(h.material, materials.size() - 1)];
            const glm::vec3 ka = m.ka * h.texel, kd = m.kd * h.texel;
            a[0][x] = p.x, a[1][x] = p.y, a[2][x] = p.z, a[3][x] = n.x, a[4][x] = n.y, a[5][x] = n.z;
            a[6][x] = ka.r, a[7][x] = ka.g, a[8][x] = ka.b;
            a[9][x] = kd.r, a[10][x] = kd.g, a[11][x] = kd.b;
            a[12][x] = m.ks.r, a[13][x] = m.ks.g, a[14][x] = m.ks.b, a[15][x] = m.ns;
        }
        kernel(points, W, lights, a[16], a[17], a[18]);
        for (int x = 0; x < W; ++x)
            out[static_cast<size_t>(row) * W + x] = covered[x] ? glm::vec3(a[16][x], a[17][x], a[18][x]) : s.background;
    }
    return out;
}

// Ray–plane intersection with the plane corner + s·e1 + t·e2 (e1 ⟂ e2):
// the hit point and its (s, t), unbounded.
struct PlaneHit {
    bool hit = false;
    glm::dvec3 p{0.0};
    double s = 0.0, t = 0.0;
};
PlaneHit hit_plane(const CameraRay& ray, glm::dvec3 corner, glm::dvec3 e1, glm::dvec3 e2) {
    const glm::dvec3 n = glm::normalize(glm::cross(e1, e2));
    const double denom = glm::dot(ray.dir, n);
    if (!(std::abs(denom) > 1e-300)) return {};
    const double t = glm::dot(corner - ray.origin, n) / denom;
    if (!(t > 0.0)) return {};
    const glm::dvec3 p = ray.origin + t * ray.dir, d = p - corner;
    return {true, p, glm::dot(d, e1) / glm::dot(e1, e1), glm::dot(d, e2) / glm::dot(e2, e2)};
}

// The same, within the rectangle s, t in [0, 1].
Hit hit_rectangle(const CameraRay& ray, glm::dvec3 corner, glm::dvec3 e1, glm::dvec3 e2, uint32_t material) {
    const PlaneHit h = hit_plane(ray, corner, e1, e2);
    if (!h.hit || h.s < 0.0 || h.s > 1.0 || h.t < 0.0 || h.t > 1.0) return {};
    return {true, h.p, glm::normalize(glm::cross(e1, e2)), material};
}

// A uniform number in [0, 1) from a 64-bit key: SplitMix64's finaliser
// (Steele, Lea & Flood 2014, "Fast Splittable Pseudorandom Number Generators").
double unit_hash(uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
}

// The texture coordinates (before the map's -o/-s) where the ray through
// image point (px, py) meets the plane; nullopt where it does not.
std::optional<glm::dvec2> uv_at(const PixelRays& rays, const TexturedRectangle& r, double px, double py) {
    const PlaneHit h = hit_plane(rays.at(px, py), r.corner, r.edge1, r.edge2);
    if (!h.hit) return std::nullopt;
    return r.uv_corner + h.s * r.uv_e1 + h.t * r.uv_e2;
}

// Sub-samples along each image axis of pixel (x, row): n, or two per texel
// the pixel's footprint spans along that axis when that is more (up to
// 16n), so that pixels covering many texels (towards the horizon) are not
// left to a few hundred samples of a many-texel average.
glm::ivec2 samples_per_axis(const PixelRays& rays, const TexturedRectangle& r, const Texture& tex,
                            const TextureMap& map, int x, int row, int n) {
    const double cx = x + 0.5, cy = row + 0.5;
    const auto l = uv_at(rays, r, cx - 0.5, cy), rt = uv_at(rays, r, cx + 0.5, cy);
    const auto t = uv_at(rays, r, cx, cy - 0.5), b = uv_at(rays, r, cx, cy + 0.5);
    const glm::dvec2 texels = glm::dvec2(map.scale) * glm::dvec2(tex.levels[0].width, tex.levels[0].height);
    const auto count = [n, texels](const std::optional<glm::dvec2>& p, const std::optional<glm::dvec2>& q) {
        const double span = p && q ? glm::length((*p - *q) * texels) : 0.0;
        return static_cast<int>(std::clamp(std::ceil(2.0 * span), static_cast<double>(n), 16.0 * n));
    };
    return {count(l, rt), count(t, b)};
}

// The mean level-0 texel (nearest to each hit) over sub-pixel rays of
// pixel (x, row) that hit the plane; 1 where none does. One ray per cell
// of an nx x ny grid (samples_per_axis), jittered within it (stratified
// sampling): a regular grid beats against the checks' edges and converges
// as 1/n at best; jittered strata average each edge's error away faster.
glm::vec3 box_filtered_texel(const PixelRays& rays, const TexturedRectangle& r, const Texture& tex,
                             const TextureMap& map, int x, int row, int n) {
    const glm::ivec2 m = samples_per_axis(rays, r, tex, map, x, row, n);
    glm::dvec3 sum(0.0);
    int hits = 0;
    const uint64_t pixel = (static_cast<uint64_t>(row) * 65536 + static_cast<uint64_t>(x)) << 24;  // a key per cell
    for (int j = 0; j < m.y; ++j)
        for (int i = 0; i < m.x; ++i) {
            const uint64_t cell = (pixel + static_cast<uint64_t>(j * m.x + i)) * 2;
            const auto uv = uv_at(rays, r, x + (i + unit_hash(cell)) / m.x, row + (j + unit_hash(cell + 1)) / m.y);
            if (!uv) continue;
            sum += glm::dvec3(sample_texture(tex, map, {glm::vec2(*uv), {}, {}}, TextureFilter::nearest));
            ++hits;
        }
    return hits > 0 ? glm::vec3(sum / static_cast<double>(hits)) : glm::vec3(1.0f);
}

}  // namespace

PixelRays::PixelRays(const RenderSettings& s)
    : eye_(s.camera.eye),
      to_world_(glm::dmat3(glm::inverse(view_matrix(s.camera)))),
      width_(s.width),
      height_(s.height),
      tan_half_(std::tan(glm::radians(s.camera.fov_deg) * 0.5)) {}

CameraRay PixelRays::at(double px, double py) const {
    // Window coordinates (y up), then NDC, then the view-space direction
    // glm::perspective maps there (at z = -1).
    const double wx = px, wy = height_ - py;
    const double ndc_x = 2.0 * wx / width_ - 1.0, ndc_y = 2.0 * wy / height_ - 1.0;
    const glm::dvec3 dir_view(ndc_x * tan_half_ * (width_ / height_), ndc_y * tan_half_, -1.0);
    return {eye_, glm::normalize(to_world_ * dir_view)};
}

CameraRay primary_ray(const RenderSettings& s, int x, int row) { return PixelRays(s).at(x + 0.5, row + 0.5); }

LinearImage sphere_reference(const Scene& scene, glm::dvec3 centre, double radius, uint32_t material) {
    const RenderSettings& s = scene.settings;
    return shade_pixels(scene, glm::dvec3(0.0), [&](int x, int row) -> Hit {
        // Ray–sphere: |o + t d - c|² = r², d unit: t = -b ± sqrt(b² - (|o-c|² - r²)).
        const CameraRay ray = primary_ray(s, x, row);
        const glm::dvec3 oc = ray.origin - centre;
        const double b = glm::dot(oc, ray.dir), cc = glm::dot(oc, oc) - radius * radius;
        const double disc = b * b - cc;
        if (!(disc >= 0.0)) return {};
        const double root = std::sqrt(disc);
        const double t = -b - root > 0.0 ? -b - root : -b + root;
        if (!(t > 0.0)) return {};
        const glm::dvec3 p = ray.origin + t * ray.dir;
        return {true, p, (p - centre) / radius, material};
    });
}

LinearImage rectangle_reference(const Scene& scene, glm::dvec3 corner, glm::dvec3 edge1, glm::dvec3 edge2,
                                uint32_t material) {
    const RenderSettings& s = scene.settings;
    return shade_pixels(scene, glm::dvec3(0.0), [&](int x, int row) {
        return hit_rectangle(primary_ray(s, x, row), corner, edge1, edge2, material);
    });
}

LinearImage box_filtered_texture_reference(const Scene& scene, const TexturedRectangle& r, int n) {
    const PixelRays rays(scene.settings);
    const auto& mats = scene.mesh.materials;
    const TextureMap map = r.material < mats.size() ? mats[r.material].map_kd : TextureMap{};
    if (!map.present()) return rectangle_reference(scene, r.corner, r.edge1, r.edge2, r.material);
    const Texture& tex = *scene.mesh.textures.at(static_cast<size_t>(map.texture));
    return shade_pixels(scene, glm::dvec3(0.0), [&](int x, int row) {
        Hit h = hit_rectangle(rays.at(x + 0.5, row + 0.5), r.corner, r.edge1, r.edge2, r.material);
        if (h.hit) h.texel = box_filtered_texel(rays, r, tex, map, x, row, std::max(n, 1));
        return h;
    });
}

LinearImage irradiance_reference(const Scene& scene, glm::dvec3 corner, glm::dvec3 edge1, glm::dvec3 edge2,
                                 uint32_t material) {
    const RenderSettings& s = scene.settings;
    const int W = s.width, H = s.height;
    const EffectPlan plan = make_plan(scene);
    // The kernel with the diffuse term on (the area lights make it so).
    const ShadeKernel kernel = select_kernel({plan.reflection, plan.ambient, true, plan.specular, plan.normalized});
    const Material& mat = scene.mesh.materials.empty() ? default_material()
                                                       : scene.mesh.materials[std::min<size_t>(material, scene.mesh.materials.size() - 1)];
    const PackedMaterial m = pack_material(mat, plan.normalized, plan.reflection);
    LinearImage out(static_cast<size_t>(W) * H, s.background);
    for (int row = 0; row < H; ++row)
        for (int x = 0; x < W; ++x) {
            const Hit h = hit_rectangle(primary_ray(s, x, row), corner, edge1, edge2, material);
            if (!h.hit) continue;
            const glm::vec3 p(h.p), n(h.n);
            glm::vec3 e(0.0f);
            // E of a polygonal emitter in closed form: Lambert 1760, Photometria (the edge-sum formula).
            for (uint32_t i : plan.active_area_lights) e += irradiance_closed_form(s.area_lights[i], p, n);
            // One light straight along the normal carrying E: the kernel's
            // Lambert term (Lambert 1760, Photometria: cosine law) then gives
            // Kd·E, its ambient term Ka·La.
            const float zero = 0.0f;
            LightArrays l{};
            l.point_count = 0, l.directional_count = 1;
            l.pos_x = l.pos_y = l.pos_z = l.int_r = l.int_g = l.int_b = &zero;
            l.dir_x = &n.x, l.dir_y = &n.y, l.dir_z = &n.z;
            l.rad_r = &e.r, l.rad_g = &e.g, l.rad_b = &e.b;
            const glm::vec3 la = glm::min(s.ambient, glm::vec3(max_kernel_reflectance));
            l.ambient_r = la.r, l.ambient_g = la.g, l.ambient_b = la.b;
            l.eye_x = static_cast<float>(s.camera.eye.x), l.eye_y = static_cast<float>(s.camera.eye.y),
            l.eye_z = static_cast<float>(s.camera.eye.z);
            const ShadePoints pt{&p.x,    &p.y,    &p.z,    &n.x,    &n.y,    &n.z,    &m.ka.r, &m.ka.g,
                                 &m.ka.b, &m.kd.r, &m.kd.g, &m.kd.b, &m.ks.r, &m.ks.g, &m.ks.b, &m.ns};
            glm::vec3 c;
            kernel(pt, 1, l, &c.r, &c.g, &c.b);
            out[static_cast<size_t>(row) * W + x] = c;
        }
    return out;
}

LinearImage mesh_reference_double(const Scene& scene) {
    const RenderSettings& s = scene.settings;
    const Mesh& mesh = scene.mesh;
    std::vector<glm::dvec3> pos(mesh.positions.begin(), mesh.positions.end());
    // A bounding sphere: rays that miss it skip the triangles.
    const Bounds b = mesh_bounds(mesh);
    const glm::dvec3 centre = b.empty() ? glm::dvec3(0.0) : 0.5 * (b.min + b.max);
    double radius = 0.0;
    for (const glm::dvec3& p : pos) radius = std::max(radius, glm::length(p - centre));
    return shade_pixels(scene, s.camera.eye, [&](int x, int row) -> Hit {
        const CameraRay ray = primary_ray(s, x, row);
        const glm::dvec3 oc = ray.origin - centre;
        const double bb = glm::dot(oc, ray.dir);
        if (bb * bb - (glm::dot(oc, oc) - radius * radius) < 0.0) return {};
        double best = INFINITY, bu = 0.0, bv = 0.0;
        size_t best_t = 0;
        for (size_t t = 0; t < mesh.triangles.size(); ++t) {
            // Möller & Trumbore 1997, "Fast, Minimum Storage Ray/Triangle Intersection":
            // o + t d = (1-u-v) v0 + u v1 + v v2, solved by Cramer's rule with scalar triple products.
            const glm::uvec3 tri = mesh.triangles[t];
            const glm::dvec3 v0 = pos[tri.x], e1 = pos[tri.y] - v0, e2 = pos[tri.z] - v0;
            const glm::dvec3 pv = glm::cross(ray.dir, e2);
            const double det = glm::dot(e1, pv);
            if (!(std::abs(det) > 1e-300)) continue;
            const double inv = 1.0 / det;
            const glm::dvec3 tv = ray.origin - v0;
            const double u = glm::dot(tv, pv) * inv;
            if (u < 0.0 || u > 1.0) continue;
            const glm::dvec3 qv = glm::cross(tv, e1);
            const double v = glm::dot(ray.dir, qv) * inv;
            if (v < 0.0 || u + v > 1.0) continue;
            const double d = glm::dot(e2, qv) * inv;
            if (d > 0.0 && d < best) best = d, bu = u, bv = v, best_t = t;
        }
        if (!(best < INFINITY)) return {};
        const glm::uvec3 tri = mesh.triangles[best_t];
        const glm::dvec3 p = (1.0 - bu - bv) * pos[tri.x] + bu * pos[tri.y] + bv * pos[tri.z];
        glm::dvec3 n = (1.0 - bu - bv) * glm::dvec3(mesh.normals[tri.x]) + bu * glm::dvec3(mesh.normals[tri.y]) +
                       bv * glm::dvec3(mesh.normals[tri.z]);
        const double len = glm::length(n);
        n = len > 1e-300 ? n / len : glm::dvec3(unit_face_normal(mesh.positions[tri.x], mesh.positions[tri.y], mesh.positions[tri.z]));
        return {true, p, n, mesh.material_of[best_t]};
    });
}

}  // namespace shadelab
