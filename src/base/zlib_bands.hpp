// zlib_bands.hpp — one zlib stream (RFC 1950) of a buffer, compressed by
// libdeflate in bands on several threads.
//
// The buffer is cut into bands by its size alone (not by the thread
// count), each band is compressed as its own raw deflate stream, and the
// streams are joined: each non-last band's final block loses its BFINAL
// bit and is followed by an empty stored block, which ends it on a byte
// boundary (what zlib's Z_SYNC_FLUSH writes). A band cannot refer back into
// the one before it, which costs a little size. The bytes are the same
// for every thread count and machine.
#pragma once
#include <cstddef>

#include "base/frame_allocator.hpp"

namespace shadelab {

// Bands of at least this many bytes, at most max_zlib_bands of them.
inline constexpr size_t zlib_band_bytes = size_t{512} << 10;
inline constexpr size_t max_zlib_bands = 8;

// The zlib stream of data[0, size) at libdeflate `level`. Throws
// std::bad_alloc when memory runs out.
FrameVector<unsigned char> zlib_compress_bands(const unsigned char* data, size_t size, int level);

}  // namespace shadelab
