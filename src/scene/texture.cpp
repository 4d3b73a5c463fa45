// texture.cpp — the small members of texture.hpp: filter names and a
// texture's memory.
#include "shadelab/texture.hpp"

namespace shadelab {

std::optional<TextureFilter> parse_filter(std::string_view word) {
    for (size_t k = 0; k < filter_labels.size(); ++k)
        if (word == filter_labels[k]) return static_cast<TextureFilter>(k);
    return std::nullopt;
}

size_t Texture::bytes() const {
    size_t total = 0;
    for (const MipLevel& level : levels) total += level.texels.capacity() * sizeof(glm::vec4);
    return total;
}

}  // namespace shadelab
