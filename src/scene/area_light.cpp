// area_light.cpp — area lights: geometry, sampling, sample weights, irradiance.
//
// Everything is computed in double: squares and cross products of any finite
// float fit a double, so huge and tiny scenes neither overflow nor underflow.
#include "scene/area_light.hpp"
#include "scene/light_sample_lane.hpp"
#include "base/basics.hpp"
#include "base/orthonormal_basis.hpp"
#include "base/polygon_clip.hpp"

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <numbers>

namespace shadelab {

namespace {

using glm::dvec3;
constexpr double pi = std::numbers::pi;

// Below this area 1/area would not fit a float: the light is degenerate.
constexpr double min_area = 1.0 / double(FLT_MAX);

// Sides of the polygons that stand in for a disk straddling the horizon.
constexpr int disk_polygon_sides = 4096;


// The light's geometry in double: unit emitting normal and area, or !ok.
struct Shape {
    bool ok = false;
    double area = 0;
    dvec3 normal{0, 0, 1};
};

Shape shape_of(const AreaLight& light) {
    Shape s;
    if (light.shape == AreaShape::disk) {
        const dvec3 n(light.normal);
        const double len = glm::length(n), r = light.radius;
        if (!(len > 0) || !std::isfinite(len) || !all_finite(dvec3(light.center))) return s;
        s.normal = n / len;
        s.area = pi * r * r;
        s.ok = r > 0 && std::isfinite(s.area) && s.area >= min_area;
        return s;
    }
    const dvec3 c = glm::cross(dvec3(light.edge1), dvec3(light.edge2));
    const double len = glm::length(c);
    if (!(len > 0) || !std::isfinite(len) || !all_finite(dvec3(light.corner))) return s;
    s.normal = c / len;
    s.area = light.shape == AreaShape::rect ? len : 0.5 * len;
    s.ok = s.area >= min_area;
    return s;
}

int64_t isqrt(int64_t n) {
    int64_t s = int64_t(std::sqrt(double(n)));
    while (s * s > n) --s;
    while ((s + 1) * (s + 1) <= n) ++s;
    return s;
}

// Row layout of stratified_sample (see the header): `rows` rows, the first
// `extra` of them with cols+1 cells, the others with cols.
struct RowLayout {
    int64_t rows, cols, extra;
};

RowLayout row_layout(int64_t n) {
    const int64_t s = isqrt(n);
    for (int64_t d = s; d >= 1 && 2 * d * d >= n; --d)
        if (n % d == 0) return {d, n / d, 0};
    return {s, n / s, n % s};
}

// Lambert's polygon irradiance formula (Lambert 1760, Photometria), one edge: Θ (n_r · Γ) with Θ the
// angle between the directions a and b (atan2 form: accurate also for tiny
// angles, where acos loses half the digits) and Γ = normalize(a × b).
double lambert_edge(const dvec3& a, const dvec3& b, const dvec3& n_r) {
    const double la = glm::length(a), lb = glm::length(b);
    if (!(la > 0) || !(lb > 0)) return 0;
    const dvec3 ua = a / la, ub = b / lb;
    const dvec3 c = glm::cross(ua, ub);
    const double s = glm::length(c);
    if (!(s > 0)) return 0;
    return std::atan2(s, glm::dot(ua, ub)) * (glm::dot(n_r, c) / s);
}

// Sums lambert_edge over a closed polygon given vertex by vertex (relative
// to the receiver point), without storing it.
class LambertSum {
public:
    explicit LambertSum(const dvec3& n_r) : n_(n_r) {}
    void add(const dvec3& q) {
        if (count_++ == 0) first_ = q;
        else sum_ += lambert_edge(prev_, q, n_);
        prev_ = q;
    }
    double close() const { return count_ > 1 ? sum_ + lambert_edge(prev_, first_, n_) : 0.0; }

private:
    dvec3 n_, first_{0}, prev_{0};
    double sum_ = 0;
    int count_ = 0;
};

// The light's polygon clipped against the receiver's horizon, the half
// space n·q >= 0 (Sutherland & Hodgman 1974, base/polygon_clip.hpp),
// streamed straight into the Lambert sum.
auto horizon_clip(const dvec3& n_r, LambertSum& sum) {
    const auto height = [n_r](const dvec3& q) { return glm::dot(n_r, q); };
    const auto cut = [](const dvec3& in, const dvec3& out, double t) { return in + (out - in) * t; };
    const auto keep = [&sum](const dvec3& q) { sum.add(q); };
    return HalfSpaceClip<dvec3, decltype(height), decltype(cut), decltype(keep)>(height, cut, keep);
}

// The sign of the side of the light's plane p is on, or 0 when p sees no
// emission (in the plane, or behind a one-sided light).
double emitting_side(const AreaLight& light, const Shape& s, const dvec3& on_light, const dvec3& p) {
    const double h = glm::dot(s.normal, p - on_light);
    if (h == 0 || !std::isfinite(h) || (!light.two_sided && h < 0)) return 0;
    return h > 0 ? 1.0 : -1.0;
}

// E/Le from the clipped-polygon sum: a polygon wound counter-clockwise about
// the normal pointing to p gives a negative sum, hence -side.
double polygon_factor(double side, double sum) { return std::max(0.0, -side * 0.5 * sum); }

// E/Le of a rect or triangle.
double polygon_irradiance(const AreaLight& light, const Shape& s, const dvec3& p, const dvec3& n_r) {
    const dvec3 c(light.corner), e1(light.edge1), e2(light.edge2);
    const double side = emitting_side(light, s, c, p);
    if (side == 0) return 0;
    LambertSum sum(n_r);
    auto clip = horizon_clip(n_r, sum);
    clip.add(c - p);
    clip.add(c + e1 - p);
    if (light.shape == AreaShape::rect) clip.add(c + e1 + e2 - p);
    clip.add(c + e2 - p);
    clip.close();
    return polygon_factor(side, sum.close());
}

// E/Le of the regular n-gon with circumradius rho inscribed in the disk's
// plane (centre c relative to p), clipped against the horizon.
double disk_polygon(const dvec3& c_rel, const dvec3& t, const dvec3& b, double rho, double side, const dvec3& n_r) {
    LambertSum sum(n_r);
    auto clip = horizon_clip(n_r, sum);
    for (int k = 0; k < disk_polygon_sides; ++k) {
        const double phi = 2 * pi * k / disk_polygon_sides;
        clip.add(c_rel + rho * (std::cos(phi) * t + std::sin(phi) * b));
    }
    clip.close();
    return polygon_factor(side, sum.close());
}

// Differential element to a disk (Howell's catalogue), at height h above the
// disk's plane and radial offset a from its axis, radius r (any common unit):
// the element parallel to the disk (F_par) and perpendicular to it, facing
// the axis (F_perp). Written without cancellation:
// D = sqrt((h²+a²+r²)² - 4a²r²) = sqrt((h²+(a-r)²)(h²+(a+r)²)),
// F_par = r²(D + h² + r² - a²) / (D(D+S)), F_perp = 2ahr² / (D(D+S)), S = h²+a²+r².
void disk_form_factors(double h, double a, double r, double& f_par, double& f_perp) {
    const double m = std::max({h, a, r});
    h /= m, a /= m, r /= m;  // scale-free: keeps every square in range
    const double h2 = h * h, a2 = a * a, r2 = r * r;
    const double S = h2 + a2 + r2;
    const double D = std::sqrt((h2 + (a - r) * (a - r)) * (h2 + (a + r) * (a + r)));
    const double num = a2 <= h2 + r2 ? D + h2 + r2 - a2 : 4 * a2 * h2 / (D + a2 - h2 - r2);
    const double den = D * (D + S);
    f_par = r2 * num / den;
    f_perp = 2 * a * h * r2 / den;
}

// E/Le of a disk.
double disk_irradiance(const AreaLight& light, const Shape& s, const dvec3& p, const dvec3& n_r) {
    const dvec3 c(light.center);
    const double side = emitting_side(light, s, c, p);
    if (side == 0) return 0;
    const double r = light.radius;
    const dvec3 w = p - c;
    // Height of the disk's centre above the receiver's tangent plane, and
    // how far the rim reaches up and down from there.
    const double centre_up = -glm::dot(n_r, w);
    const double cos_nn = glm::dot(n_r, s.normal);
    const double reach = r * std::sqrt(std::max(0.0, 1 - cos_nn * cos_nn));
    if (centre_up + reach <= 0) return 0;  // wholly below the horizon
    if (centre_up - reach >= 0) {
        // Wholly above: E = Le·n_r·Φ with Φ = ∫ ω dω the disk's irradiance vector.
        const double h = glm::dot(s.normal, w);
        const dvec3 radial = w - h * s.normal;
        const double a = glm::length(radial);
        double f_par, f_perp;
        disk_form_factors(std::abs(h), a, r, f_par, f_perp);
        dvec3 phi = -side * f_par * s.normal;
        if (a > 0) phi -= f_perp * (radial / a);
        return std::max(0.0, pi * glm::dot(n_r, phi));
    }
    dvec3 t, b;
    orthonormal_basis(s.normal, t, b);
    const double inner = disk_polygon(c - p, t, b, r, side, n_r);
    const double outer = disk_polygon(c - p, t, b, r / std::cos(pi / disk_polygon_sides), side, n_r);
    return 0.5 * (inner + outer);
}

// The receiver normal as a unit double vector, or false.
bool unit_receiver(glm::vec3 n_r, dvec3& out) {
    const dvec3 n(n_r);
    const double len = glm::length(n);
    if (!(len > 0) || !std::isfinite(len)) return false;
    out = n / len;
    return true;
}

bool finite_radiance(const AreaLight& light) { return all_finite(dvec3(light.radiance)); }

// Le·f, clamped to the float range (a huge radiance must not become Inf).
glm::vec3 scaled_radiance(const AreaLight& light, double f) {
    const dvec3 e = dvec3(light.radiance) * f;
    return glm::vec3(glm::clamp(e, dvec3(-FLT_MAX), dvec3(FLT_MAX)));
}

}  // namespace

float light_area(const AreaLight& light) {
    const Shape s = shape_of(light);
    return s.ok ? float(std::min(s.area, double(FLT_MAX))) : 0.0f;
}

glm::vec3 light_normal(const AreaLight& light) { return glm::vec3(shape_of(light).normal); }

PreparedLight prepare_light(const AreaLight& light) {
    const Shape s = shape_of(light);
    PreparedLight p;
    p.shape = light.shape;
    p.two_sided = light.two_sided;
    p.normal = glm::vec3(s.normal);
    const bool disk = light.shape == AreaShape::disk;
    if (!s.ok) {
        const glm::vec3 anchor = disk ? light.center : light.corner;
        p.origin = all_finite(dvec3(anchor)) ? dvec3(anchor) : dvec3(0);
        return p;
    }
    p.ok = true;
    p.pdf_area = float(1.0 / std::min(s.area, double(FLT_MAX)));
    if (disk) {
        dvec3 t, bt;
        orthonormal_basis(s.normal, t, bt);
        p.origin = dvec3(light.center);
        p.a = double(light.radius) * t, p.b = double(light.radius) * bt;
    } else {
        p.origin = dvec3(light.corner);
        p.a = dvec3(light.edge1), p.b = dvec3(light.edge2);
    }
    return p;
}

LightSample sample_light(const PreparedLight& light, float u1, float u2) {
    if (!light.ok) return {glm::vec3(light.origin), light.normal, 0.0f};
    glm::vec3 y;
    if (light.shape == AreaShape::disk) y = lane::point_on_light<AreaShape::disk>(light.origin, light.a, light.b, u1, u2);
    else if (light.shape == AreaShape::rect) y = lane::point_on_light<AreaShape::rect>(light.origin, light.a, light.b, u1, u2);
    else y = lane::point_on_light<AreaShape::triangle>(light.origin, light.a, light.b, u1, u2);
    return {y, light.normal, light.pdf_area};
}

LightSample sample_light(const AreaLight& light, float u1, float u2) {
    return sample_light(prepare_light(light), u1, u2);
}

StrataLayout strata_layout(int n) {
    const int64_t count = std::max(n, 1);
    const RowLayout L = row_layout(count);
    return {count, L.rows, L.cols, L.extra};
}

glm::vec2 stratified_sample(int i, int n, uint32_t seed) { return stratified_sample(strata_layout(n), i, seed); }

namespace {

using lane::Stratum;

Stratum stratum_of(const StrataLayout& L, int i) {
    const int64_t count = L.count;
    const int64_t idx = ((int64_t(i) % count) + count) % count;
    const int64_t wide = L.extra * (L.cols + 1);  // cells in the rows with cols+1 cells
    int64_t start, cells;
    if (idx < wide) {
        cells = L.cols + 1;
        start = idx / cells * cells;
    } else {
        cells = L.cols;
        start = wide + (idx - wide) / cells * cells;
    }
    return {idx, count, start, cells, idx - start};
}

}  // namespace

glm::vec2 stratified_sample(const StrataLayout& L, int i, uint32_t seed) {
    const Stratum s = stratum_of(L, i);
    return lane::jittered(s, lane::jitter_hashes(sample_sequence(seed), s.idx));
}

float sample_weight(const PreparedLight& light, const LightSample& s, glm::vec3 p, int n) {
    return light.two_sided ? lane::sample_weight<true, double>(s.pdf_area, n, s.normal, s.position, p)
                           : lane::sample_weight<false, double>(s.pdf_area, n, s.normal, s.position, p);
}

float sample_weight(const AreaLight& light, const LightSample& s, glm::vec3 p, int n) {
    PreparedLight sided;  // only two_sided is read
    sided.two_sided = light.two_sided;
    return sample_weight(sided, s, p, n);
}

glm::vec3 estimate_irradiance(const AreaLight& light, glm::vec3 p, glm::vec3 n_r, int N, uint32_t seed) {
    dvec3 nr;
    if (N < 1 || !all_finite(dvec3(p)) || !unit_receiver(n_r, nr) || !finite_radiance(light)) return glm::vec3(0);
    double sum = 0;
    for (int i = 0; i < N; ++i) {
        const glm::vec2 u = stratified_sample(i, N, seed);
        const LightSample s = sample_light(light, u.x, u.y);
        const double g = sample_weight(light, s, p, N);
        if (g == 0) continue;
        const dvec3 d = dvec3(s.position) - dvec3(p);
        const double r = glm::length(d);
        sum += g * std::max(0.0, glm::dot(nr, d) / r);  // Lambert's cosine law at the receiver
    }
    return scaled_radiance(light, sum);
}

glm::vec3 irradiance_closed_form(const AreaLight& light, glm::vec3 p, glm::vec3 n_r) {
    dvec3 nr;
    const Shape s = shape_of(light);
    if (!s.ok || !all_finite(dvec3(p)) || !unit_receiver(n_r, nr) || !finite_radiance(light)) return glm::vec3(0);
    const double f = light.shape == AreaShape::disk ? disk_irradiance(light, s, dvec3(p), nr)
                                                    : polygon_irradiance(light, s, dvec3(p), nr);
    return scaled_radiance(light, f);
}

}  // namespace shadelab

namespace shadelab {

namespace {

// How a span's jitter is computed: jittered<false>, jittered<true> (power-of-
// two strata), or jittered_in_int_lanes (its bits, for up to 128 of them).
enum class Jitter { general, pow2, int_lanes };

template <Jitter J>
[[gnu::always_inline]] inline glm::vec2 jitter(const Stratum& s, lane::JitterHashes hash) {
    if constexpr (J == Jitter::int_lanes) return lane::jittered_in_int_lanes(s, hash);
    return lane::jittered<J == Jitter::pow2>(s, hash);
}

// The span loop for one shape: once per point the jitter, the point on the
// light and its weight, through the lane functions in float (the double
// reference's formulas, light_sample_lane.hpp); no call, no branch but
// selects, so g++ vectorises it 8 points wide (rect, triangle). The light's
// corner and edges are floats already (a disk's basis is rounded once here).
// The arrays are distinct SoA slots (__restrict: no run-time alias checks).
// The weights of a span's points (the soft row's path: the kernel does
// not weigh them there). Inlined into each span loop, as it was before the
// aligned loop shared it.
template <bool TwoSided>
[[gnu::always_inline]] inline void weigh_span(const PreparedLight& light, int samples, int n, const float* __restrict px, const float* __restrict py,
                const float* __restrict pz, const float* __restrict sx, const float* __restrict sy,
                const float* __restrict sz, float* __restrict weight) {
    const float pdf = light.pdf_area;
    const glm::vec3 normal = light.normal;
    for (int k = 0; k < n; ++k) {
        const glm::vec3 y(sx[k], sy[k], sz[k]);
        weight[k] = lane::sample_weight<TwoSided, float>(pdf, samples, normal, y, glm::vec3(px[k], py[k], pz[k]));
    }
}

template <AreaShape S, bool TwoSided, Jitter J>
void sample_span(const PreparedLight& light, const Stratum& stratum, int samples, int n, const uint32_t* __restrict sequences,
                 const float* __restrict px, const float* __restrict py, const float* __restrict pz,
                 float* __restrict sx, float* __restrict sy, float* __restrict sz, float* __restrict weight) {
    const glm::vec3 origin(light.origin), ea(light.a), eb(light.b);
    const Stratum st = stratum;
    const uint32_t key = lane::rotated_key(uint32_t(st.idx));
    for (int k = 0; k < n; ++k) {
        const glm::vec2 u = jitter<J>(st, lane::jitter_hashes_of_span(sequences[k], key));
        const glm::vec3 y = lane::point_on_light<S, float>(origin, ea, eb, u.x, u.y);
        sx[k] = y.x, sy[k] = y.y, sz[k] = y.z;
    }
    if (weight == nullptr) return;  // points only: the caller weighs them (sample_weight_of)
    weigh_span<TwoSided>(light, samples, n, px, py, pz, sx, sy, sz, weight);
}

// A rect whose edges lie along two different axes (ea only on axis a, eb
// only on axis b), finite, with no origin coordinate -0. Then on_plane's
// fma(t, eb[c], fma(s, ea[c], o[c])) is fma(s, ea[a], o[a]) on axis a,
// fma(t, eb[b], o[b]) on b and o[c] on the third, bit for bit: for s, t in
// [0,1) a product by ±0 is ±0, and x + (±0) = x for every finite x but -0
// (an fma's sum is -0 only when both its terms are, which a non--0 origin
// rules out). 4 of the 6 fmas per point saved, and with int-lane jitter
// its 2 scales (exact_fold). Test AreaLightSpan.AlignedRectIsOnPlane.
struct AlignedRect {
    bool ok = false;
    int a = 0, b = 0, c = 0;
};

AlignedRect aligned_rect(const PreparedLight& light) {
    const glm::vec3 origin(light.origin), ea(light.a), eb(light.b);
    AlignedRect r;
    int along_a = 0, along_b = 0;
    bool finite = true, minus_zero = false;
    for (int c = 0; c < 3; ++c) {
        finite = finite && std::isfinite(origin[c]) && std::isfinite(ea[c]) && std::isfinite(eb[c]);
        minus_zero = minus_zero || (origin[c] == 0.0f && std::signbit(origin[c]));
        if (ea[c] != 0.0f) r.a = c, ++along_a;
        if (eb[c] != 0.0f) r.b = c, ++along_b;
    }
    r.c = 3 - r.a - r.b;
    r.ok = light.shape == AreaShape::rect && finite && !minus_zero && along_a == 1 && along_b == 1 && r.a != r.b;
    return r;
}

// fma(vx'·scale, e, o) = fma(vx', e·scale, o) when e·scale is exact, i.e.
// normal (a power-of-two scale of the aligned rect's edge lengths).
bool exact_fold(const PreparedLight& light, const Stratum& stratum) {
    const AlignedRect axes = aligned_rect(light);
    const glm::vec2 scale = lane::int_lane_scales(stratum);
    const float da = float(light.a[axes.a]) * scale.x, db = float(light.b[axes.b]) * scale.y;
    return std::abs(da) >= FLT_MIN && std::abs(db) >= FLT_MIN;
}

template <bool TwoSided, Jitter J>
void sample_aligned_rect_span(const PreparedLight& light, const Stratum& stratum, int samples, int n,
                              const uint32_t* __restrict sequences, const float* __restrict px,
                              const float* __restrict py, const float* __restrict pz, float* __restrict sx,
                              float* __restrict sy, float* __restrict sz, float* __restrict weight) {
    const AlignedRect axes = aligned_rect(light);
    float* const out[3] = {sx, sy, sz};
    float* __restrict out_a = out[axes.a];
    float* __restrict out_b = out[axes.b];
    float* __restrict out_c = out[axes.c];
    const glm::vec3 origin(light.origin), ea(light.a), eb(light.b);
    const float oa = origin[axes.a], ob = origin[axes.b], oc = origin[axes.c];
    const Stratum st = stratum;
    // int lanes: the jitter's power-of-two scales folded into the edges
    // (exact_fold: both products normal, so exact).
    const glm::vec2 scale = J == Jitter::int_lanes ? lane::int_lane_scales(st) : glm::vec2(1.0f);
    const float da = ea[axes.a] * scale.x, db = eb[axes.b] * scale.y;
    const uint32_t key = lane::rotated_key(uint32_t(st.idx));
    for (int k = 0; k < n; ++k) {
        const lane::JitterHashes hash = lane::jitter_hashes_of_span(sequences[k], key);
        glm::vec2 u;
        if constexpr (J == Jitter::int_lanes) u = lane::unscaled_in_int_lanes(st, hash);
        else u = jitter<J>(st, hash);
        out_a[k] = std::fma(u.x, da, oa), out_b[k] = std::fma(u.y, db, ob), out_c[k] = oc;
    }
    if (weight == nullptr) return;
    weigh_span<TwoSided>(light, samples, n, px, py, pz, sx, sy, sz, weight);
}

using Span = decltype(&sample_span<AreaShape::rect, false, Jitter::general>);

template <AreaShape S, bool TwoSided>
Span pick_jitter(Jitter j) {
    if (j == Jitter::int_lanes) return sample_span<S, TwoSided, Jitter::int_lanes>;
    return j == Jitter::pow2 ? sample_span<S, TwoSided, Jitter::pow2> : sample_span<S, TwoSided, Jitter::general>;
}

template <bool TwoSided>
Span pick_aligned_jitter(Jitter j) {
    if (j == Jitter::int_lanes) return sample_aligned_rect_span<TwoSided, Jitter::int_lanes>;
    return j == Jitter::pow2 ? sample_aligned_rect_span<TwoSided, Jitter::pow2>
                             : sample_aligned_rect_span<TwoSided, Jitter::general>;
}

Span pick_aligned(bool two_sided, Jitter j) {
    return two_sided ? pick_aligned_jitter<true>(j) : pick_aligned_jitter<false>(j);
}

// The span loop specialised for the light (shape, sidedness) and the strata
// (the jitter's arithmetic), picked once per span.
template <AreaShape S>
Span pick_span(AreaShape shape, bool two_sided, Jitter j) {
    if constexpr (S == AreaShape::rect) {
        if (shape == AreaShape::disk) return pick_span<AreaShape::disk>(shape, two_sided, j);
        if (shape == AreaShape::triangle) return pick_span<AreaShape::triangle>(shape, two_sided, j);
    }
    return two_sided ? pick_jitter<S, true>(j) : pick_jitter<S, false>(j);
}

}  // namespace

void sample_light_span(const PreparedLight& light, const StrataLayout& layout, int i, int n, const uint32_t* sequences,
                       const float* px, const float* py, const float* pz, float* sx, float* sy, float* sz,
                       float* weight) {
    const Stratum stratum = stratum_of(layout, i);
    const int samples = static_cast<int>(layout.count);
    if (!light.ok) {  // sample_light's degenerate sample: the anchor, weight 0
        const glm::vec3 y(light.origin);
        for (int k = 0; k < n; ++k) sx[k] = y.x, sy[k] = y.y, sz[k] = y.z;
        if (weight != nullptr) std::fill(weight, weight + n, 0.0f);
        return;
    }
    const bool pow2 = lane::power_of_two(stratum.cells) && lane::power_of_two(stratum.count);
    const Jitter j = lane::jitter_in_int_lanes(stratum) ? Jitter::int_lanes : pow2 ? Jitter::pow2 : Jitter::general;
    const bool aligned = aligned_rect(light).ok && (j != Jitter::int_lanes || exact_fold(light, stratum));
    const Span span = aligned ? pick_aligned(light.two_sided, j)
                                             : pick_span<AreaShape::rect>(light.shape, light.two_sided, j);
    span(light, stratum, samples, n, sequences, px, py, pz, sx, sy, sz, weight);
}

}  // namespace shadelab
