// shade_rows.hpp — the shade stage: the visibility buffer and the shading
// inputs of one frame in, linear radiance rows encoded into the image out.
//
// Per strip of rows (any thread): each row's covered pixels form one span;
// runs of pixels showing the same triangle are interpolated together;
// then the reflection kernel (shade.hpp) lights the whole span from
// structure-of-arrays scratch (soa.hpp), and the span is laid over the
// background and encoded. Flat and Gouraud shading light per triangle or
// per vertex first (light_faces, light_vertices), only what `lit.seen`
// marks. The traced path (shadow rays, area lights, mirror/glass rays)
// runs only when the options say the scene needs it.
#pragma once
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "base/parallel.hpp"
#include "raster/transform.hpp"
#include "raster/zbuffer.hpp"
#include "shade/material.hpp"
#include "shade/medium.hpp"
#include "shade/shade.hpp"
#include "shade/soa.hpp"
#include "shadelab/image.hpp"
#include "shadelab/scene.hpp"
#include "trace/bvh.hpp"

namespace shadelab {

// What the effect plan decided, as the shade stage reads it. Chosen once
// per frame; the row shaders are template specialisations of these.
struct ShadeOptions {
    Shading shading = Shading::phong;
    Reflection reflection = Reflection::blinn;
    bool two_sided = false, srgb = false;
    bool traced = false;      // shadow rays, area lights or the extended kernel
    bool extended = false;    // anisotropic, translucent or emissive materials
    bool normalized = false;  // energy-normalised lobes
    bool secondary = false;   // mirror, glass or dissolve rays
    bool gouraud_per_corner = false;
    bool textured = false;    // some material has a colour, bump or normal map (texture_inputs.hpp)
    bool subsurface = false;  // rays for materials with a medium (subsurface.hpp)
    SubsurfaceModel subsurface_model = SubsurfaceModel::dipole;  // dipole, burley or walk when `subsurface`
    FresnelModel fresnel = FresnelModel::exact;
    int max_depth = 0;
    Interpolation interp = Interpolation::perspective;
};

// The active area lights (indices into settings.area_lights), their
// samples per point and shadow switches.
struct AreaLightPlan {
    std::span<const uint32_t> lights;
    std::span<const int> samples;
    std::span<const uint8_t> shadows;
};

// Colours lit before the rows are shaded: flat per triangle, Gouraud per
// vertex (or per corner), and which triangles/vertices are worth lighting.
struct LitColours {
    std::vector<glm::vec3> face_front, face_back, vertex_front, vertex_back;
    // Textured frames: the specular part apart (the above then hold ambient +
    // diffuse only), as OpenGL's separate specular colour.
    std::vector<glm::vec3> face_spec_front, face_spec_back, vertex_spec_front, vertex_spec_back;
    std::vector<uint32_t> face_front_rgb, face_back_rgb;  // flat: encoded bytes, bit 31 = not finite
    std::vector<uint8_t> seen, seen_vertex;
    std::vector<uint32_t> to_light;
};

// One worker's counts for this frame (summed into RenderStats afterwards).
struct ShadeCounters {
    uint64_t covered = 0, nonfinite = 0;  // pixels with a surface; of those, NaN/Inf before encoding
    uint64_t shadow_rays = 0, secondary_rays = 0;
    uint64_t probe_rays = 0;  // subsurface probe segments and their shadow rays
    std::array<uint64_t, max_depth_limit + 2> rays_by_depth{};
    std::vector<uint64_t> light_rays;  // per traced light (shadowed point, shadowed directional, area)
    std::vector<double> light_ms;
};

// Everything the stage reads, and (through the references) where it writes.
struct ShadeFrame {
    const Mesh& mesh;
    const RenderSettings& settings;
    ShadeOptions opt;
    AreaLightPlan area;
    std::span<const uint32_t> vertex_material;  // Gouraud: each vertex's material
    const VisibilityBuffer& vis;
    const ClipSpaceVertices& vertices;          // clip w, for affine interpolation
    const std::vector<PackedMaterial>& materials;
    const std::vector<SurfaceOptics>& optics;
    ShadeKernel kernel;   // the plain path's reflection kernel
    LightArrays lights;   // lights without shadow rays
    LightArrays shadowed; // point and directional lights that cast shadows
    const Bvh* bvh;       // null unless shadow or secondary rays are traced
    LitColours& lit;
    WorkerPool& pool;
    int threads;
    std::vector<RowScratch>& scratch;       // one per worker
    std::vector<ShadeCounters>& counters;   // one per worker
    Image& image;
    std::vector<glm::vec3>* linear;         // null: not wanted
    uint8_t background[3];                  // encoded
    int W, H;
    std::span<const MediumProfile> media;   // per material (inactive: no medium, or `diffuse`)
    int subsurface_samples;                 // probe rays or walks per point
};

// The flat and Gouraud lighting pre-passes: light what lit.seen marks.
void light_faces(const ShadeFrame& frame);
void light_vertices(const ShadeFrame& frame);

// Shades window rows [y0, y1) on worker `worker`.
void shade_rows(const ShadeFrame& frame, int y0, int y1, int worker);

}  // namespace shadelab
