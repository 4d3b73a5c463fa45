// ray_offset.cpp — offset_ray_origins: the ray origin offset (Wächter &
// Binder 2019, ray_offset.hpp) for a block of points, four at a time.
//
// g++ 12 does not vectorise ray_offset::offset (its float and double lane
// masks do not mix), and the scalar form pays six double divisions and a
// square root per point, so the loop is written in AVX2 intrinsics, one
// IEEE operation for each of the scalar form's: the float checks, the double
// divisions by the largest |component|, the squared length as
// fma(z, z, fma(y, y, x·x)) (the contraction g++ makes of the scalar dot
// product under -ffp-contract=fast), the square root, the truncating
// conversion and the fma of the near-origin offset; the bit steps take two
// shortcuts that hold on every lane kept (offset_axis). Intrinsics are never
// contracted or reassociated, so lane for lane the bits are the scalar
// form's (BvhOffset and BvhOffsetRuns tests).
//
// The divisions and the square root make the unit normal, which depends on
// the geometric normal g alone, and g is a triangle's face normal: the same
// bits for long runs of points (a triangle of the 2k sphere covers hundreds
// of pixels, the floor's two most of the image). So a group of 4 whose
// normals all have the bits of the last group's last normal reuses that
// normal's unit vector; any other group makes its four as before and keeps
// its last lane's. The reused vector was made from the same bits by the same
// operations, so the output bits do not depend on the reuse. The last n % 4
// points go through the same group, padded with copies of the last point. A
// build for an instruction set without AVX2 and FMA (`make ARCH=x86-64`)
// takes the scalar form for every point: the same bits, only slower.
#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define SHADELAB_OFFSET_AVX2 1
#endif

#include "trace/bvh.hpp"
#include "trace/ray_offset.hpp"

namespace shadelab {

#ifdef SHADELAB_OFFSET_AVX2
namespace {

// |x| <= FLT_MAX lane by lane (false for NaN and ±Inf), given |x|.
inline __m128 finite4(__m128 abs_x) { return _mm_cmp_ps(abs_x, _mm_set1_ps(FLT_MAX), _CMP_LE_OQ); }

inline __m128 largest_abs4(const __m128* v, __m128 abs_mask) {
    return _mm_max_ps(_mm_max_ps(_mm_and_ps(v[0], abs_mask), _mm_and_ps(v[1], abs_mask)), _mm_and_ps(v[2], abs_mask));
}

// ray_offset::unit_normal of 4 normals, without the check on p: the unit
// vectors, their integer steps (along's truncated int_scale·n) and the lanes
// whose g can be made unit (ok). All of it depends on g alone.
struct Units4 {
    __m128 n[3];
    __m128i ulps[3];
    __m128 ok;
};

[[gnu::always_inline]] inline Units4 unit_normals4(const __m128* g_in, __m128 abs_mask) {
    Units4 u;
    u.ok = _mm_and_ps(_mm_and_ps(_mm_and_ps(finite4(_mm_and_ps(g_in[0], abs_mask)), finite4(_mm_and_ps(g_in[1], abs_mask))),
                                 finite4(_mm_and_ps(g_in[2], abs_mask))),
                      _mm_cmp_ps(largest_abs4(g_in, abs_mask), _mm_setzero_ps(), _CMP_GT_OQ));
    // A failed lane goes on with +Z.
    const __m128 g[3] = {_mm_and_ps(g_in[0], u.ok), _mm_and_ps(g_in[1], u.ok),
                         _mm_blendv_ps(_mm_set1_ps(1.0f), g_in[2], u.ok)};
    const __m256d m = _mm256_cvtps_pd(largest_abs4(g, abs_mask));
    __m256d w[3];
    for (int a = 0; a < 3; ++a) w[a] = _mm256_div_pd(_mm256_cvtps_pd(g[a]), m);
    const __m256d len = _mm256_sqrt_pd(_mm256_fmadd_pd(w[2], w[2], _mm256_fmadd_pd(w[1], w[1], _mm256_mul_pd(w[0], w[0]))));
    for (int a = 0; a < 3; ++a) {
        u.n[a] = _mm256_cvtpd_ps(_mm256_div_pd(w[a], len));
        u.ulps[a] = _mm_cvttps_epi32(_mm_mul_ps(_mm_set1_ps(ray_offset::int_scale), u.n[a]));
    }
    return u;
}

// The last normal made unit, in all 4 lanes: its bits and its Units4.
struct UnitCache {
    __m128i g[3];
    Units4 unit;
};

// Starts as g = +0 in every component, whose unit_normal is the failing
// lane's +Z (steps 0, 0, int_scale) with ok false: a true entry, so no
// "empty" flag is needed.
UnitCache zero_normal_cache() {
    UnitCache c;
    for (int a = 0; a < 3; ++a) {
        c.g[a] = _mm_setzero_si128();
        c.unit.n[a] = _mm_set1_ps(a == 2 ? 1.0f : 0.0f);
        c.unit.ulps[a] = _mm_set1_epi32(a == 2 ? static_cast<int>(ray_offset::int_scale) : 0);
    }
    c.unit.ok = _mm_setzero_ps();
    return c;
}

inline __m128 lane3(__m128 v) { return _mm_shuffle_ps(v, v, _MM_SHUFFLE(3, 3, 3, 3)); }
inline __m128i lane3(__m128i v) { return _mm_shuffle_epi32(v, _MM_SHUFFLE(3, 3, 3, 3)); }

// The unit normals of g (4 lanes): the cache's when every lane has the
// cached normal's bits (compared as integers: -0 is not +0, and a NaN is
// equal to its own bits), else made here, the cache then keeping lane 3's.
[[gnu::always_inline]] inline Units4 cached_units(const __m128* g, UnitCache& cache, __m128 abs_mask) {
    __m128i same = _mm_set1_epi32(-1);
    for (int a = 0; a < 3; ++a) same = _mm_and_si128(same, _mm_cmpeq_epi32(_mm_castps_si128(g[a]), cache.g[a]));
    if (_mm_movemask_ps(_mm_castsi128_ps(same)) == 0xf) return cache.unit;
    const Units4 u = unit_normals4(g, abs_mask);
    for (int a = 0; a < 3; ++a) {
        cache.g[a] = lane3(_mm_castps_si128(g[a]));
        cache.unit.n[a] = lane3(u.n[a]);
        cache.unit.ulps[a] = lane3(u.ulps[a]);
    }
    cache.unit.ok = lane3(u.ok);
    return u;
}

// One axis of ray_offset::along: p moved along the unit component n, whose
// step is ulps; abs_p is |p|. Two shortcuts hold on every lane whose result
// is kept: the step's sign comes from p's sign bit (psignd; that differs
// from "p < 0" only at ±0, which is in the band, and at NaN, where ok is
// false), and the clamp at 0 is left out (|p|'s bits + step < 0 needs |p|
// below 256 subnormal steps, in the band).
inline __m128 offset_axis(__m128 p, __m128 abs_p, __m128 n, __m128i ulps) {
    const __m128i bits = _mm_castps_si128(p);
    const __m128i sign = _mm_and_si128(bits, _mm_set1_epi32(static_cast<int>(0x80000000u)));
    const __m128i magnitude =
        _mm_min_epi32(_mm_add_epi32(_mm_castps_si128(abs_p), _mm_sign_epi32(ulps, bits)), _mm_set1_epi32(0x7f7fffff));
    const __m128 far = _mm_castsi128_ps(_mm_or_si128(sign, magnitude));
    const __m128 near = _mm_fmadd_ps(_mm_set1_ps(ray_offset::float_scale), n, p);
    return _mm_blendv_ps(far, near, _mm_cmp_ps(abs_p, _mm_set1_ps(ray_offset::origin_band), _CMP_LT_OQ));
}

// 4 points' origins: in[0..2] p's axes, in[3..5] g's, out[0..2] the origins.
[[gnu::always_inline]] inline void offset_group(const float* const* in, float* const* out, UnitCache& cache,
                                               __m128 abs_mask) {
    const __m128 p[3] = {_mm_loadu_ps(in[0]), _mm_loadu_ps(in[1]), _mm_loadu_ps(in[2])};
    const __m128 g[3] = {_mm_loadu_ps(in[3]), _mm_loadu_ps(in[4]), _mm_loadu_ps(in[5])};
    const Units4 u = cached_units(g, cache, abs_mask);
    const __m128 abs_p[3] = {_mm_and_ps(p[0], abs_mask), _mm_and_ps(p[1], abs_mask), _mm_and_ps(p[2], abs_mask)};
    const __m128 ok = _mm_and_ps(u.ok, _mm_and_ps(_mm_and_ps(finite4(abs_p[0]), finite4(abs_p[1])), finite4(abs_p[2])));
    for (int a = 0; a < 3; ++a)
        _mm_storeu_ps(out[a], _mm_blendv_ps(p[a], offset_axis(p[a], abs_p[a], u.n[a], u.ulps[a]), ok));
}

// The last r (1..3) points of the block from position k, as one group
// padded with copies of the last point (their lanes are not stored).
void offset_tail(int k, int r, const float* const* in, float* const* out, UnitCache& cache, __m128 abs_mask) {
    float lanes_in[6][4], lanes_out[3][4];
    for (int a = 0; a < 6; ++a)
        for (int i = 0; i < 4; ++i) lanes_in[a][i] = in[a][k + std::min(i, r - 1)];
    const float* const group_in[6] = {lanes_in[0], lanes_in[1], lanes_in[2], lanes_in[3], lanes_in[4], lanes_in[5]};
    float* const group_out[3] = {lanes_out[0], lanes_out[1], lanes_out[2]};
    offset_group(group_in, group_out, cache, abs_mask);
    for (int a = 0; a < 3; ++a)
        for (int i = 0; i < r; ++i) out[a][k + i] = lanes_out[a][i];
}

}  // namespace

void offset_ray_origins(int n, const float* px, const float* py, const float* pz, const float* gx, const float* gy,
                        const float* gz, float* ox, float* oy, float* oz) {
    const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    UnitCache cache = zero_normal_cache();
    int k = 0;
    for (; k + 4 <= n; k += 4) {
        const float* const group_in[6] = {px + k, py + k, pz + k, gx + k, gy + k, gz + k};
        float* const group_out[3] = {ox + k, oy + k, oz + k};
        offset_group(group_in, group_out, cache, abs_mask);
    }
    if (k == n) return;
    const float* const in[6] = {px, py, pz, gx, gy, gz};
    float* const out[3] = {ox, oy, oz};
    offset_tail(k, n - k, in, out, cache, abs_mask);
}

#else

void offset_ray_origins(int n, const float* px, const float* py, const float* pz, const float* gx, const float* gy,
                        const float* gz, float* ox, float* oy, float* oz) {
    for (int k = 0; k < n; ++k) {
        const glm::vec3 o = ray_offset::offset({px[k], py[k], pz[k]}, {gx[k], gy[k], gz[k]});
        ox[k] = o.x, oy[k] = o.y, oz[k] = o.z;
    }
}

#endif

}  // namespace shadelab
