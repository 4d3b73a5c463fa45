// png.hpp — PNG encoding in memory: 8-bit RGB, one filter for every row,
// zlib through libdeflate (stb_image_write, which this replaced, took 8x
// as long on a 1080p render and made a 1.3x larger file).
#pragma once
#include <cstdint>
#include <vector>

#include "shadelab/image.hpp"

namespace shadelab {

// The libdeflate level, picked by measurement on a 1080p showcase render
// (README, "Output files"): level 1 with the Up filter took 44 ms against
// stb_image_write's 367 ms, for 0.75x its bytes; level 2 saved 4% of the
// bytes for 14% more time, level 6 15% for 2.6x the time.
inline constexpr int png_deflate_level = 1;

// A complete PNG file (signature, IHDR, IDAT, IEND) of `image`, decoding
// to exactly its pixels. Throws std::bad_alloc when memory runs out.
std::vector<unsigned char> encode_png(const Image& image, int level = png_deflate_level);

}  // namespace shadelab
