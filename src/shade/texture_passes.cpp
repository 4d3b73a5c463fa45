// texture_passes.cpp — a texture map over a run in SoA passes (texture_passes.hpp).
#include "shade/texture_passes.hpp"

#include <cmath>

#include "scene/texture_fetch.hpp"
#include "scene/texture_lod.hpp"
#include "scene/texture_taps.hpp"
#include "shade/soa.hpp"

namespace shadelab {

namespace {

// One map over one run: everything the footprint pass needs per pixel,
// copied into one local value so g++ keeps it in registers.
struct MapPlane {
    RunFootprint r;
    glm::vec2 scale, offset, size;  // -s, -o, level 0 in texels
    float top, max_aniso;           // the coarsest level; probes at most
    bool one_texel;                 // the coarsest level is 1x1
};

// Which level of detail a filter needs: none (nearest, bilinear read level
// 0), trilinear's rho, or the anisotropic probes.
enum class Lod { none, trilinear, anisotropic };

// Pass 1 (vectorised): (s, t) and the level of detail per pixel. A pixel
// whose (s, t) is not finite gets lod -1 (a value no footprint has), and the
// fetch pass reads texel (0, 0) for it as sample_texture does. The loops
// take their arrays as __restrict parameters (see shade_rows.cpp).
template <Lod L>
void footprint_pass(const MapPlane& plane, int k0, int k1, const float* __restrict q, const float* __restrict b1s,
                    const float* __restrict b2s, float* __restrict s, float* __restrict t, float* __restrict lod,
                    float* __restrict probes, float* __restrict axs, float* __restrict axt) {
    const MapPlane p = plane;
    for (int k = k0; k < k1; ++k) {
        const float b1 = b1s[k], b2 = b2s[k];
        const glm::vec2 st = (p.r.uv0 + b1 * p.r.e1 + b2 * p.r.e2) * p.scale + p.offset;
        const bool finite = std::isfinite(st.x) && std::isfinite(st.y);
        s[k] = finite ? st.x : 0.0f, t[k] = finite ? st.y : 0.0f;
        float lambda = 0.0f;
        if constexpr (L != Lod::none) {
            // The exact derivatives of (s, t) (chain rule through b1, b2, then -s).
            const BarycentricDerivatives d = barycentric_derivatives(p.r.g, q[k], b1, b2);
            const glm::vec2 ax = (d.b1x * p.r.e1 + d.b2x * p.r.e2) * p.scale;
            const glm::vec2 ay = (d.b1y * p.r.e1 + d.b2y * p.r.e2) * p.scale;
            const FootprintLengths l = footprint_lengths(ax, ay, p.size);
            if constexpr (L == Lod::trilinear) {
                lambda = lambda_from_rho2(std::max(l.lx2, l.ly2), p.top);
            } else {
                const AnisoLod a = aniso_lod(l, ax, ay, p.max_aniso, p.top, p.one_texel);
                lambda = a.lambda;
                probes[k] = a.probes, axs[k] = a.axis.x, axt[k] = a.axis.y;
            }
        }
        lod[k] = finite ? lambda : -1.0f;
    }
}

// Pass 2: the filtered texel per pixel, its colour into r, g, b.
template <TextureFilter F, bool Clamp>
void fetch_pass(const Texture& tex, int k0, int k1, const float* __restrict s, const float* __restrict t,
                const float* __restrict lod, const float* __restrict probes, const float* __restrict axs,
                const float* __restrict axt, float* __restrict r, float* __restrict g, float* __restrict b) {
    const MipLevel* levels = tex.levels.data();
    const int top = static_cast<int>(tex.levels.size()) - 1;
    const Texel4 origin = load_texel(levels[0].texels.data());
    for (int k = k0; k < k1; ++k) {
        Texel4 c = origin;
        if (lod[k] >= 0.0f) {
            if constexpr (F == TextureFilter::nearest) c = nearest_fetch<Clamp>(levels[0], s[k], t[k]);
            if constexpr (F == TextureFilter::bilinear) c = bilinear_fetch<Clamp>(levels[0], s[k], t[k]);
            if constexpr (F == TextureFilter::trilinear) c = trilinear_fetch<Clamp>(levels, top, s[k], t[k], lod[k]);
            if constexpr (F == TextureFilter::anisotropic) {
                const int n = static_cast<int>(probes[k]);
                c = n == 1 ? trilinear_fetch<Clamp>(levels, top, s[k], t[k], lod[k])
                           : anisotropic_fetch<Clamp>(levels, top, {s[k], t[k]}, lod[k], n, {axs[k], axt[k]});
            }
        }
        r[k] = c[0], g[k] = c[1], b[k] = c[2];
    }
}

// Pass 2 for trilinear filtering on a standard chain, a chunk at a time:
// the vectorised taps pass, then 8 loads and 7 blends per pixel.
template <bool Clamp>
void trilinear_chunks(const Texture& tex, int k0, int k1, const float* __restrict s, const float* __restrict t,
                      const float* __restrict lod, float* __restrict r, float* __restrict g, float* __restrict b) {
    const MipLevel* levels = tex.levels.data();
    const int top = static_cast<int>(tex.levels.size()) - 1;
    const Texel4 origin = load_texel(levels[0].texels.data());
    TrilinearTaps taps;
    for (int c0 = k0; c0 < k1; c0 += tap_chunk) {
        const int m = std::min(tap_chunk, k1 - c0);
        trilinear_taps<Clamp>(s + c0, t + c0, lod + c0, m, levels[0].width, levels[0].height, top, taps);
        for (int k = 0; k < m; ++k) {
            const Texel4 c = lod[c0 + k] >= 0.0f ? trilinear_tap_fetch(levels, taps, k) : origin;
            r[c0 + k] = c[0], g[c0 + k] = c[1], b[c0 + k] = c[2];
        }
    }
}

// Where probe j of each pixel of a chunk reads (anisotropic_fetch's
// positions: evenly spaced along the axis, the centre where not finite).
inline void probe_positions(const float* __restrict s, const float* __restrict t, const float* __restrict probes,
                            const float* __restrict axs, const float* __restrict axt, int j, int m,
                            float* __restrict ps, float* __restrict pt) {
    for (int k = 0; k < m; ++k) {
        const float step = 1.0f / probes[k];
        const glm::vec2 st(s[k], t[k]);
        const glm::vec2 p = st + glm::vec2(axs[k], axt[k]) * ((static_cast<float>(j) + 0.5f) * step - 0.5f);
        const bool finite = std::isfinite(p.x) && std::isfinite(p.y);
        ps[k] = finite ? p.x : st.x, pt[k] = finite ? p.y : st.y;
    }
}

// Pass 2 for anisotropic filtering on a standard chain: per chunk, probe j
// of every pixel that has one through the taps, summed in probe order as
// anisotropic_fetch sums (so the same bits).
template <bool Clamp>
void anisotropic_chunks(const Texture& tex, int k0, int k1, float* const* a) {
    const MipLevel* levels = tex.levels.data();
    const int top = static_cast<int>(tex.levels.size()) - 1;
    const Texel4 origin = load_texel(levels[0].texels.data());
    const float *s = a[TEX_S], *t = a[TEX_T], *lod = a[TEX_LOD], *n = a[TEX_PROBES];
    TrilinearTaps taps;
    float ps[tap_chunk], pt[tap_chunk];
    Texel4 sum[tap_chunk];
    for (int c0 = k0; c0 < k1; c0 += tap_chunk) {
        const int m = std::min(tap_chunk, k1 - c0);
        float most = 1.0f;
        for (int k = 0; k < m; ++k) most = std::max(most, n[c0 + k]), sum[k] = Texel4{0.0f, 0.0f, 0.0f, 0.0f};
        for (int j = 0; static_cast<float>(j) < most; ++j) {
            probe_positions(s + c0, t + c0, n + c0, a[TEX_AXS] + c0, a[TEX_AXT] + c0, j, m, ps, pt);
            trilinear_taps<Clamp>(ps, pt, lod + c0, m, levels[0].width, levels[0].height, top, taps);
            for (int k = 0; k < m; ++k)
                if (static_cast<float>(j) < n[c0 + k]) sum[k] += trilinear_tap_fetch(levels, taps, k);
        }
        for (int k = 0; k < m; ++k) {
            const Texel4 c = lod[c0 + k] >= 0.0f ? sum[k] * (1.0f / n[c0 + k]) : origin;
            a[TEX_R][c0 + k] = c[0], a[TEX_G][c0 + k] = c[1], a[TEX_B][c0 + k] = c[2];
        }
    }
}

template <TextureFilter F, bool Clamp>
inline void fetch_as(const Texture& tex, int k0, int k1, float* const* a) {
    fetch_pass<F, Clamp>(tex, k0, k1, a[TEX_S], a[TEX_T], a[TEX_LOD], a[TEX_PROBES], a[TEX_AXS], a[TEX_AXT],
                         a[TEX_R], a[TEX_G], a[TEX_B]);
}

template <bool Clamp>
void fetch_run(const Texture& tex, TextureFilter filter, int k0, int k1, float* const* a) {
    if (filter == TextureFilter::trilinear && chain_is_standard(tex))
        return trilinear_chunks<Clamp>(tex, k0, k1, a[TEX_S], a[TEX_T], a[TEX_LOD], a[TEX_R], a[TEX_G], a[TEX_B]);
    if (filter == TextureFilter::anisotropic && chain_is_standard(tex)) return anisotropic_chunks<Clamp>(tex, k0, k1, a);
    switch (filter) {
        case TextureFilter::nearest: return fetch_as<TextureFilter::nearest, Clamp>(tex, k0, k1, a);
        case TextureFilter::bilinear: return fetch_as<TextureFilter::bilinear, Clamp>(tex, k0, k1, a);
        case TextureFilter::trilinear: return fetch_as<TextureFilter::trilinear, Clamp>(tex, k0, k1, a);
        case TextureFilter::anisotropic: return fetch_as<TextureFilter::anisotropic, Clamp>(tex, k0, k1, a);
    }
}

template <Lod L>
inline void footprint_as(const MapPlane& p, int k0, int k1, const float* q, float* const* a) {
    footprint_pass<L>(p, k0, k1, q, a[B1], a[B2], a[TEX_S], a[TEX_T], a[TEX_LOD], a[TEX_PROBES], a[TEX_AXS],
                      a[TEX_AXT]);
}

}  // namespace

void texel_run(const Texture& tex, const TextureMap& map, const RunFootprint& r, TextureFilter filter, int max_aniso,
               int k0, int k1, const float* q, float* const* a) {
    if (tex.levels.empty()) {  // no image: black, as sample_texture
        for (int slot : {TEX_R, TEX_G, TEX_B})
            for (int k = k0; k < k1; ++k) a[slot][k] = 0.0f;
        return;
    }
    const MipLevel& base = tex.levels[0];
    const MipLevel& coarsest = tex.levels.back();
    const MapPlane p{r,
                     map.scale,
                     map.offset,
                     glm::vec2(static_cast<float>(base.width), static_cast<float>(base.height)),
                     static_cast<float>(tex.levels.size() - 1),
                     static_cast<float>(std::clamp(max_aniso, 1, max_anisotropy)),
                     coarsest.width == 1 && coarsest.height == 1};
    switch (filter) {
        case TextureFilter::nearest:
        case TextureFilter::bilinear: footprint_as<Lod::none>(p, k0, k1, q, a); break;
        case TextureFilter::trilinear: footprint_as<Lod::trilinear>(p, k0, k1, q, a); break;
        case TextureFilter::anisotropic: footprint_as<Lod::anisotropic>(p, k0, k1, q, a); break;
    }
    if (map.clamp) fetch_run<true>(tex, filter, k0, k1, a);
    else fetch_run<false>(tex, filter, k0, k1, a);
}

}  // namespace shadelab
