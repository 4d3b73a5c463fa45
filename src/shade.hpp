// shade.hpp — the reflection model, evaluated over spans of points.
//
// L = Ka·La + Σ_lights E_l · (Kd·max(0, N·L_l) + Ks·spec_l)
//   with E_l = I_l / r_l² for a point light (inverse-square falloff) and
//   E_l = radiance for a directional light;
//   spec = max(0, R·V)^Ns, R = 2(N·L)N − L      (Phong)
//   spec = max(0, N·H)^Ns, H = normalize(L + V) (Blinn-Phong)
//   spec = 0 where N·L <= 0.
//
// Each term of the theory is one inline function below, under its
// textbook name. shade_points() applies them to a structure of arrays
// (one float array per coordinate) so that g++ vectorises the loops: no
// calls survive inlining, no branch depends on an option (the options
// are template parameters chosen once by the effect plan). The same
// kernel lights vertices (Gouraud), triangle centroids (flat) and pixels
// (Phong), so the formulas exist once.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "fast_pow.hpp"
#include "shadelab/scene.hpp"

namespace shadelab {

// Below this squared length a vector has no usable direction; it is
// treated as zero (so it contributes no light) instead of dividing by ~0.
inline constexpr float tiny_length2 = 1e-30f;

inline float inverse_length(float len2) { return 1.0f / std::sqrt(std::max(len2, tiny_length2)); }

// Lambert's cosine law: diffuse reflection ∝ max(0, N·L).
inline float lambert(float n_dot_l) { return std::max(n_dot_l, 0.0f); }

// Phong's specular lobe: max(0, R·V)^Ns with R = 2(N·L)N − L, so
// R·V = 2(N·L)(N·V) − L·V; zero where the light is below the surface.
inline float phong_specular(float n_dot_l, float n_dot_v, float l_dot_v, float ns) {
    const float r_dot_v = 2.0f * n_dot_l * n_dot_v - l_dot_v;
    return spec_pow(std::max(r_dot_v, 0.0f), ns) * static_cast<float>(n_dot_l > 0.0f);
}

// Blinn-Phong's specular lobe: max(0, N·H)^Ns with H = normalize(L + V),
// the normalised half vector. When L = −V the half vector is zero and
// has no direction: N·H is taken as 0.
inline float blinn_phong_specular(float n_dot_l, float n_dot_h, float ns) {
    return spec_pow(std::max(n_dot_h, 0.0f), ns) * static_cast<float>(n_dot_l > 0.0f);
}

// Inverse-square falloff of a point light: E = I / r². A light closer
// than 1e-15 to the shaded point (r² <= tiny_length2) has no direction
// there and adds nothing, instead of dividing by ~0; closer than 1e-11 it
// counts as 1e-11 away (1/r² <= 1e22, see max_light below).
inline constexpr float max_falloff = 1e22f;
inline float inverse_square_falloff(float r2) { return r2 > tiny_length2 ? std::min(1.0f / r2, max_falloff) : 0.0f; }

// Bounds that keep every product in the kernel finite, so that no Inf can
// form and hence no Inf * 0 = NaN: intensities and radiances are capped at
// max_light and reflectances (Ka, Kd, Ks) and La at max_reflectance before
// they reach the kernel (render.cpp), so one light adds at most
// 1e8 * 1e22 * 2e6 = 2e36; the sum is capped at max_radiance at the end.
// All of these are far beyond anything a pixel can show.
inline constexpr float max_light = 1e8f;
inline constexpr float max_reflectance = 1e6f;
inline constexpr float max_radiance = 1e30f;

// Points to shade, as a structure of arrays of length n. Normals are unit
// length (or zero: then only ambient light remains). Materials per point.
struct ShadePoints {
    const float *px, *py, *pz;
    const float *nx, *ny, *nz;
    const float *ka_r, *ka_g, *ka_b;
    const float *kd_r, *kd_g, *kd_b;
    const float *ks_r, *ks_g, *ks_b;
    const float* ns;
};

// Lights in the form the kernel wants: arrays, directions precomputed.
struct LightArrays {
    int point_count = 0, directional_count = 0;
    const float *pos_x, *pos_y, *pos_z;      // point lights
    const float *int_r, *int_g, *int_b;
    const float *dir_x, *dir_y, *dir_z;      // directional: unit vector TOWARDS the light
    const float *rad_r, *rad_g, *rad_b;
    float ambient_r, ambient_g, ambient_b;   // La
    float eye_x, eye_y, eye_z;
};

// What the plan switches on; one instantiation of the kernel each.
struct KernelFlags {
    Reflection reflection;
    bool ambient, diffuse, specular;
};

// One light's contribution added to (out_r, out_g, out_b) for all n
// points. lx/ly/lz: either the light position (point) or the unit
// direction towards it (directional).
template <Reflection R, bool IsPoint, bool Diffuse, bool Specular>
inline void add_light(const ShadePoints& s, int n, float lx, float ly, float lz, float er, float eg, float eb,
                      const LightArrays& lights, float* __restrict out_r, float* __restrict out_g,
                      float* __restrict out_b) {
    // Local restrict copies: the loop below must see that nothing it
    // stores can change its inputs, or g++ will not vectorise it.
    const float *__restrict px = s.px, *__restrict py = s.py, *__restrict pz = s.pz;
    const float *__restrict nxs = s.nx, *__restrict nys = s.ny, *__restrict nzs = s.nz;
    const float *__restrict kd_r = s.kd_r, *__restrict kd_g = s.kd_g, *__restrict kd_b = s.kd_b;
    const float *__restrict ks_r = s.ks_r, *__restrict ks_g = s.ks_g, *__restrict ks_b = s.ks_b;
    const float* __restrict ns = s.ns;
    const float eye_x = lights.eye_x, eye_y = lights.eye_y, eye_z = lights.eye_z;
    for (int i = 0; i < n; ++i) {
        float dx = lx, dy = ly, dz = lz, e = 1.0f;
        if constexpr (IsPoint) {
            dx = lx - px[i];
            dy = ly - py[i];
            dz = lz - pz[i];
            const float r2 = dx * dx + dy * dy + dz * dz;
            e = inverse_square_falloff(r2);
            const float inv_r = inverse_length(r2);
            dx *= inv_r;
            dy *= inv_r;
            dz *= inv_r;
        }
        const float nx = nxs[i], ny = nys[i], nz = nzs[i];
        const float n_dot_l = nx * dx + ny * dy + nz * dz;
        float r = 0.0f, g = 0.0f, b = 0.0f;
        if constexpr (Diffuse) {
            const float d = lambert(n_dot_l);
            r = kd_r[i] * d;
            g = kd_g[i] * d;
            b = kd_b[i] * d;
        }
        if constexpr (Specular) {
            float vx = eye_x - px[i], vy = eye_y - py[i], vz = eye_z - pz[i];
            const float inv_v = inverse_length(vx * vx + vy * vy + vz * vz);
            vx *= inv_v;
            vy *= inv_v;
            vz *= inv_v;
            float spec;
            if constexpr (R == Reflection::phong) {
                const float n_dot_v = nx * vx + ny * vy + nz * vz;
                const float l_dot_v = dx * vx + dy * vy + dz * vz;
                spec = phong_specular(n_dot_l, n_dot_v, l_dot_v, ns[i]);
            } else {
                const float hx = dx + vx, hy = dy + vy, hz = dz + vz;
                const float h2 = hx * hx + hy * hy + hz * hz;
                const float n_dot_h = (nx * hx + ny * hy + nz * hz) * inverse_length(h2) *
                                      static_cast<float>(h2 > tiny_length2);
                spec = blinn_phong_specular(n_dot_l, n_dot_h, ns[i]);
            }
            r += ks_r[i] * spec;
            g += ks_g[i] * spec;
            b += ks_b[i] * spec;
        }
        out_r[i] += er * e * r;
        out_g[i] += eg * e * g;
        out_b[i] += eb * e * b;
    }
}

// Radiance towards the eye at n points into out_r/g/b.
template <Reflection R, bool Ambient, bool Diffuse, bool Specular>
inline void shade_points(const ShadePoints& s, int n, const LightArrays& lights, float* __restrict out_r,
                         float* __restrict out_g, float* __restrict out_b) {
    const float *__restrict ka_r = s.ka_r, *__restrict ka_g = s.ka_g, *__restrict ka_b = s.ka_b;
    const float la_r = lights.ambient_r, la_g = lights.ambient_g, la_b = lights.ambient_b;
    for (int i = 0; i < n; ++i) {
        out_r[i] = Ambient ? ka_r[i] * la_r : 0.0f;
        out_g[i] = Ambient ? ka_g[i] * la_g : 0.0f;
        out_b[i] = Ambient ? ka_b[i] * la_b : 0.0f;
    }
    if constexpr (Diffuse || Specular) {
        for (int l = 0; l < lights.point_count; ++l)
            add_light<R, true, Diffuse, Specular>(s, n, lights.pos_x[l], lights.pos_y[l], lights.pos_z[l],
                                                  lights.int_r[l], lights.int_g[l], lights.int_b[l], lights,
                                                  out_r, out_g, out_b);
        for (int l = 0; l < lights.directional_count; ++l)
            add_light<R, false, Diffuse, Specular>(s, n, lights.dir_x[l], lights.dir_y[l], lights.dir_z[l],
                                                   lights.rad_r[l], lights.rad_g[l], lights.rad_b[l], lights,
                                                   out_r, out_g, out_b);
    }
    // Many lights at the bounds could still add up past FLT_MAX: cap the sum
    // (all terms are >= 0, so this is the only place an Inf could appear).
    for (int i = 0; i < n; ++i) {
        out_r[i] = std::min(out_r[i], max_radiance);
        out_g[i] = std::min(out_g[i], max_radiance);
        out_b[i] = std::min(out_b[i], max_radiance);
    }
}

// The kernel the flags select, as a plain function pointer: chosen once
// per frame, never per pixel.
using ShadeKernel = void (*)(const ShadePoints&, int, const LightArrays&, float*, float*, float*);
ShadeKernel select_kernel(const KernelFlags& flags);

}  // namespace shadelab
