// texture_load.hpp — image files in, linear-light textures with their mip
// chains out (stb_image from libstb-dev).
//
// stb_image is not hardened against hostile files, so nothing is decoded
// before its header has been read (stbi_info) and checked against the
// limits below, and only regular files are opened (a FIFO would block).
#pragma once
#include <cstdint>
#include <span>
#include <string>

#include "shadelab/texture.hpp"

namespace shadelab {

// The largest image side, and the most memory all levels of one texture
// may take (linear RGBA floats, 16 bytes a texel, mips included).
inline constexpr int max_texture_side = 16384;
inline constexpr uint64_t max_texture_bytes = uint64_t{1} << 30;

// Decodes the image file at `path` (PNG 8/16 bit, JPEG, TGA, BMP, and what
// else stb_image reads), colour values decoded as `encoding` says (alpha
// is always linear), rows flipped so row 0 is the bottom, with its mip
// chain. On failure: null, and `why` says what is wrong in a few words
// without the path (the caller names the file and the MTL line).
SharedTexture load_texture(const std::string& path, TexelEncoding encoding, std::string* why);

// The same from bytes in memory (`name` becomes Texture::path).
SharedTexture decode_texture(std::span<const uint8_t> bytes, const std::string& name, TexelEncoding encoding,
                             std::string* why);

// Fills levels[1..] from levels[0]: each level half the one before
// (rounded down, at least 1), each texel the area-weighted mean of the
// finer texels it covers (exact for odd sizes), down to 1x1.
void build_mip_chain(Texture& texture);

}  // namespace shadelab
