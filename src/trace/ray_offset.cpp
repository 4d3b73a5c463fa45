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
// conversion, the bit steps and the fma of the near-origin offset. Intrinsics
// are never contracted or reassociated, so lane for lane the bits are the
// scalar form's (BvhOffset test). The last n % 4 points take the scalar form,
// and so do all of them in a build for an instruction set without AVX2 and
// FMA (`make ARCH=x86-64`): the same bits, only slower.
#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define SHADELAB_OFFSET_AVX2 1
#endif

#include "trace/bvh.hpp"
#include "trace/ray_offset.hpp"

namespace shadelab {

#ifdef SHADELAB_OFFSET_AVX2
namespace {

// |x| <= FLT_MAX lane by lane (false for NaN and ±Inf).
inline __m128 finite4(__m128 x, __m128 abs_mask) {
    return _mm_cmp_ps(_mm_and_ps(x, abs_mask), _mm_set1_ps(FLT_MAX), _CMP_LE_OQ);
}

// One axis of ray_offset::offset: p moved along the unit component n.
inline __m128 offset_axis(__m128 p, __m128 n, __m128 abs_mask) {
    const __m128i ulps = _mm_cvttps_epi32(_mm_mul_ps(_mm_set1_ps(ray_offset::int_scale), n));
    const __m128i bits = _mm_castps_si128(p);
    const __m128i sign = _mm_and_si128(bits, _mm_set1_epi32(static_cast<int>(0x80000000u)));
    const __m128i negative = _mm_castps_si128(_mm_cmp_ps(p, _mm_setzero_ps(), _CMP_LT_OQ));
    const __m128i step = _mm_blendv_epi8(ulps, _mm_sub_epi32(_mm_setzero_si128(), ulps), negative);
    __m128i magnitude = _mm_add_epi32(_mm_and_si128(bits, _mm_set1_epi32(0x7fffffff)), step);
    magnitude = _mm_min_epi32(_mm_max_epi32(magnitude, _mm_setzero_si128()), _mm_set1_epi32(0x7f7fffff));
    const __m128 far = _mm_castsi128_ps(_mm_or_si128(sign, magnitude));
    const __m128 near = _mm_fmadd_ps(_mm_set1_ps(ray_offset::float_scale), n, p);
    const __m128 in_band = _mm_cmp_ps(_mm_and_ps(p, abs_mask), _mm_set1_ps(ray_offset::origin_band), _CMP_LT_OQ);
    return _mm_blendv_ps(far, near, in_band);
}

}  // namespace
#endif

void offset_ray_origins(int n, const float* px, const float* py, const float* pz, const float* gx, const float* gy,
                        const float* gz, float* ox, float* oy, float* oz) {
    int k = 0;
#ifdef SHADELAB_OFFSET_AVX2
    const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    for (; k + 4 <= n; k += 4) {
        const __m128 p[3] = {_mm_loadu_ps(px + k), _mm_loadu_ps(py + k), _mm_loadu_ps(pz + k)};
        __m128 g[3] = {_mm_loadu_ps(gx + k), _mm_loadu_ps(gy + k), _mm_loadu_ps(gz + k)};
        const __m128 largest = _mm_max_ps(_mm_max_ps(_mm_and_ps(g[0], abs_mask), _mm_and_ps(g[1], abs_mask)),
                                          _mm_and_ps(g[2], abs_mask));
        const __m128 unit_ok = _mm_and_ps(
            _mm_and_ps(_mm_and_ps(finite4(g[0], abs_mask), finite4(g[1], abs_mask)), finite4(g[2], abs_mask)),
            _mm_cmp_ps(largest, _mm_setzero_ps(), _CMP_GT_OQ));
        const __m128 ok = _mm_and_ps(
            unit_ok, _mm_and_ps(_mm_and_ps(finite4(p[0], abs_mask), finite4(p[1], abs_mask)), finite4(p[2], abs_mask)));
        g[0] = _mm_and_ps(g[0], unit_ok), g[1] = _mm_and_ps(g[1], unit_ok);  // a failed lane: +Z
        g[2] = _mm_blendv_ps(_mm_set1_ps(1.0f), g[2], unit_ok);
        const __m256d m = _mm256_cvtps_pd(_mm_max_ps(_mm_max_ps(_mm_and_ps(g[0], abs_mask), _mm_and_ps(g[1], abs_mask)),
                                                     _mm_and_ps(g[2], abs_mask)));
        __m256d w[3];
        for (int a = 0; a < 3; ++a) w[a] = _mm256_div_pd(_mm256_cvtps_pd(g[a]), m);
        const __m256d len2 = _mm256_fmadd_pd(w[2], w[2], _mm256_fmadd_pd(w[1], w[1], _mm256_mul_pd(w[0], w[0])));
        const __m256d len = _mm256_sqrt_pd(len2);
        float* out[3] = {ox + k, oy + k, oz + k};
        for (int a = 0; a < 3; ++a) {
            const __m128 unit = _mm256_cvtpd_ps(_mm256_div_pd(w[a], len));
            _mm_storeu_ps(out[a], _mm_blendv_ps(p[a], offset_axis(p[a], unit, abs_mask), ok));
        }
    }
#endif
    for (; k < n; ++k) {
        const glm::vec3 o = ray_offset::offset({px[k], py[k], pz[k]}, {gx[k], gy[k], gz[k]});
        ox[k] = o.x, oy[k] = o.y, oz[k] = o.z;
    }
}

}  // namespace shadelab
