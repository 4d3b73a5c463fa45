// deflate_walk.hpp — where a raw deflate stream's final block starts and
// where the stream ends, to the bit (RFC 1951). png.cpp compresses bands of
// an image on several threads, each its own stream; to join them into one
// zlib stream it clears each non-last band's BFINAL bit and pads its end
// with an empty stored block, and for that it must know both positions,
// which libdeflate does not report. Walking decodes the Huffman codes but
// writes no output.
#pragma once
#include <cstddef>

namespace shadelab {

struct DeflateEnd {
    size_t final_header_bit = 0;  // the bit offset of the final block's BFINAL bit
    size_t end_bit = 0;           // the bit offset just after the final block
    bool ok = false;              // false: not a well-formed stream within `size` bytes
};

DeflateEnd walk_deflate(const unsigned char* data, size_t size);

}  // namespace shadelab
