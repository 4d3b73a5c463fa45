// reference.hpp — reference images for the accuracy report (report.hpp).
//
// Each reference sends one camera ray through every pixel centre (the
// rasterizer's sample point), finds the exact surface point and normal the
// ray sees, and shades it with the renderer's own kernel (src/shade/shade.hpp,
// the plain kernel of the scene's effect plan, with the same lights and
// packed materials): only the visibility differs from the renderer, never
// the reflection model. Unshadowed; primary rays only (no mirrors or glass).
// Images are linear radiance, row 0 at the top, width x height.
#pragma once
#include <vector>

#include <glm/glm.hpp>

#include "shadelab/image.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// The camera ray through the centre of pixel (x, row) (row 0 at the top),
// inverting glm::perspective and glm::lookAt in double. `dir` is unit length.
struct CameraRay {
    glm::dvec3 origin, dir;
};
CameraRay primary_ray(const RenderSettings& settings, int x, int row);

// The camera rays of a frame at any point of the image, for references
// that integrate over a pixel's square: (px, py) in pixels from the
// image's top-left corner, so pixel (x, row) spans [x, x+1) x [row, row+1)
// and primary_ray(s, x, row) = PixelRays(s).at(x + 0.5, row + 0.5). The
// view's inverse is found once, not per ray.
class PixelRays {
public:
    explicit PixelRays(const RenderSettings& settings);
    CameraRay at(double px, double py) const;

private:
    glm::dvec3 eye_;
    glm::dmat3 to_world_;
    double width_, height_, tan_half_;
};

// The exact sphere (centre, radius) in `material` (an index into
// scene.mesh.materials), shaded per pixel at the ray–sphere intersection
// with the true normal (p - centre)/radius; nothing else in the scene is seen.
LinearImage sphere_reference(const Scene& scene, glm::dvec3 centre, double radius, uint32_t material);

// The exact rectangle corner + s·edge1 + t·edge2 (s, t in [0,1]; normal
// normalize(edge1 × edge2)) in `material`, shaded per pixel at the
// ray–plane intersection.
LinearImage rectangle_reference(const Scene& scene, glm::dvec3 corner, glm::dvec3 edge1, glm::dvec3 edge2,
                                uint32_t material);

// A rectangle as above whose material's map_Kd texture is read at
// uv = uv_corner + s·uv_e1 + t·uv_e2 (the rectangle's affine texture
// coordinates), box-filtered over each pixel's square: the texel nearest
// each of n x n sub-pixel rays' exact hits on the rectangle's (infinite)
// plane from level 0, averaged (stratified: one ray jittered in each cell
// of an n x n grid, the same jitter every call, and along an axis where
// the pixel spans more than n/2 texels two cells per texel, up to 16n;
// the footprint's exact average as n grows),
// then the rectangle is shaded at the pixel centre's hit with Kd and Ka
// times that average (a map_Kd modulates both, texture_inputs.hpp).
// Exact when the shading does not vary over the rectangle, as for a
// Lambertian plane (Ks = 0) under directional lights; coverage is the
// pixel centre's, as the renderer's without aa.
struct TexturedRectangle {
    glm::dvec3 corner, edge1, edge2;
    glm::dvec2 uv_corner, uv_e1, uv_e2;
    uint32_t material = 0;
};
LinearImage box_filtered_texture_reference(const Scene& scene, const TexturedRectangle& rect, int n);

// The same rectangle under the scene's area lights, from the closed-form
// irradiance (area_light.hpp irradiance_closed_form): at each point the
// kernel sees one light along the normal carrying E, so it returns
// Ka·La + Kd·E. Exact for a Lambertian receiver (Ks = 0), which is what the
// light-sample knob renders; point and directional lights are ignored.
LinearImage irradiance_reference(const Scene& scene, glm::dvec3 corner, glm::dvec3 edge1, glm::dvec3 edge2,
                                 uint32_t material);

// The double-precision reference of the float pipeline: every pixel's ray
// is intersected with every triangle of scene.mesh in double (Möller &
// Trumbore 1997; nearest hit, both sides), the hit point and the Phong-
// interpolated normal (Phong 1975) are computed in double and recentred
// on the eye (as are the lights) before they become the kernel's float inputs, so
// the float kernel sees small, well-conditioned numbers. Covers visibility,
// interpolation and position differences; not the kernel's own float
// arithmetic (relative error ~1e-6 on such inputs). Brute force: meant for
// meshes of a few thousand triangles.
LinearImage mesh_reference_double(const Scene& scene);

}  // namespace shadelab
