// transform.cpp — world -> view -> clip (OpenGL conventions, through GLM).
#include "shadelab/transform.hpp"

#include <glm/gtc/matrix_transform.hpp>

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

}  // namespace shadelab
