// area_light.hpp — area lights: geometry, sampling, sample weights, irradiance.
//
// Units. Each element dA of an area light with (uniform, Lambertian) radiance
// Le acts as a point light of intensity Le·cosθ_light·dA, so a diffuse
// receiver sees Kd·E with E = ∫ Le cosθ_receiver dω the irradiance. A light
// shrunk to a point tends to a point light of intensity Le·A seen head-on.
//
// Degenerate lights (zero or non-finite area — edge1 ∥ edge2, radius <= 0, a
// zero disk normal, NaN coordinates — or non-finite radiance) contribute 0
// everywhere; nothing here returns NaN or Inf.
#pragma once
#include <bit>
#include <cstdint>

#include <glm/glm.hpp>

#include "shadelab/scene.hpp"

namespace shadelab {

// Area in world units². Computed in double; 0 for a degenerate light, and
// also below 1/FLT_MAX (so 1/area always fits a float); clamped to FLT_MAX.
float light_area(const AreaLight& light);

// Unit emitting normal (see AreaLight::two_sided). +Z for a light whose
// normal is undefined (degenerate), never NaN.
glm::vec3 light_normal(const AreaLight& light);

// A point on the light, its unit normal, and the density by area it was drawn
// with. pdf_area == 0 marks a degenerate light: such samples weigh 0.
struct LightSample {
    glm::vec3 position;
    glm::vec3 normal;
    float pdf_area;  // 1/area for uniform sampling
};

// Uniform by area from (u1, u2) in [0,1)²: rect bilinear; disk through the
// Shirley–Chiu concentric map; triangle through the sqrt parametrisation.
LightSample sample_light(const AreaLight& light, float u1, float u2);

// What sampling needs of a light that does not change from sample to sample
// (its area, normal, pdf and, for a disk, its tangent basis), worked out
// once: the renderer prepares each light once per span and draws millions
// of samples from it. The AreaLight overloads prepare and then sample.
struct PreparedLight {
    AreaShape shape = AreaShape::rect;
    bool ok = false;           // false: degenerate, every sample weighs 0
    bool two_sided = false;
    glm::dvec3 origin{0.0};    // rect/triangle: corner; disk: centre
    glm::dvec3 a{0.0}, b{0.0}; // rect/triangle: the edges; disk: the tangent basis times the radius
    glm::vec3 normal{0.0f, 0.0f, 1.0f};
    float pdf_area = 0.0f;
};
PreparedLight prepare_light(const AreaLight& light);
LightSample sample_light(const PreparedLight& light, float u1, float u2);

// Stratified 2-D sample i of n in [0,1)², jittered by hash_seed(seed, i, ·).
// Strata all have area 1/n, so the sample mean stays unbiased:
// - rows = the largest divisor of n with rows <= sqrt(n) when n/rows <= 2*rows
//   (an exact cols×rows grid, cols = n/rows: n = 16 → 4×4, 8 → 4×2, 12 → 4×3);
//   otherwise rows = floor(sqrt(n)) and the n cells are dealt out as evenly as
//   possible: the first n % rows rows hold ceil(n/rows) cells, the others
//   floor(n/rows) (n = 7 → rows of 4 and 3);
// - a row of c cells has height c/n, rows stack from y = 0 in order, and its
//   cells have width 1/c; sample i is the i-th cell counting row by row.
// i is taken modulo n; n < 1 counts as 1.
glm::vec2 stratified_sample(int i, int n, uint32_t seed);

// The layout of n strata (as above), worked out once for many samples;
// stratified_sample(i, n, seed) is stratified_sample(strata_layout(n), i, seed).
struct StrataLayout {
    int64_t count = 1, rows = 1, cols = 1, extra = 0;
};
StrataLayout strata_layout(int n);
glm::vec2 stratified_sample(const StrataLayout& layout, int i, uint32_t seed);

// MurmurHash3 (x86_32) of the three words (Appleby 2011, MurmurHash3): a
// well-mixed seed for per-pixel, per-light sample sequences. Images are
// reproducible and independent of the thread count when seeds depend only on
// (pixel x, pixel y, light / bounce). Inline: the span loops that seed and
// jitter every point (light_sample_lane.hpp) vectorise it. Written as its
// steps (murmur3_block for each 32-bit block, seed 0, then murmur3_final) so
// that a caller hashing many word triples that start with the same word can
// mix that word once (sample_sequence).
// A block is rotl(h ^ murmur3_key(k), 13), then murmur3_step. In parts so
// that the span loop can use rotl(a ^ b, 13) = rotl(a, 13) ^ rotl(b, 13)
// (rotation is linear over xor): its keys and sequences come pre-rotated
// (span_sequence, light_sample_lane.hpp's jitter_hashes_of_span).
constexpr uint32_t murmur3_key(uint32_t k) { return std::rotl(k * 0xcc9e2d51u, 15) * 0x1b873593u; }
constexpr uint32_t murmur3_step(uint32_t rotated) { return rotated * 5 + 0xe6546b64u; }
inline uint32_t murmur3_block(uint32_t h, uint32_t k) { return murmur3_step(std::rotl(h ^ murmur3_key(k), 13)); }

// The length (12 bytes: three blocks) and fmix32.
inline uint32_t murmur3_final(uint32_t h) {
    h ^= 12u;
    h ^= h >> 16;
    h *= 0x85ebca6bu;
    h ^= h >> 13;
    h *= 0xc2b2ae35u;
    h ^= h >> 16;
    return h;
}

inline uint32_t hash_seed(uint32_t a, uint32_t b, uint32_t c) {
    return murmur3_final(murmur3_block(murmur3_block(murmur3_block(0u, a), b), c));
}

// hash_seed(seed, ·, ·) with its first block mixed: hash_seed(seed, b, c) is
// murmur3_final(murmur3_block(murmur3_block(sample_sequence(seed), b), c)).
// The jitter of a point's samples hashes (seed, sample, axis) for every
// sample; its first block is mixed once per point and light instead.
inline uint32_t sample_sequence(uint32_t seed) { return murmur3_block(0u, seed); }

// The sequence as sample_light_span takes it: rotl(sample_sequence(seed), 13),
// the rotation of the next block's rotl(sequence ^ key, 13) done once per
// point and light, not once per sample (3 vector operations per 8 points).
inline uint32_t span_sequence(uint32_t seed) { return std::rotl(sample_sequence(seed), 13); }

// The seed of area light `light`'s sample sequence at a shaded point (its
// strata's jitter, stratified_sample): one definition for every place that
// draws those samples (surfaces in direct_light.cpp, media in
// medium_lights.hpp), so they all see the very same samples.
inline uint32_t area_light_sample_seed(uint32_t point_seed, uint32_t light) {
    return hash_seed(point_seed, light, 0x5eed);
}

// The weight of one of n samples at receiver point p:
//   G = cosθ_light / r² / pdf_area / n,
// cosθ_light = max(0, n_l·(p - y)/r) (|·| when two_sided), r = |p - y|, so
// Σ Le·G·cosθ_receiver over the n samples estimates E. Bound: a sample
// stands for a patch of area 1/(pdf_area·n) and G is its solid angle, which
// cannot exceed the hemisphere, so G is capped at 2π (this only matters
// closer to the sample than about the patch size). r = 0 (p is the sample
// point, on the light's surface where the light is seen edge-on), n < 1 and
// pdf_area <= 0 give 0.
float sample_weight(const AreaLight& light, const LightSample& s, glm::vec3 p, int n);
float sample_weight(const PreparedLight& light, const LightSample& s, glm::vec3 p, int n);

// Sample i of `layout` (layout.count samples in all) for n receiver points
// at once, one sequence each (sequences[k] = span_sequence(seed of point
// k), made once for all samples): sx/sy/sz get the points on the light and
// weight the sample_weight of each. The same jitter, bit for bit, as n calls
// of stratified_sample(layout, i, seed of point k); the point and the weight are the float instantiation
// of the formulas sample_light and sample_weight compute in double
// (light_sample_lane.hpp), within a few float ulps of them (the weight to
// 1e-5 of the head-on weight min(2π, 1/(r²·pdf·n)), the point to 4 ulps of
// the light's extent). The stratum is found and the shape picked once for
// the span, and the loop over points is vectorised 8 wide (rect and
// triangle lights; a disk's cos/sin stay scalar). The renderer's hot loop.
// weight == nullptr: the points only (for a caller that computes the
// weights with its own arithmetic, the same formula: the traced path's
// fused kernel, shade/sampled_light.hpp); a degenerate light still gets
// its anchor as every point.
void sample_light_span(const PreparedLight& light, const StrataLayout& layout, int i, int n, const uint32_t* sequences,
                       const float* px, const float* py, const float* pz, float* sx, float* sy, float* sz,
                       float* weight);

// Monte Carlo estimate of E at p (unit receiver normal n_r; the receiver is
// one-sided: light below its tangent plane counts 0) from N stratified
// samples: Le · Σ G·max(0, cosθ_receiver). Not shadowed.
glm::vec3 estimate_irradiance(const AreaLight& light, glm::vec3 p, glm::vec3 n_r, int N, uint32_t seed);

// Closed-form E at p (receiver normal n_r; one-sided receiver), unshadowed.
// rect, triangle: Lambert's polygon formula on the polygon clipped against
//   the receiver's tangent plane — exact for every p (up to rounding).
// disk: exact (the irradiance vector of a disk from the differential-element
//   form factors to a parallel and to a perpendicular disk, Howell's catalogue)
//   whenever the whole disk is above the receiver's tangent plane, which covers
//   every parallel-plane configuration; a disk straddling the tangent plane
//   goes through the clipped polygon formula on the inscribed and the
//   circumscribed 4096-gon: E lies between the two (irradiance grows with the
//   emitting set) and their mean is returned, off by at most half their gap
//   (the rim sliver, relative width (π/4096)²/2 ≈ 3e-7).
// A point in the light's plane gets 0 (the light is seen edge-on) — also on
// the light itself, where E jumps to π·Le just in front.
glm::vec3 irradiance_closed_form(const AreaLight& light, glm::vec3 p, glm::vec3 n_r);

}  // namespace shadelab
