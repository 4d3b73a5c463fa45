// texture.hpp — images on surfaces: the decoded texture, how an MTL map
// statement places it, and how it is filtered.
//
// Conventions are OpenGL's (README, "Textures"): texture coordinate (0,0)
// is the bottom-left corner of the image, (1,1) the top-right; texel i of a
// level of size n has its centre at (i + 1/2)/n; coordinates repeat outside
// [0,1] unless the map says `-clamp on` (then they clamp to the edge).
#pragma once
#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace shadelab {

// How a texture is filtered over a pixel's footprint: the texel nearest
// the sample point, bilinear on the finest level, trilinear across mip
// levels (the default), or anisotropic (up to max_anisotropy trilinear
// probes along the footprint's major axis, as EXT_texture_filter_anisotropic).
enum class TextureFilter { nearest, bilinear, trilinear, anisotropic };
inline constexpr std::array<std::string_view, 4> filter_labels = {"nearest", "bilinear", "trilinear", "anisotropic"};
inline std::string_view label(TextureFilter f) { return filter_labels[static_cast<int>(f)]; }
std::optional<TextureFilter> parse_filter(std::string_view word);
inline constexpr int max_anisotropy = 16;

// The colour space of the numbers in an image file: colour maps (Kd, Ka,
// Ks, Ke) are sRGB-encoded, data maps (Ns, d, bump, norm) linear.
enum class TexelEncoding { srgb, linear };

// One level of a mip chain: linear-light RGBA, row-major, row 0 at the
// bottom of the image (t = 0), so texel (i, j) covers
// s in [i/width, (i+1)/width), t in [j/height, (j+1)/height).
struct MipLevel {
    int width = 0, height = 0;
    std::vector<glm::vec4> texels;  // width * height
};

// A decoded image and its mip chain. Channels the file lacks are filled
// as OpenGL does: grey g -> (g, g, g, 1), grey+alpha -> (g, g, g, a),
// RGB -> (r, g, b, 1).
struct Texture {
    std::string path;             // as opened (for messages and --explain)
    int channels = 0;             // in the file: 1 grey, 2 grey+alpha, 3 RGB, 4 RGBA
    int bits = 8;                 // per channel in the file: 8 or 16
    TexelEncoding encoding = TexelEncoding::srgb;  // how the file's numbers were decoded
    std::vector<MipLevel> levels; // [0] the image; each next level half the size
                                  // (rounded down, at least 1) down to 1x1
    size_t bytes() const;         // memory held by all levels
};

// One MTL map statement: which texture, and its options.
//   -o u v   offset and -s u v scale of the coordinates: (s, t) = uv * scale + offset
//   -clamp   on: clamp to the edge; off (the default): repeat
//   -bm      bump maps: the height multiplier
struct TextureMap {
    int texture = -1;  // index into Mesh::textures; -1: no map
    glm::vec2 offset{0.0f}, scale{1.0f};
    bool clamp = false;
    float bump_multiplier = 1.0f;
    bool present() const { return texture >= 0; }
};

using SharedTexture = std::shared_ptr<const Texture>;

// A texture made from linear RGBA texels (width x height, row 0 at the
// bottom), with its mip chain: for generated scenes (make bench, tests).
SharedTexture texture_from_texels(int width, int height, std::vector<glm::vec4> texels, const std::string& name);

}  // namespace shadelab
