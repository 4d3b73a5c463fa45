// transform.cpp — world -> view -> clip (OpenGL conventions, through GLM).
#include "raster/transform.hpp"

#include <algorithm>
#include <atomic>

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

void transform_vertices(const std::vector<glm::vec3>& positions, const glm::dmat4& m, int width, int height,
                        WorkerPool& pool, int threads, ClipSpaceVertices& out) {
    const size_t nv = positions.size();
    out.clip.resize(nv);
    out.window.resize(nv);
    out.outcodes.resize(nv);
    const ClipVolume volume = make_clip_volume(width, height);
    // Chunks taken as they come free (each vertex depends only on itself):
    // a worker that starts late takes fewer instead of holding the others.
    const size_t chunks = std::max<size_t>(1, (nv + transform_chunk_vertices - 1) / transform_chunk_vertices);
    std::atomic<size_t> next{0};
    run_workers(pool, static_cast<int>(std::min<size_t>(threads, chunks)), [&](int) {
        for (size_t chunk = next++; chunk < chunks; chunk = next++) {
            const size_t b = chunk * transform_chunk_vertices, e = std::min(nv, b + transform_chunk_vertices);
            for (size_t i = b; i < e; ++i) {
                const glm::dvec4 p = m * glm::dvec4(glm::dvec3(positions[i]), 1.0);
                out.clip[i] = p;
                const uint32_t oc = outcode(p, volume);
                out.outcodes[i] = static_cast<uint8_t>(oc);
                if (oc == 0) out.window[i] = to_raster_vertex(p, glm::dvec2(0.0), width, height);
            }
        }
    });
}

}  // namespace shadelab
