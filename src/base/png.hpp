// png.hpp — PNG encoding in memory: 8-bit RGB, one filter for every row,
// the zlib stream deflated by ISA-L's igzip in bands of rows, several bands
// at once (README, "Output files").
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "shadelab/image.hpp"

namespace shadelab {

// Rows are deflated in bands of about this many filtered bytes (whole
// rows, at least one), each an independent deflate run that ends
// byte-aligned, so bands can be compressed on any worker and joined in
// order. Fixed by the image alone: the file is the same bytes for any
// thread count. 512 KiB keeps a band, its compressor and its output in
// a 1 MiB L2; at 1080p that is 12 bands, enough to balance 2 workers.
inline constexpr size_t png_band_bytes = size_t{512} << 10;

// The rows per band for rows of `row_bytes` filtered bytes (filter byte
// included): png_band_bytes / row_bytes, at least 1.
int png_rows_per_band(size_t row_bytes);

// A complete PNG file (signature, IHDR, IDAT, IEND) of `image`, decoding
// to exactly its pixels, the same bytes for every `threads` (1 or more;
// bands go to up to that many workers of a pool the encoder keeps).
// Throws std::bad_alloc when memory runs out, std::runtime_error if the
// compressor fails (which its output bound rules out).
std::vector<unsigned char> encode_png(const Image& image, int threads = 1);

// The Adler-32 (RFC 1950) of A followed by B, from adler(A), adler(B) and
// B's length (Adler's combination, as zlib's adler32_combine).
uint32_t adler32_combine(uint32_t adler_a, uint32_t adler_b, size_t length_b);

}  // namespace shadelab
