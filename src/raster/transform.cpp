// transform.cpp — world -> view -> clip (OpenGL conventions, through GLM).
#include "raster/transform.hpp"

#include <algorithm>
#include <atomic>
#include <cfloat>

#include <glm/gtc/matrix_transform.hpp>

#include "raster/clip.hpp"

namespace shadelab {

glm::dmat4 view_matrix(const Camera& camera) {
    return glm::lookAt(camera.eye, camera.target, camera.up);  // right-handed, looks down -Z
}

glm::dmat4 projection_matrix(const Camera& camera, int width, int height) {
    const double aspect = static_cast<double>(width) / static_cast<double>(height);
    return glm::perspective(glm::radians(camera.fov_deg), aspect, camera.near, camera.far);
}

glm::dmat4 world_to_clip(const Camera& camera, int width, int height) {
    return projection_matrix(camera, width, height) * view_matrix(camera);
}

namespace {

// Four vertices at once, in double lanes (GCC vector extensions, AVX2).
// Each line is the one-vertex expression in the same order: glm's
// m * (p, 1) is (m0·x + m1·y) + (m2·z + m3) per component; then outcode's
// plane distances and to_raster_vertex's divide, viewport transform,
// clamp and round. In the optimised build g++ contracts both into the
// same fmas, so every lane has the one-vertex bits and the images those
// of the scalar transform this replaced (test Transform.FourLanesMatchOneByOne).
using Lanes = double __attribute__((vector_size(32)));
using IntLanes = int64_t __attribute__((vector_size(32)));

inline Lanes broadcast(double v) { return Lanes{} + v; }

Lanes row_of(const glm::dmat4& m, int c, Lanes x, Lanes y, Lanes z) {
    return (broadcast(m[0][c]) * x + broadcast(m[1][c]) * y) + (broadcast(m[2][c]) * z + broadcast(m[3][c]));
}

// raster.cpp's to_fixed for four coordinates: clamp to the guard band
// (NaN to its low end), then round half away from zero from x - trunc(x).
// The clamped |x| is below 2^30, so the truncation and its way back are
// exact in int32 lanes (vcvttpd2dq, vcvtdq2pd), which AVX2 has; g++ 12
// made the int64 ones scalar, one conversion per lane each way.
__m128i fixed_lanes(Lanes ndc, int side) {
    const Lanes win = (ndc * 0.5 + 0.5) * static_cast<double>(side);
    const Lanes lo = broadcast(-guard_band_pixels), hi = broadcast(side + guard_band_pixels);
    const Lanes clamped = win > lo ? (win < hi ? win : hi) : lo;
    const Lanes x = clamped * static_cast<double>(subpixel_one);
    const __m128i whole = _mm256_cvttpd_epi32(__m256d(x));  // truncates
    const Lanes frac = x - Lanes(_mm256_cvtepi32_pd(whole));
    const IntLanes up64 = frac >= 0.5, down64 = frac <= -0.5;  // a true lane compares as -1
    const __m256i step = __m256i(down64 - up64);
    // The four 64-bit steps (-1, 0, 1) as int32: their low halves.
    const __m128i step32 = _mm256_castsi256_si128(_mm256_permutevar8x32_epi32(step, _mm256_setr_epi32(0, 2, 4, 6, 0, 2, 4, 6)));
    return _mm_add_epi32(whole, step32);
}

// Always inlined into transform_range's loop, so that the matrix and
// plane broadcasts are made once per range, not once per four vertices.
[[gnu::always_inline]] inline void transform_four(const glm::vec3* p, const glm::dmat4& m, const ClipVolume& volume, int width, int height,
                    glm::dvec4* clip, WindowVertex* window) {
    const Lanes x = {p[0].x, p[1].x, p[2].x, p[3].x}, y = {p[0].y, p[1].y, p[2].y, p[3].y};
    const Lanes z = {p[0].z, p[1].z, p[2].z, p[3].z};
    const Lanes c[4] = {row_of(m, 0, x, y, z), row_of(m, 1, x, y, z), row_of(m, 2, x, y, z), row_of(m, 3, x, y, z)};
    IntLanes code = {};
    for (int i = 0; i < 6; ++i) {
        const glm::dvec4& q = volume.planes[i];
        const Lanes d = q.x * c[0] + q.y * c[1] + q.z * c[2] + q.w * c[3];
        code |= (d >= 0.0 ? IntLanes{} : IntLanes{} + 1) << i;  // NaN: outside
    }
    const Lanes w = c[3] > 1e-300 ? c[3] : broadcast(1e-300);
    const Lanes q = 1.0 / w;
    alignas(16) int32_t fx[4], fy[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(fx), fixed_lanes(c[0] * q, width));
    _mm_store_si128(reinterpret_cast<__m128i*>(fy), fixed_lanes(c[1] * q, height));
    const Lanes q_capped = q < static_cast<double>(FLT_MAX) ? q : broadcast(static_cast<double>(FLT_MAX));
    // Every record written whole, inside or not (no branch per vertex): an
    // outside vertex's corner is the clamped one, finite, and never read.
    for (int k = 0; k < 4; ++k) {
        clip[k] = {c[0][k], c[1][k], c[2][k], c[3][k]};
        window[k] = {fx[k], fy[k], static_cast<float>(q_capped[k]),
                     static_cast<uint32_t>(code[k])};
    }
}

}  // namespace

void transform_range(const glm::vec3* positions, size_t n, const glm::dmat4& m, int width, int height,
                     glm::dvec4* clip, WindowVertex* window) {
    const ClipVolume volume = make_clip_volume(width, height);
    size_t i = 0;
    for (; i + 4 <= n; i += 4) transform_four(positions + i, m, volume, width, height, clip + i, window + i);
    if (i == n) return;
    // The last 1-3 vertices through the same lanes (padded with the last
    // one), so that every vertex has the same bits in any build: a scalar
    // tail could be contracted into fmas differently (the sanitizer build
    // does that).
    glm::vec3 p[4];
    glm::dvec4 c[4];
    WindowVertex w[4];
    for (int k = 0; k < 4; ++k) p[k] = positions[std::min(i + k, n - 1)];
    transform_four(p, m, volume, width, height, c, w);
    for (size_t k = 0; i + k < n; ++k) clip[i + k] = c[k], window[i + k] = w[k];
}

void transform_vertices(const std::vector<glm::vec3>& positions, const glm::dmat4& m, int width, int height,
                        WorkerPool& pool, int threads, ClipSpaceVertices& out) {
    const size_t nv = positions.size();
    out.clip.resize(nv);
    out.window.resize(nv);
    out.triangles = nullptr;
    // Chunks taken as they come free (each vertex depends only on itself):
    // a worker that starts late takes fewer instead of holding the others.
    const size_t chunks = std::max<size_t>(1, (nv + transform_chunk_vertices - 1) / transform_chunk_vertices);
    std::atomic<size_t> next{0};
    run_workers(pool, static_cast<int>(std::min<size_t>(threads, chunks)), [&](int) {
        for (size_t chunk = next++; chunk < chunks; chunk = next++) {
            const size_t b = chunk * transform_chunk_vertices, e = std::min(nv, b + transform_chunk_vertices);
            transform_range(positions.data() + b, e - b, m, width, height, out.clip.data() + b, out.window.data() + b);
        }
    });
}

namespace {

size_t chunks_of(size_t n) { return (n + transform_chunk_vertices - 1) / transform_chunk_vertices; }

// The distinct positions through `m` into `out`, and, in the same job, the
// check that the mesh's positions are still those the sharing was worked
// out for and the renumbering of its triangles. Chunks of
// transform_chunk_vertices of each kind, the transform's (the longest)
// first, taken as they come free. False when some position changed (then
// nothing written may be used).
bool transform_shared(const Mesh& mesh, const glm::dmat4& m, int width, int height, WorkerPool& pool, int threads,
                      SharedPositions& s, ClipSpaceVertices& out) {
    const size_t nu = s.positions.size(), nv = mesh.positions.size(), nt = mesh.triangles.size();
    out.clip.resize(nu);
    out.window.resize(nu);
    s.triangles.resize(nt);
    const size_t transforms = chunks_of(nu), checks = chunks_of(nv), chunks = transforms + checks + chunks_of(nt);
    std::atomic<size_t> next{0};
    std::atomic<bool> changed{false};
    run_workers(pool, static_cast<int>(std::min<size_t>(threads, chunks)), [&](int) {
        for (size_t chunk = next++; chunk < chunks; chunk = next++) {
            const size_t k = chunk < transforms ? chunk : chunk < transforms + checks ? chunk - transforms
                                                                                      : chunk - transforms - checks;
            const size_t b = k * transform_chunk_vertices;
            if (chunk < transforms) {
                const size_t e = std::min(nu, b + transform_chunk_vertices);
                transform_range(s.positions.data() + b, e - b, m, width, height, out.clip.data() + b, out.window.data() + b);
            } else if (chunk < transforms + checks) {
                if (!positions_unchanged(mesh.positions, s, b, std::min(nv, b + transform_chunk_vertices)))
                    changed.store(true, std::memory_order_relaxed);
            } else {
                renumber_triangles(mesh.triangles, s, b, std::min(nt, b + transform_chunk_vertices));
            }
        }
    });
    out.triangles = &s.triangles;
    return !changed.load(std::memory_order_relaxed);
}

}  // namespace

void transform_mesh(const Mesh& mesh, const glm::dmat4& m, int width, int height, WorkerPool& pool, int threads,
                    SharedPositions& sharing, ClipSpaceVertices& out) {
    const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
    const auto work_out = [&] {
        sharing.shares = false;
        if (may_share_positions(nv, nt)) share_positions(mesh.positions, nt, sharing);
        sharing.for_positions = mesh.positions.data(), sharing.for_vertices = nv, sharing.for_triangles = nt;
    };
    if (sharing.for_positions != mesh.positions.data() || sharing.for_vertices != nv || sharing.for_triangles != nt) work_out();
    // A position changed since the sharing was worked out: work it out
    // again; the second pass finds every position as it was just read.
    if (sharing.shares && !transform_shared(mesh, m, width, height, pool, threads, sharing, out)) {
        work_out();
        if (sharing.shares) transform_shared(mesh, m, width, height, pool, threads, sharing, out);
    }
    if (sharing.shares) return;
    transform_vertices(mesh.positions, m, width, height, pool, threads, out);
    out.triangles = &mesh.triangles;
}

}  // namespace shadelab
