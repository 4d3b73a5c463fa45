// test_area_light.cpp — area light sampling, weights and irradiance against
// independent references (analytic form factors, point-light limit, Monte Carlo).
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <vector>

#include "scene/area_light.hpp"
#include "scene/light_sample_lane.hpp"
#include "shadelab/geometry.hpp"
#include "trace/bvh_area.hpp"

namespace shadelab {
namespace {

constexpr double pi = std::numbers::pi;

// Unit square light at height 1 facing down (-Z) towards the origin, centred on the axis.
AreaLight square_down(float side = 1.0f, float height = 1.0f) {
    AreaLight l;
    l.shape = AreaShape::rect;
    l.corner = {-side / 2, side / 2, height};
    l.edge1 = {side, 0, 0};
    l.edge2 = {0, -side, 0};  // edge1 × edge2 = -Z
    return l;
}

AreaLight disk_down(float radius, float height) {
    AreaLight l;
    l.shape = AreaShape::disk;
    l.center = {0, 0, height};
    l.normal = {0, 0, -1};
    l.radius = radius;
    return l;
}

AreaLight triangle_down() {
    AreaLight l;
    l.shape = AreaShape::triangle;
    l.corner = {-0.4f, -0.3f, 1.2f};
    l.edge1 = {0, 0.9f, 0};
    l.edge2 = {0.8f, 0.1f, 0};  // edge1 × edge2 = -Z
    return l;
}

// Howell's catalogue: differential element parallel to a w×l rectangle at
// distance d, below one of its corners.
double rect_corner_form_factor(double w, double l, double d) {
    const double X = w / d, Y = l / d;
    const double sx = std::sqrt(1 + X * X), sy = std::sqrt(1 + Y * Y);
    return (X / sx * std::atan(Y / sx) + Y / sy * std::atan(X / sy)) / (2 * pi);
}

double rel_err(double got, double want) { return std::abs(got - want) / std::abs(want); }

// Least-squares slope of log(err) against log(n).
double loglog_slope(const std::vector<double>& n, const std::vector<double>& err) {
    double mx = 0, my = 0;
    for (size_t i = 0; i < n.size(); ++i) mx += std::log(n[i]), my += std::log(err[i]);
    mx /= double(n.size()), my /= double(n.size());
    double sxy = 0, sxx = 0;
    for (size_t i = 0; i < n.size(); ++i) {
        const double dx = std::log(n[i]) - mx;
        sxy += dx * (std::log(err[i]) - my);
        sxx += dx * dx;
    }
    return sxy / sxx;
}

bool finite3(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// ---------------------------------------------------------------- geometry

TEST(AreaLightGeometry, AreaAndNormal) {
    AreaLight r = square_down(2.0f);
    EXPECT_FLOAT_EQ(light_area(r), 4.0f);
    EXPECT_EQ(light_normal(r), glm::vec3(0, 0, -1));

    AreaLight t = triangle_down();
    const glm::vec3 c = glm::cross(t.edge1, t.edge2);
    EXPECT_NEAR(light_area(t), 0.5f * glm::length(c), 1e-6);
    EXPECT_NEAR(glm::length(light_normal(t) - glm::normalize(c)), 0.0f, 1e-6);

    AreaLight d = disk_down(0.5f, 1.0f);
    d.normal = {0, 0, -7};  // need not be unit
    EXPECT_NEAR(light_area(d), pi * 0.25, 1e-6);
    EXPECT_EQ(light_normal(d), glm::vec3(0, 0, -1));
}

TEST(AreaLightGeometry, DegenerateLightsContributeNothing) {
    AreaLight par = square_down();
    par.edge2 = 3.0f * par.edge1;  // edge1 ∥ edge2
    AreaLight tri = triangle_down();
    tri.edge2 = glm::vec3(0);
    AreaLight zero_r = disk_down(0.0f, 1.0f);
    AreaLight neg_r = disk_down(-1.0f, 1.0f);
    AreaLight no_normal = disk_down(1.0f, 1.0f);
    no_normal.normal = glm::vec3(0);
    AreaLight nan_corner = square_down();
    nan_corner.corner.x = std::numeric_limits<float>::quiet_NaN();
    for (const AreaLight& l : {par, tri, zero_r, neg_r, no_normal, nan_corner}) {
        EXPECT_EQ(light_area(l), 0.0f);
        const glm::vec3 n = light_normal(l);
        EXPECT_TRUE(finite3(n));
        EXPECT_NEAR(glm::length(n), 1.0f, 1e-6);
        const LightSample s = sample_light(l, 0.3f, 0.6f);
        EXPECT_TRUE(finite3(s.position));
        EXPECT_EQ(s.pdf_area, 0.0f);
        EXPECT_EQ(sample_weight(l, s, {0.1f, 0.2f, 0}, 4), 0.0f);
        EXPECT_EQ(estimate_irradiance(l, {0.1f, 0.2f, 0}, {0, 0, 1}, 16, 1), glm::vec3(0));
        EXPECT_EQ(irradiance_closed_form(l, {0.1f, 0.2f, 0}, {0, 0, 1}), glm::vec3(0));
    }
}

// ---------------------------------------------------------------- sampling

// An orthonormal basis of the plane normal to n, built independently of the code under test.
void test_basis(glm::dvec3 n, glm::dvec3& u, glm::dvec3& v) {
    n = glm::normalize(n);
    u = glm::normalize(glm::dvec3(1, 0, 0) - n.x * n);
    if (std::abs(n.x) > 0.9) u = glm::normalize(glm::dvec3(0, 1, 0) - n.y * n);
    v = glm::cross(n, u);
}

AreaLight tilted_rect() {
    AreaLight l;
    l.corner = {1, -2, 0.5f};
    l.edge1 = glm::vec3(2, 1, 0) * 0.7f;
    l.edge2 = glm::vec3(-1, 2, 3) * 0.4f;  // orthogonal to edge1
    return l;
}

AreaLight tilted_disk() {
    AreaLight l;
    l.shape = AreaShape::disk;
    l.center = {1, 2, 3};
    l.normal = {1, 1, 1};
    l.radius = 1.5f;
    return l;
}

AreaLight tilted_triangle() {
    AreaLight l;
    l.shape = AreaShape::triangle;
    l.corner = {-1, 0, 2};
    l.edge1 = {2, 0.5f, -1};
    l.edge2 = {0.3f, 1.7f, 0.4f};
    return l;
}

// Coordinates (s, t) of y in corner + s*edge1 + t*edge2, and the distance off the plane.
glm::dvec3 plane_coords(const AreaLight& l, glm::vec3 y) {
    const glm::dvec3 e1(l.edge1), e2(l.edge2), q = glm::dvec3(y) - glm::dvec3(l.corner);
    const double a = glm::dot(e1, e1), b = glm::dot(e1, e2), c = glm::dot(e2, e2);
    const double p = glm::dot(q, e1), r = glm::dot(q, e2), det = a * c - b * b;
    const double s = (p * c - r * b) / det, t = (r * a - p * b) / det;
    return {s, t, glm::length(q - s * e1 - t * e2)};
}

constexpr int kUniformSamples = 200000;

double chi_square_threshold(int bins) {
    const double dof = bins - 1;
    return dof + 6 * std::sqrt(2 * dof);  // ~6σ above the χ² mean
}

double chi_square(const std::vector<int>& count, const std::vector<double>& expected) {
    double chi = 0;
    for (size_t i = 0; i < count.size(); ++i) chi += (count[i] - expected[i]) * (count[i] - expected[i]) / expected[i];
    return chi;
}

TEST(AreaLightSampling, RectOnLightUniform) {
    const AreaLight l = tilted_rect();
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> U(0.0f, 1.0f);
    constexpr int K = 10;
    std::vector<int> count(K * K, 0);
    glm::dvec3 mean(0);
    for (int i = 0; i < kUniformSamples; ++i) {
        const LightSample s = sample_light(l, U(rng), U(rng));
        const glm::dvec3 st = plane_coords(l, s.position);
        ASSERT_GE(st.x, -1e-6);
        ASSERT_LE(st.x, 1 + 1e-6);
        ASSERT_GE(st.y, -1e-6);
        ASSERT_LE(st.y, 1 + 1e-6);
        ASSERT_LT(st.z, 1e-5);
        ASSERT_EQ(s.normal, light_normal(l));
        ASSERT_FLOAT_EQ(s.pdf_area, 1.0f / light_area(l));
        count[std::min(K - 1, int(st.x * K)) * K + std::min(K - 1, int(st.y * K))]++;
        mean += glm::dvec3(s.position);
    }
    mean /= double(kUniformSamples);
    const glm::dvec3 centre = glm::dvec3(l.corner) + 0.5 * glm::dvec3(l.edge1 + l.edge2);
    EXPECT_LT(glm::length(mean - centre), 0.01);
    const std::vector<double> expected(K * K, double(kUniformSamples) / (K * K));
    EXPECT_LT(chi_square(count, expected), chi_square_threshold(K * K));
}

TEST(AreaLightSampling, TriangleOnLightUniform) {
    const AreaLight l = tilted_triangle();
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> U(0.0f, 1.0f);
    // A K×K grid over the (b1, b2) square: cells below the diagonal lie wholly in
    // the triangle, cells on it are cut exactly in half by b1 + b2 = 1.
    constexpr int K = 10;
    std::vector<int> count(K * K, 0);
    glm::dvec3 mean(0);
    for (int i = 0; i < kUniformSamples; ++i) {
        const LightSample s = sample_light(l, U(rng), U(rng));
        const glm::dvec3 b = plane_coords(l, s.position);
        ASSERT_GE(b.x, -1e-6);
        ASSERT_GE(b.y, -1e-6);
        ASSERT_LE(b.x + b.y, 1 + 1e-6);
        ASSERT_LT(b.z, 1e-5);
        ASSERT_FLOAT_EQ(s.pdf_area, 1.0f / light_area(l));
        int bi = std::min(K - 1, int(b.x * K)), bj = std::min(K - 1, int(b.y * K));
        if (bi + bj > K - 1) bj = K - 1 - bi;  // rounding just past the diagonal
        count[bi * K + bj]++;
        mean += glm::dvec3(s.position);
    }
    mean /= double(kUniformSamples);
    const glm::dvec3 centroid = glm::dvec3(l.corner) + glm::dvec3(l.edge1 + l.edge2) / 3.0;
    EXPECT_LT(glm::length(mean - centroid), 0.01);
    std::vector<int> c;
    std::vector<double> e;
    for (int i = 0; i < K; ++i)
        for (int j = 0; j + i <= K - 1; ++j) {
            c.push_back(count[i * K + j]);
            const double area = (i + j == K - 1 ? 0.5 : 1.0) / (K * K);
            e.push_back(kUniformSamples * area / 0.5);
        }
    EXPECT_LT(chi_square(c, e), chi_square_threshold(int(c.size())));
}

TEST(AreaLightSampling, DiskOnLightUniform) {
    const AreaLight l = tilted_disk();
    glm::dvec3 u, v;
    test_basis(glm::dvec3(l.normal), u, v);
    const glm::dvec3 n = glm::normalize(glm::dvec3(l.normal));
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> U(0.0f, 1.0f);
    // Equal-area bins: K rings (r² uniform) × M sectors.
    constexpr int K = 8, M = 12;
    std::vector<int> count(K * M, 0);
    glm::dvec3 mean(0);
    for (int i = 0; i < kUniformSamples; ++i) {
        const LightSample s = sample_light(l, U(rng), U(rng));
        const glm::dvec3 q = glm::dvec3(s.position) - glm::dvec3(l.center);
        ASSERT_LT(std::abs(glm::dot(q, n)), 1e-5);
        const double rr = glm::dot(q, q) / (double(l.radius) * l.radius);
        ASSERT_LE(rr, 1 + 1e-5);
        ASSERT_FLOAT_EQ(s.pdf_area, 1.0f / light_area(l));
        const double ang = std::atan2(glm::dot(q, v), glm::dot(q, u)) + pi;
        count[std::min(K - 1, int(rr * K)) * M + std::min(M - 1, int(ang / (2 * pi) * M))]++;
        mean += glm::dvec3(s.position);
    }
    mean /= double(kUniformSamples);
    EXPECT_LT(glm::length(mean - glm::dvec3(l.center)), 0.01);
    const std::vector<double> expected(K * M, double(kUniformSamples) / (K * M));
    EXPECT_LT(chi_square(count, expected), chi_square_threshold(K * M));
}

// ---------------------------------------------------------------- stratification

// The documented layout, rebuilt from the header's words: cells per row.
std::vector<int> documented_rows(int n) {
    int largest = 1;
    for (int d = 1; d * d <= n; ++d)
        if (n % d == 0) largest = d;
    if (n / largest <= 2 * largest) return std::vector<int>(largest, n / largest);
    const int rows = int(std::floor(std::sqrt(double(n))));
    std::vector<int> cells(rows, n / rows);
    for (int j = 0; j < n % rows; ++j) cells[j]++;
    return cells;
}

TEST(AreaLightStratified, OneSamplePerStratum) {
    std::vector<int> ns;
    for (int n = 1; n <= 300; ++n) ns.push_back(n);
    for (int n : {1023, 1024, 1031, 4096, 10007}) ns.push_back(n);
    for (int n : ns) {
        const std::vector<int> cells = documented_rows(n);
        std::vector<int> seen(n, 0);
        for (int i = 0; i < n; ++i) {
            const glm::vec2 u = stratified_sample(i, n, 1234u + uint32_t(n));
            ASSERT_GE(u.x, 0.0f);
            ASSERT_LT(u.x, 1.0f);
            ASSERT_GE(u.y, 0.0f);
            ASSERT_LT(u.y, 1.0f);
            // Row: start/n <= y < (start + cells)/n, compared exactly in double.
            int start = 0, id = -1;
            for (int c : cells) {
                if (double(u.y) * n < start + c) {
                    ASSERT_GE(double(u.y) * n, start);
                    id = start + int(std::floor(double(u.x) * c));
                    break;
                }
                start += c;
            }
            ASSERT_GE(id, 0) << "n=" << n << " i=" << i;
            ASSERT_EQ(id, i) << "n=" << n;  // sample i is the i-th cell
            seen[id]++;
        }
        for (int k = 0; k < n; ++k) ASSERT_EQ(seen[k], 1) << "n=" << n << " stratum " << k;
    }
}

TEST(AreaLightStratified, ExactGridForProducts) {
    struct Grid { int n, sx, sy; };
    for (Grid g : {Grid{16, 4, 4}, Grid{8, 4, 2}, Grid{12, 4, 3}, Grid{1024, 32, 32}, Grid{6, 3, 2}}) {
        std::set<std::pair<int, int>> cells;
        for (int i = 0; i < g.n; ++i) {
            const glm::vec2 u = stratified_sample(i, g.n, 99u);
            cells.insert({int(u.x * g.sx), int(u.y * g.sy)});
        }
        EXPECT_EQ(int(cells.size()), g.n) << g.n;
    }
}

// Equal-area strata keep the sample mean unbiased for any n (a layout with
// unequal strata would bias this integral).
TEST(AreaLightStratified, UnbiasedForAnyN) {
    auto f = [](glm::vec2 u) { return double(u.x) * u.x * u.y; };  // ∫∫ = 1/6
    constexpr int kSeeds = 4000;
    for (int n : {3, 5, 7, 11, 13, 22, 50}) {
        double sum = 0, sum2 = 0;
        for (int s = 0; s < kSeeds; ++s) {
            double est = 0;
            for (int i = 0; i < n; ++i) est += f(stratified_sample(i, n, hash_seed(uint32_t(s), 5, 0)));
            est /= n;
            sum += est, sum2 += est * est;
        }
        const double mean = sum / kSeeds, sd = std::sqrt(std::max(0.0, sum2 / kSeeds - mean * mean));
        EXPECT_NEAR(mean, 1.0 / 6.0, 6 * sd / std::sqrt(double(kSeeds)) + 1e-9) << "n=" << n;
    }
}

TEST(AreaLightStratified, DeterministicAndSeeded) {
    int differ = 0;
    for (int i = 0; i < 64; ++i) {
        EXPECT_EQ(stratified_sample(i, 64, 42u), stratified_sample(i, 64, 42u));
        if (stratified_sample(i, 64, 42u) != stratified_sample(i, 64, 43u)) ++differ;
    }
    EXPECT_EQ(differ, 64);
    EXPECT_EQ(stratified_sample(70, 64, 1u), stratified_sample(6, 64, 1u));  // i modulo n
    EXPECT_EQ(stratified_sample(-1, 64, 1u), stratified_sample(63, 64, 1u));
    const glm::vec2 u = stratified_sample(0, 0, 1u);  // n < 1 counts as 1
    EXPECT_TRUE(u.x >= 0 && u.x < 1 && u.y >= 0 && u.y < 1);
}

// Surfaces (direct_light.cpp) and media (medium_lights.hpp) draw an area
// light's samples from this one seed; its value is pinned, since the golden
// images of area-lit scenes depend on every bit of it.
TEST(AreaLightHash, SampleSeedIsThePinnedHash) {
    for (uint32_t p : {0u, 1u, 77u, 0xffffffffu})
        for (uint32_t l : {0u, 3u}) EXPECT_EQ(area_light_sample_seed(p, l), hash_seed(p, l, 0x5eed));
    EXPECT_NE(area_light_sample_seed(1, 0), area_light_sample_seed(1, 1));
}

TEST(AreaLightHash, DeterministicAndMixing) {
    EXPECT_EQ(hash_seed(1, 2, 3), hash_seed(1, 2, 3));
    EXPECT_NE(hash_seed(1, 2, 3), hash_seed(3, 2, 1));
    EXPECT_NE(hash_seed(0, 0, 0), hash_seed(0, 0, 1));
    // No collisions over a 64×64 pixel grid × 4 lights.
    std::set<uint32_t> seen;
    for (uint32_t x = 0; x < 64; ++x)
        for (uint32_t y = 0; y < 64; ++y)
            for (uint32_t l = 0; l < 4; ++l) seen.insert(hash_seed(x, y, l));
    EXPECT_EQ(seen.size(), 64u * 64u * 4u);
    // Avalanche: flipping any input bit flips each output bit about half the time.
    std::mt19937 rng(3);
    constexpr int kTrials = 2000;
    std::vector<int> flips(96 * 32, 0);
    double total = 0;
    for (int t = 0; t < kTrials; ++t) {
        const uint32_t w[3] = {uint32_t(rng()), uint32_t(rng()), uint32_t(rng())};
        const uint32_t h = hash_seed(w[0], w[1], w[2]);
        for (int bit = 0; bit < 96; ++bit) {
            uint32_t v[3] = {w[0], w[1], w[2]};
            v[bit / 32] ^= 1u << (bit % 32);
            const uint32_t d = h ^ hash_seed(v[0], v[1], v[2]);
            total += std::popcount(d);
            for (int o = 0; o < 32; ++o) flips[bit * 32 + o] += (d >> o) & 1u;
        }
    }
    EXPECT_NEAR(total / (kTrials * 96.0), 16.0, 0.25);
    for (int f : flips) {
        EXPECT_GT(f, 0.4 * kTrials);
        EXPECT_LT(f, 0.6 * kTrials);
    }
}

// ---------------------------------------------------------------- weights

TEST(AreaLightWeight, MatchesDefinitionAndBound) {
    const AreaLight l = square_down(2.0f, 1.0f);
    const LightSample s = sample_light(l, 0.75f, 0.25f);  // (0.5, 0.5, 1)
    const glm::vec3 p(0.1f, -0.2f, 0.0f);
    const glm::dvec3 d = glm::dvec3(p) - glm::dvec3(s.position);
    const double r2 = glm::dot(d, d), cos_l = -d.z / std::sqrt(r2);
    EXPECT_NEAR(sample_weight(l, s, p, 8), cos_l / r2 / (1.0 / 4.0) / 8, 1e-6);
    // Behind a one-sided light: 0; two-sided: the mirror value.
    const glm::vec3 behind(p.x, p.y, 2.0f);
    EXPECT_EQ(sample_weight(l, s, behind, 8), 0.0f);
    AreaLight two = l;
    two.two_sided = true;
    EXPECT_NEAR(sample_weight(two, s, behind, 8), sample_weight(l, s, p, 8), 1e-6);
    // r = 0 and r -> 0: finite, capped at 2π.
    EXPECT_EQ(sample_weight(l, s, s.position, 1), 0.0f);
    const AreaLight low = square_down(2.0f, 0.0f);  // in z = 0, where 1e-20 is representable
    const LightSample s0 = sample_light(low, 0.75f, 0.25f);
    const float w = sample_weight(low, s0, s0.position + glm::vec3(0, 0, -1e-20f), 1);
    EXPECT_TRUE(std::isfinite(w));
    EXPECT_NEAR(w, 2 * pi, 1e-5);
    EXPECT_EQ(sample_weight(l, s, p, 0), 0.0f);
}

// ---------------------------------------------------------------- closed forms

TEST(AreaLightClosedForm, RectHeadOnAgainstHowell) {
    for (double d : {0.05, 0.5, 1.0, 3.0, 20.0}) {
        // Below a corner of a 2×1 rectangle.
        AreaLight l;
        l.corner = {0, 0, float(d)};
        l.edge1 = {0, 1, 0};
        l.edge2 = {2, 0, 0};  // edge1 × edge2 = -Z
        l.radiance = glm::vec3(1.5f);
        const double want_corner = 1.5 * pi * rect_corner_form_factor(2, 1, d);
        EXPECT_LT(rel_err(irradiance_closed_form(l, {0, 0, 0}, {0, 0, 1}).x, want_corner), 1e-5) << d;
        // Below the centre: four corner rectangles of 1×0.5.
        const double want_centre = 1.5 * pi * 4 * rect_corner_form_factor(1, 0.5, d);
        EXPECT_LT(rel_err(irradiance_closed_form(l, {1, 0.5f, 0}, {0, 0, 1}).x, want_centre), 1e-5) << d;
    }
}

TEST(AreaLightClosedForm, DiskOnAxis) {
    for (double h : {0.01, 0.3, 1.0, 10.0, 1000.0})
        for (double R : {0.1, 1.0, 5.0}) {
            AreaLight l = disk_down(float(R), float(h));
            l.radiance = {2, 1, 0.5f};
            const glm::vec3 e = irradiance_closed_form(l, {0, 0, 0}, {0, 0, 1});
            const double want = pi * R * R / (h * h + R * R);  // E = Le·π·R²/(h²+R²)
            EXPECT_LT(rel_err(e.x, 2 * want), 1e-5) << h << " " << R;
            EXPECT_LT(rel_err(e.z, 0.5 * want), 1e-5) << h << " " << R;
        }
}

// Far away, any light is a point light of intensity Le·A·cosθ_light.
TEST(AreaLightClosedForm, FarAwayIsPointLight) {
    const glm::dvec3 p(0.3, -0.2, 0.1);
    const glm::dvec3 n_r = glm::normalize(glm::dvec3(0.2, 0.1, 1));
    for (const AreaLight& base : {tilted_rect(), tilted_disk(), tilted_triangle()}) {
        for (double dist : {200.0, 2000.0}) {
            AreaLight l = base;
            l.two_sided = true;
            const glm::dvec3 dir = glm::normalize(glm::dvec3(0.3, 0.4, 1));
            const glm::dvec3 shift = dist * dir;
            l.corner += glm::vec3(shift);
            l.center += glm::vec3(shift);
            // The light's centroid.
            const glm::dvec3 y = l.shape == AreaShape::disk ? glm::dvec3(l.center)
                               : l.shape == AreaShape::rect ? glm::dvec3(l.corner) + 0.5 * glm::dvec3(l.edge1 + l.edge2)
                                                            : glm::dvec3(l.corner) + glm::dvec3(l.edge1 + l.edge2) / 3.0;
            const glm::dvec3 d = y - p;
            const double r2 = glm::dot(d, d);
            const glm::dvec3 w = d / std::sqrt(r2);
            const double cos_l = std::abs(glm::dot(glm::dvec3(light_normal(l)), w));
            const double want = light_area(l) * cos_l * glm::dot(n_r, w) / r2;  // point light: I·cos/d²
            const double got = irradiance_closed_form(l, glm::vec3(p), glm::vec3(n_r)).x;
            EXPECT_LT(rel_err(got, want), 3e-4 * (200.0 / dist)) << int(l.shape) << " " << dist;
        }
    }
}

TEST(AreaLightClosedForm, TwoTrianglesTileTheRect) {
    const AreaLight r = tilted_rect();
    AreaLight t1 = r, t2 = r;
    t1.shape = t2.shape = AreaShape::triangle;
    t2.corner = r.corner + r.edge1 + r.edge2;
    t2.edge1 = -r.edge1;
    t2.edge2 = -r.edge2;
    const glm::vec3 n = light_normal(r);
    const glm::vec3 centre = r.corner + 0.5f * (r.edge1 + r.edge2);
    for (glm::vec3 p : {centre + 0.7f * n, centre + 3.0f * n + glm::vec3(1, 0, 0), centre + 0.2f * n + r.edge1}) {
        for (glm::vec3 nr : {-n, glm::normalize(-n + glm::vec3(0.5f, 0.2f, 0)), glm::normalize(glm::vec3(1, 1, 0))}) {
            const float whole = irradiance_closed_form(r, p, nr).x;
            const float parts = irradiance_closed_form(t1, p, nr).x + irradiance_closed_form(t2, p, nr).x;
            EXPECT_NEAR(parts, whole, 1e-5 * std::max(1.0f, whole));
        }
    }
}

// Lights partly below the receiver's horizon, against Monte Carlo (which needs no clipping).
TEST(AreaLightClosedForm, PartlyBelowHorizonMatchesMonteCarlo) {
    const glm::vec3 n_r = glm::normalize(glm::vec3(0.6f, 0.1f, 0.5f));
    const glm::vec3 p(0.1f, 0.05f, 0);
    AreaLight big = square_down(3.0f, 0.8f);
    AreaLight disk = disk_down(1.5f, 0.8f);
    AreaLight tri = triangle_down();
    tri.corner.x -= 0.5f;
    for (const AreaLight& l : {big, disk, tri}) {
        const double want = estimate_irradiance(l, p, n_r, 1 << 18, 17u).x;
        const double got = irradiance_closed_form(l, p, n_r).x;
        ASSERT_GT(want, 0.01);
        EXPECT_LT(rel_err(got, want), 5e-4) << int(l.shape);
        // And the receiver really does straddle: the unclipped light gives more.
        const double unclipped = estimate_irradiance(l, p, glm::vec3(0, 0, 1), 1 << 12, 3u).x;
        EXPECT_GT(std::abs(unclipped - got), 0.01);
    }
}

// The exact disk formula (irradiance vector) for general orientations.
TEST(AreaLightClosedForm, DiskAnyOrientationMatchesMonteCarlo) {
    AreaLight l = tilted_disk();
    const glm::vec3 n = light_normal(l);
    for (glm::vec3 p : {l.center + 2.0f * n + glm::vec3(0.7f, -0.3f, 0), l.center + 0.3f * n + glm::vec3(1.0f, -1.0f, 0)}) {
        // Receivers facing the disk's centre, tilted a little.
        const glm::vec3 n_r = glm::normalize(glm::normalize(l.center - p) + glm::vec3(0.1f, 0.05f, 0));
        const double want = estimate_irradiance(l, p, n_r, 1 << 18, 5u).x;
        EXPECT_LT(rel_err(irradiance_closed_form(l, p, n_r).x, want), 2e-4);
    }
    // Off-axis parallel planes.
    AreaLight d = disk_down(1.0f, 0.5f);
    for (float a : {0.5f, 1.0f, 2.0f}) {
        const glm::vec3 p(a, 0, 0);
        const double want = estimate_irradiance(d, p, {0, 0, 1}, 1 << 18, 6u).x;
        EXPECT_LT(rel_err(irradiance_closed_form(d, p, {0, 0, 1}).x, want), 2e-4) << a;
    }
}

// Where the disk's rim crosses the horizon the code switches from the exact
// formula to the polygons: the two must agree there.
TEST(AreaLightClosedForm, DiskContinuousAtMethodSwitch) {
    const AreaLight l = disk_down(1.0f, 1.0f);
    // Receiver tilted by α about x: the rim touches the horizon at α = 45°.
    for (double da : {-1e-4, -1e-6, 1e-6, 1e-4}) {
        const double a = pi / 4 + da;
        const glm::vec3 n_r(0, float(std::sin(a)), float(std::cos(a)));
        const glm::vec3 n_ref(0, float(std::sin(pi / 4)), float(std::cos(pi / 4)));
        const double e = irradiance_closed_form(l, {0, 0, 0}, n_r).x;
        const double e0 = irradiance_closed_form(l, {0, 0, 0}, n_ref).x;
        EXPECT_LT(rel_err(e, e0), 2e-4 * std::abs(da) / 1e-4 + 1e-6) << da;
    }
}

TEST(AreaLightClosedForm, OneSidedDarkBehindTwoSidedMirrored) {
    for (AreaLight l : {tilted_rect(), tilted_disk(), tilted_triangle()}) {
        const glm::vec3 n = light_normal(l);
        const glm::vec3 c = l.shape == AreaShape::disk ? l.center : l.corner + 0.3f * (l.edge1 + l.edge2);
        const glm::vec3 front = c + 1.5f * n, back = c - 1.5f * n;
        EXPECT_GT(irradiance_closed_form(l, front, -n).x, 0.1f);
        EXPECT_EQ(irradiance_closed_form(l, back, n).x, 0.0f);
        EXPECT_EQ(estimate_irradiance(l, back, n, 64, 1u).x, 0.0f);
        l.two_sided = true;
        EXPECT_NEAR(irradiance_closed_form(l, back, n).x, irradiance_closed_form(l, front, -n).x, 1e-6);
        EXPECT_NEAR(estimate_irradiance(l, back, n, 64, 1u).x, estimate_irradiance(l, front, -n, 64, 1u).x, 1e-5);
        // A receiver turned away sees nothing.
        EXPECT_EQ(irradiance_closed_form(l, front, n).x, 0.0f);
    }
}

// ---------------------------------------------------------------- Monte Carlo

TEST(AreaLightEstimate, ConvergesToClosedFormNearAndFar) {
    for (const AreaLight& base : {tilted_rect(), tilted_disk(), tilted_triangle()}) {
        const glm::vec3 n = light_normal(base);
        const glm::vec3 c = base.shape == AreaShape::disk ? base.center : base.corner + 0.4f * (base.edge1 + base.edge2);
        for (float dist : {0.2f, 1.0f, 50.0f}) {
            const glm::vec3 p = c + dist * n + glm::vec3(0.1f, 0.2f, 0);
            const glm::vec3 n_r = glm::normalize(-n + glm::vec3(0.2f, 0, 0.1f));
            const double want = irradiance_closed_form(base, p, n_r).x;
            ASSERT_GT(want, 0);
            EXPECT_LT(rel_err(estimate_irradiance(base, p, n_r, 1 << 16, 11u).x, want), 2e-3) << int(base.shape) << " " << dist;
        }
    }
}

// RMS error over seeds for N = 4..1024; stratification beats 1/√N.
double error_slope(const AreaLight& l, glm::vec3 p, glm::vec3 n_r) {
    const double want = irradiance_closed_form(l, p, n_r).x;
    std::vector<double> ns, errs;
    constexpr int kSeeds = 24;
    for (int N = 4; N <= 1024; N *= 2) {
        double se = 0;
        for (int s = 0; s < kSeeds; ++s) {
            const double e = estimate_irradiance(l, p, n_r, N, hash_seed(uint32_t(s), uint32_t(N), 7u)).x - want;
            se += e * e;
        }
        ns.push_back(N);
        errs.push_back(std::sqrt(se / kSeeds) / want);
    }
    return loglog_slope(ns, errs);
}

TEST(AreaLightEstimate, StratifiedErrorFallsFasterThanInverseSqrt) {
    const double rect = error_slope(square_down(1.0f, 1.0f), {0.3f, 0.2f, 0}, {0, 0, 1});
    const double disk = error_slope(disk_down(0.7f, 1.0f), {0.4f, 0.1f, 0}, {0, 0, 1});
    const double tri = error_slope(triangle_down(), {0.1f, 0.1f, 0}, {0, 0, 1});
    std::printf("[ measured ] RMS error log-log slope, N = 4..1024: rect %.3f, disk %.3f, triangle %.3f\n", rect, disk, tri);
    RecordProperty("slope_rect", std::to_string(rect));
    RecordProperty("slope_disk", std::to_string(disk));
    EXPECT_LT(rect, -0.6);
    EXPECT_LT(disk, -0.6);
    EXPECT_LT(tri, -0.6);
}

// ---------------------------------------------------------------- numerics

TEST(AreaLightNumerics, OnTheLightAndInItsPlane) {
    for (AreaLight l : {square_down(), disk_down(1.0f, 1.0f), triangle_down()}) {
        for (bool two : {false, true}) {
            l.two_sided = two;
            const glm::vec3 on = sample_light(l, 0.5f, 0.5f).position;          // r = 0 for that sample
            const glm::vec3 corner = l.shape == AreaShape::disk ? l.center : l.corner;  // a vertex / centre
            const glm::vec3 beside = corner + glm::vec3(5, 0, 0);                // in the plane, outside
            for (glm::vec3 p : {on, corner, beside}) {
                for (glm::vec3 n_r : {glm::vec3(0, 0, 1), glm::vec3(0, 0, -1), glm::vec3(1, 0, 0)}) {
                    const glm::vec3 e = irradiance_closed_form(l, p, n_r);
                    EXPECT_EQ(e, glm::vec3(0));  // in the plane: seen edge-on
                    EXPECT_TRUE(finite3(estimate_irradiance(l, p, n_r, 16, 2u)));
                }
            }
            // Just in front of the light's middle: nearly the whole hemisphere, E -> π·Le.
            const glm::vec3 n = light_normal(l);
            const glm::vec3 mid = l.shape == AreaShape::disk ? l.center : l.corner + 0.5f * (l.edge1 + l.edge2) * (l.shape == AreaShape::triangle ? 0.6f : 1.0f);
            const glm::vec3 e = irradiance_closed_form(l, mid + 1e-6f * n, -n);
            EXPECT_NEAR(e.x, pi, 1e-3);
            const glm::vec3 est = estimate_irradiance(l, mid + 1e-6f * n, -n, 64, 3u);
            EXPECT_TRUE(finite3(est));
            EXPECT_LE(est.x, 64 * 2 * pi);
        }
    }
}

// Irradiance is scale-invariant: scaling the whole configuration changes nothing.
TEST(AreaLightNumerics, HugeAndTinyScales) {
    const glm::vec3 p(0.2f, -0.1f, 0.0f);
    const glm::vec3 n_r = glm::normalize(glm::vec3(0.1f, 0.3f, 1.0f));
    for (const AreaLight& base : {square_down(1.0f, 0.7f), disk_down(0.8f, 0.6f), triangle_down()}) {
        const double e0 = irradiance_closed_form(base, p, n_r).x;
        const double m0 = estimate_irradiance(base, p, n_r, 256, 4u).x;
        ASSERT_GT(e0, 0);
        for (float s : {1e-18f, 1e-12f, 1e12f, 1e18f}) {
            AreaLight l = base;
            l.corner *= s, l.edge1 *= s, l.edge2 *= s, l.center *= s, l.radius *= s;
            EXPECT_LT(rel_err(irradiance_closed_form(l, s * p, n_r).x, e0), 1e-5) << int(l.shape) << " " << s;
            EXPECT_LT(rel_err(estimate_irradiance(l, s * p, n_r, 256, 4u).x, m0), 1e-4) << int(l.shape) << " " << s;
        }
    }
}

TEST(AreaLightNumerics, NonFiniteInputsGiveZero) {
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    const AreaLight l = square_down();
    for (glm::vec3 p : {glm::vec3(nan, 0, 0), glm::vec3(0, inf, 0)}) {
        EXPECT_EQ(irradiance_closed_form(l, p, {0, 0, 1}), glm::vec3(0));
        EXPECT_EQ(estimate_irradiance(l, p, {0, 0, 1}, 16, 1u), glm::vec3(0));
        EXPECT_EQ(sample_weight(l, sample_light(l, 0.5f, 0.5f), p, 4), 0.0f);
    }
    for (glm::vec3 n_r : {glm::vec3(0), glm::vec3(nan, 0, 1)}) {
        EXPECT_EQ(irradiance_closed_form(l, {0, 0, 0}, n_r), glm::vec3(0));
        EXPECT_EQ(estimate_irradiance(l, {0, 0, 0}, n_r, 16, 1u), glm::vec3(0));
    }
    AreaLight bright = l;
    bright.radiance = glm::vec3(std::numeric_limits<float>::max());
    EXPECT_TRUE(finite3(irradiance_closed_form(bright, {0, 0, 0}, {0, 0, 1})));
    EXPECT_TRUE(finite3(estimate_irradiance(bright, {0, 0, 0}, {0, 0, 1}, 16, 1u)));
    bright.radiance.y = nan;
    EXPECT_EQ(irradiance_closed_form(bright, {0, 0, 0}, {0, 0, 1}), glm::vec3(0));
}

// ---------------------------------------------------------------- the span loop

// Receivers for the span tests: random points around the lights, and
// points in a light's plane, huge, tiny and not finite; an odd count so the
// vector loop's remainder runs too.
std::vector<glm::vec3> span_receivers() {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::vector<glm::vec3> pts;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-3.0f, 3.0f);
    for (int k = 0; k < 41; ++k) pts.push_back({u(rng), u(rng), u(rng)});
    pts.push_back({0.1f, 0.1f, 1.0f});    // in a light's plane
    pts.push_back({0.0f, 0.0f, 3e30f});   // huge
    pts.push_back({1e-30f, 0.0f, 0.0f});  // tiny
    pts.push_back({nan, 0.0f, 0.0f});
    return pts;
}

std::vector<AreaLight> span_lights() {
    AreaLight flat = square_down();
    flat.edge2 = flat.edge1;  // zero area
    return {square_down(), disk_down(0.7f, 1.0f), triangle_down(), flat};
}

// Calls f(light, count, i, k, span point, span weight) for every light of
// span_lights (one- and two-sided), sample count, sample index and receiver.
template <class F>
void for_each_span_sample(const std::vector<glm::vec3>& pts, F&& f) {
    const int n = static_cast<int>(pts.size());
    std::vector<float> px, py, pz;
    std::vector<uint32_t> seeds, sequences;
    for (int k = 0; k < n; ++k) px.push_back(pts[k].x), py.push_back(pts[k].y), pz.push_back(pts[k].z);
    for (int k = 0; k < n; ++k) seeds.push_back(hash_seed(uint32_t(k), 3u, 9u));
    for (uint32_t seed : seeds) sequences.push_back(span_sequence(seed));
    for (AreaLight l : span_lights()) {
        for (bool two : {false, true}) {
            l.two_sided = two;
            const PreparedLight pl = prepare_light(l);
            for (int count : {1, 7, 8, 16, 128, 256}) {
                const StrataLayout layout = strata_layout(count);
                for (int i = 0; i < count; ++i) {
                    std::vector<float> sx(n), sy(n), sz(n), w(n);
                    sample_light_span(pl, layout, i, n, sequences.data(), px.data(), py.data(), pz.data(), sx.data(),
                                      sy.data(), sz.data(), w.data());
                    for (int k = 0; k < n; ++k) f(pl, count, i, k, seeds[k], glm::vec3(sx[k], sy[k], sz[k]), w[k]);
                }
            }
        }
    }
}

// The float instantiation of the lane formulas, one point at a time: what
// the span loop must compute in its vector lanes.
LightSample float_sample(const PreparedLight& pl, glm::vec2 u) {
    if (!pl.ok) return {glm::vec3(pl.origin), pl.normal, 0.0f};
    const glm::vec3 o(pl.origin), a(pl.a), b(pl.b);
    glm::vec3 y;
    if (pl.shape == AreaShape::disk) y = lane::point_on_light<AreaShape::disk, float>(o, a, b, u.x, u.y);
    else if (pl.shape == AreaShape::rect) y = lane::point_on_light<AreaShape::rect, float>(o, a, b, u.x, u.y);
    else y = lane::point_on_light<AreaShape::triangle, float>(o, a, b, u.x, u.y);
    return {y, pl.normal, pl.pdf_area};
}

float float_weight(const PreparedLight& pl, const LightSample& s, glm::vec3 p, int n) {
    return pl.two_sided ? lane::sample_weight<true, float>(s.pdf_area, n, s.normal, s.position, p)
                        : lane::sample_weight<false, float>(s.pdf_area, n, s.normal, s.position, p);
}

// The vectorised span loop is the float instantiation of the formulas, bit
// for bit: the jitter of stratified_sample (the double reference's, exact),
// point_on_light<S, float> and sample_weight<TwoSided, float>. Every shape,
// one- and two-sided, a degenerate light, receivers in front, behind, in
// the plane, far away, huge and not finite.
TEST(AreaLightSpan, LanesAreTheFloatFormulaBitForBit) {
    const std::vector<glm::vec3> pts = span_receivers();
    for_each_span_sample(pts, [&](const PreparedLight& pl, int count, int i, int k, uint32_t seed, glm::vec3 y,
                                  float w) {
        const LightSample ls = float_sample(pl, stratified_sample(i, count, seed));
        const float want = pl.ok ? float_weight(pl, ls, pts[k], count) : 0.0f;
        ASSERT_EQ(std::bit_cast<uint32_t>(w), std::bit_cast<uint32_t>(want))
            << int(pl.shape) << " " << pl.two_sided << " " << count << " " << i << " " << k;
        ASSERT_EQ(y, ls.position);
        ASSERT_TRUE(std::isfinite(w) && w >= 0.0f);
    });
}

// The span loop's short form for a rect along two axes (4 of on_plane's 6
// fmas are by ±0 and dropped) gives on_plane's points bit for bit, -0 and
// +0 told apart: edges along every pair of axes, negative edges, edges with
// -0 components, +0 origin coordinates, and origins with a -0 coordinate
// (where a product by +0 would turn -0 into +0: the full form is kept),
// and edges so short that folding the jitter's scales into them would
// round (subnormal: not folded).
TEST(AreaLightSpan, AlignedRectIsOnPlane) {
    const float mz = -0.0f;
    struct Rect {
        glm::vec3 corner, e1, e2;
    };
    const std::vector<Rect> rects = {
        {{-1, 3, -1}, {2, 0, 0}, {0, 0, 2}},      {{0, 3, 0}, {2, mz, 0}, {mz, 0, -2}},
        {{1, 0, -2}, {0, 0, 1.5f}, {0, -3, mz}},  {{mz, 3, -1}, {2, 0, 0}, {0, 0, 2}},
        {{0.5f, mz, 7}, {0, 1, 0}, {-0.25f, 0, 0}}, {{1e-30f, -2, 0}, {0, 1e30f, 0}, {mz, mz, 1e-30f}},
        {{mz, 3, -1}, {0, 2, 0}, {0, 0, 2}},      {{0, 1, 0}, {1.2345678e-33f, 0, 0}, {0, 0, -3.3e9f}}};
    const int n = 37;
    std::vector<float> px(n, 0.0f), py(n, 10.0f), pz(n, 0.0f), sx(n), sy(n), sz(n), w(n);
    std::vector<uint32_t> seeds, sequences;
    for (int k = 0; k < n; ++k) seeds.push_back(hash_seed(uint32_t(k), 5u, 2u));
    for (uint32_t seed : seeds) sequences.push_back(span_sequence(seed));
    const auto bits = [](glm::vec3 v) { return glm::uvec3(std::bit_cast<uint32_t>(v.x), std::bit_cast<uint32_t>(v.y),
                                                          std::bit_cast<uint32_t>(v.z)); };
    for (const Rect& r : rects) {
        AreaLight l;
        l.shape = AreaShape::rect;
        l.corner = r.corner, l.edge1 = r.e1, l.edge2 = r.e2;
        const PreparedLight pl = prepare_light(l);
        ASSERT_TRUE(pl.ok);
        for (int count : {1, 7, 16, 256}) {
            const StrataLayout layout = strata_layout(count);
            for (int i = 0; i < count; ++i) {
                sample_light_span(pl, layout, i, n, sequences.data(), px.data(), py.data(), pz.data(), sx.data(),
                                  sy.data(), sz.data(), w.data());
                for (int k = 0; k < n; ++k) {
                    const glm::vec2 u = stratified_sample(layout, i, seeds[size_t(k)]);
                    const glm::vec3 want = lane::point_on_light<AreaShape::rect, float>(
                        glm::vec3(pl.origin), glm::vec3(pl.a), glm::vec3(pl.b), u.x, u.y);
                    ASSERT_EQ(bits(glm::vec3(sx[size_t(k)], sy[size_t(k)], sz[size_t(k)])), bits(want))
                        << r.corner.x << " " << count << " " << i << " " << k;
                }
            }
        }
    }
}

// The float lanes against the double reference (sample_light, sample_weight:
// the scalar API, the same formulas in double). Stated tolerance: the point
// within 4 float ulps of the light's extent |origin| + |a| + |b|; the weight
// within 1e-5 of the head-on weight min(2π, 1/(r²·pdf·n)) at that distance
// (a grazing sample's cosine loses its relative digits, never more than
// that); zero where the reference is zero except within that bound.
TEST(AreaLightSpan, FloatLanesMatchTheDoubleReference) {
    const std::vector<glm::vec3> pts = span_receivers();
    double worst_w = 0, worst_p = 0;
    for_each_span_sample(pts, [&](const PreparedLight& pl, int count, int i, int k, uint32_t seed, glm::vec3 y,
                                  float w) {
        const glm::vec2 u = stratified_sample(i, count, seed);
        const LightSample ls = sample_light(pl, u.x, u.y);
        const double want = sample_weight(pl, ls, pts[k], count);
        const double extent = glm::length(pl.origin) + glm::length(pl.a) + glm::length(pl.b);
        const double dp = glm::length(glm::dvec3(y) - glm::dvec3(ls.position));
        ASSERT_LE(dp, 4 * FLT_EPSILON * extent) << int(pl.shape) << " " << count << " " << i << " " << k;
        const glm::dvec3 d = glm::dvec3(pts[k]) - glm::dvec3(ls.position);
        const double head_on = std::min(2 * pi, 1.0 / (glm::dot(d, d) * double(pl.pdf_area) * count));
        const double bound = pl.ok && std::isfinite(head_on) ? 1e-5 * head_on : 0.0;
        ASSERT_LE(std::abs(double(w) - want), bound)
            << int(pl.shape) << " " << pl.two_sided << " " << count << " " << i << " " << k << " " << w << " " << want;
        if (bound > 0) worst_w = std::max(worst_w, std::abs(double(w) - want) / head_on);
        if (extent > 0) worst_p = std::max(worst_p, dp / (FLT_EPSILON * extent));
    });
    std::printf("[ float lanes: weight within %.2g of head-on, point within %.2g ulps of the extent ]\n", worst_w,
                worst_p);
}

// The stratum nudge by bits is nextafter's: one float down when float(t)
// rounds onto the stratum's upper end, one up when it falls below the lower.
TEST(AreaLightSpan, KeepInStratumIsNextafter) {
    const auto reference = [](double t, double lo, double hi, double den) {
        float x = float(t);
        if (double(x) * den >= hi) x = std::nextafter(x, -1.0f);
        if (double(x) * den < lo) x = std::nextafter(x, 2.0f);
        return x;
    };
    int nudged = 0;
    for (int den : {1, 3, 7, 16, 1000, 65536, 1 << 20}) {
        for (int cell = 0; cell < den; cell += std::max(1, den / 97)) {
            for (double eps : {-1e-9, -1e-12, 0.0, 1e-12, 1e-9}) {
                for (double t : {double(cell) / den + eps, double(cell + 1) / den + eps}) {
                    t = std::max(t, 0.0);
                    const float got = lane::keep_in_stratum(t, cell, cell + 1, den);
                    const float want = reference(t, cell, cell + 1, den);
                    ASSERT_EQ(std::bit_cast<uint32_t>(got), std::bit_cast<uint32_t>(want)) << t << " " << den;
                    nudged += got != float(t);
                }
            }
        }
    }
    EXPECT_GT(nudged, 0);  // the cases where rounding leaves the stratum were met
}

}  // namespace
}  // namespace shadelab

namespace shadelab {
namespace {

// ---------------------------------------------------------------- sample shadow rays

// occluded_to_samples (trace/bvh_area.cpp), the batched occlusion of soft-
// shadow rays from gathered origins to end points read at their slots,
// against the single occluded query ray for ray, bit for bit: floor points
// under a sphere to samples on a square light above it (some rays blocked,
// some not), the slots out of order and repeated, a ray that can hit
// nothing (zero length), an empty batch and an empty tree.
TEST(AreaLightShadowRays, SampleRaysMatchTheSingleQuery) {
    constexpr float tmax = 1.0f - 1e-4f;  // direct_light.cpp's shadow_ray_end
    Mesh scene = make_uv_sphere(24, 12);
    const auto base = static_cast<uint32_t>(scene.positions.size());
    for (glm::vec3 p : {glm::vec3(-4, -1, -4), glm::vec3(4, -1, -4), glm::vec3(4, -1, 4), glm::vec3(-4, -1, 4)})
        scene.positions.push_back(p);
    scene.triangles.push_back({base, base + 2, base + 1});
    scene.triangles.push_back({base, base + 3, base + 2});
    const Bvh bvh = build_bvh(scene.positions, scene.triangles);
    const auto floor = static_cast<uint32_t>(scene.triangles.size() - 2);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> ex, ey, ez, ox, oy, oz;
    std::vector<int> slot;
    std::vector<uint32_t> ignore;
    for (int k = 0; k < 300; ++k)  // the block's samples, one per slot
        ex.push_back(-1 + 2 * u(rng)), ey.push_back(3.0f), ez.push_back(-1 + 2 * u(rng));
    for (int i = 0; i < 600; ++i) {  // the gathered rays
        const int k = i < 300 ? i : int(rng() % 300);
        ox.push_back(-3 + 6 * u(rng)), oy.push_back(-1 + 1e-4f), oz.push_back(-3 + 6 * u(rng));
        slot.push_back(k), ignore.push_back(floor + uint32_t(i % 2));
    }
    ox.push_back(ex[5]), oy.push_back(ey[5]), oz.push_back(ez[5]), slot.push_back(5), ignore.push_back(no_triangle);
    const int n = static_cast<int>(ox.size());
    std::vector<uint8_t> got(ox.size(), 7);
    occluded_to_samples(bvh, ox.data(), oy.data(), oz.data(), slot.data(), ex.data(), ey.data(), ez.data(), tmax,
                        ignore.data(), n, got.data());
    int blocked = 0;
    for (int i = 0; i < n; ++i) {
        const auto k = static_cast<size_t>(slot[i]);
        Ray r;
        r.origin = glm::vec3(ox[i], oy[i], oz[i]);
        r.dir = glm::vec3(ex[k], ey[k], ez[k]) - r.origin;
        r.tmax = tmax, r.ignore = ignore[i];
        ASSERT_EQ(got[i], occluded(bvh, r) ? 1 : 0) << "ray " << i;
        blocked += got[i];
    }
    EXPECT_GT(blocked, 20);  // the sphere's shadow is in the batch
    EXPECT_LT(blocked, n - 20);
    EXPECT_EQ(got[n - 1], 0);  // zero length: can hit nothing
    std::vector<uint8_t> none(1, 7);
    occluded_to_samples(bvh, ox.data(), oy.data(), oz.data(), slot.data(), ex.data(), ey.data(), ez.data(), tmax,
                        ignore.data(), 0, none.data());
    EXPECT_EQ(none[0], 7);
    const Bvh empty = build_bvh({}, {});
    occluded_to_samples(empty, ox.data(), oy.data(), oz.data(), slot.data(), ex.data(), ey.data(), ez.data(), tmax,
                        ignore.data(), 1, none.data());
    EXPECT_EQ(none[0], 0);
}

// hash_seed is MurmurHash3 x86_32 of its three words, seed 0, whatever its
// split into steps (murmur3_block, sample_sequence): the golden images of
// area-lit scenes depend on every bit. Against the byte-wise reference
// (Appleby 2011) over 12 little-endian bytes.
TEST(AreaLightHash, StepsAreMurmurHash3) {
    const auto reference = [](const uint32_t w[3]) {
        uint32_t h = 0;
        for (int b = 0; b < 3; ++b) {
            uint32_t k = w[b];
            k *= 0xcc9e2d51u, k = (k << 15) | (k >> 17), k *= 0x1b873593u;
            h ^= k, h = (h << 13) | (h >> 19), h = h * 5 + 0xe6546b64u;
        }
        h ^= 12u, h ^= h >> 16, h *= 0x85ebca6bu, h ^= h >> 13, h *= 0xc2b2ae35u, h ^= h >> 16;
        return h;
    };
    std::mt19937 rng(5);
    for (int t = 0; t < 1000; ++t) {
        const uint32_t w[3] = {uint32_t(rng()), uint32_t(rng()), uint32_t(rng() % 4)};
        ASSERT_EQ(hash_seed(w[0], w[1], w[2]), reference(w));
        ASSERT_EQ(murmur3_final(murmur3_block(murmur3_block(sample_sequence(w[0]), w[1]), w[2])), reference(w));
    }
    const uint32_t zero[3] = {0, 0, 0};
    EXPECT_EQ(hash_seed(0, 0, 0), reference(zero));
}

// The span loop's form of the jitter's two hashes (a pre-rotated sequence
// and key, one rotation shared by the last two blocks) is hash_seed(seed,
// idx, 0) and hash_seed(seed, idx, 1) bit for bit, for random words and the
// edge words 0 and ~0.
TEST(AreaLightHash, SpanFormIsHashSeed) {
    std::mt19937 rng(11);
    const auto check = [](uint32_t seed, uint32_t idx) {
        const lane::JitterHashes h = lane::jitter_hashes_of_span(span_sequence(seed), lane::rotated_key(idx));
        ASSERT_EQ(h.x, hash_seed(seed, idx, 0u));
        ASSERT_EQ(h.y, hash_seed(seed, idx, 1u));
        const lane::JitterHashes r = lane::jitter_hashes(sample_sequence(seed), idx);
        ASSERT_EQ(r.x, h.x);
        ASSERT_EQ(r.y, h.y);
    };
    for (uint32_t w : {0u, 1u, 0xffffffffu, 0x80000000u})
        for (uint32_t idx : {0u, 1u, 15u, 255u, 0xffffffffu}) check(w, idx);
    for (int t = 0; t < 10000; ++t) check(uint32_t(rng()), uint32_t(rng() % 1024));
}

}  // namespace
}  // namespace shadelab
