// texture_make.cpp — a texture from texels in memory (texture.hpp).
#include <stdexcept>

#include "scene/texture_load.hpp"
#include "shadelab/texture.hpp"

namespace shadelab {

SharedTexture texture_from_texels(int width, int height, std::vector<glm::vec4> texels, const std::string& name) {
    if (width <= 0 || height <= 0 || texels.size() != static_cast<size_t>(width) * height)
        throw std::invalid_argument("texture_from_texels: " + name + ": texels do not match the size");
    auto t = std::make_shared<Texture>();
    t->path = name;
    t->channels = 4;
    t->encoding = TexelEncoding::linear;
    t->levels.push_back({width, height, std::move(texels)});
    build_mip_chain(*t);
    return t;
}

}  // namespace shadelab
