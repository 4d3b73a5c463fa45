// png.hpp — PNG encoding in memory: 8-bit RGB, one filter for every row,
// zlib through libdeflate (stb_image_write's own deflate took ~25 frames'
// time for a 1080p image; see README, "Output files").
#pragma once
#include <cstdint>
#include <vector>

#include "shadelab/image.hpp"

namespace shadelab {

// The libdeflate level, picked by measurement on a 1080p showcase render
// (README, "Output files"): level 1 with the Up filter was ~10x faster
// than stb_image_write and ~25% smaller; higher levels cost more time than
// they save in bytes.
inline constexpr int png_deflate_level = 1;

// A complete PNG file (signature, IHDR, IDAT, IEND) of `image`, decoding
// to exactly its pixels. Throws std::bad_alloc when memory runs out.
std::vector<unsigned char> encode_png(const Image& image, int level = png_deflate_level);

}  // namespace shadelab
