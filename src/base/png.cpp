// png.cpp — PNG chunks written by hand around libdeflate's zlib stream
// (see png.hpp). The PNG format: ISO/IEC 15948 (W3C PNG, 2nd edition).
#include "base/png.hpp"

#include <cstring>
#include <memory>
#include <new>

#include <libdeflate.h>

#include "base/frame_allocator.hpp"

namespace shadelab {

namespace {

void put_u32(unsigned char* p, uint32_t v) {  // PNG integers are big-endian
    p[0] = static_cast<unsigned char>(v >> 24), p[1] = static_cast<unsigned char>(v >> 16);
    p[2] = static_cast<unsigned char>(v >> 8), p[3] = static_cast<unsigned char>(v);
}

// The filtered scanlines: each row is its filter byte, then its bytes. Every
// row takes filter 2 (Up: the byte minus the one above; the row above the
// first is zero). Measured on the showcase at 1080p it gave the smallest
// stream of the single filters but Paeth (within 1%), at a fraction of
// Paeth's cost, and per-row choice by the minimum sum of absolute
// differences saved 3% more for several times the filter time.
// Both buffers are FrameVectors: every byte of the filtered rows is
// written, and of the compressed stream's bound only what libdeflate
// writes is touched (zero-filling the bound, ~ the image's size, cost as
// much as filtering).
FrameVector<unsigned char> filter_up(const Image& image) {
    const size_t stride = static_cast<size_t>(image.width) * 3;
    FrameVector<unsigned char> raw((stride + 1) * image.height);
    for (int y = 0; y < image.height; ++y) {
        unsigned char* __restrict out = raw.data() + y * (stride + 1);
        const unsigned char* __restrict cur = image.rgb.data() + y * stride;
        out[0] = 2;
        if (y == 0) {
            std::memcpy(out + 1, cur, stride);
            continue;
        }
        const unsigned char* __restrict above = cur - stride;
        for (size_t i = 0; i < stride; ++i) out[1 + i] = static_cast<unsigned char>(cur[i] - above[i]);
    }
    return raw;
}

struct CompressorFree {
    void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// Appends one chunk: length, type, data, CRC-32 of type and data.
void append_chunk(std::vector<unsigned char>& png, const char type[4], const unsigned char* data, size_t size) {
    const size_t at = png.size();
    png.resize(at + 12 + size);
    unsigned char* p = png.data() + at;
    put_u32(p, static_cast<uint32_t>(size));
    std::memcpy(p + 4, type, 4);
    if (size) std::memcpy(p + 8, data, size);
    put_u32(p + 8 + size, libdeflate_crc32(0, p + 4, 4 + size));
}

}  // namespace

std::vector<unsigned char> encode_png(const Image& image, int level) {
    const FrameVector<unsigned char> raw = filter_up(image);
    const std::unique_ptr<libdeflate_compressor, CompressorFree> c(libdeflate_alloc_compressor(level));
    if (!c) throw std::bad_alloc();
    FrameVector<unsigned char> z(libdeflate_zlib_compress_bound(c.get(), raw.size()));
    z.resize(libdeflate_zlib_compress(c.get(), raw.data(), raw.size(), z.data(), z.size()));
    // 0 means "did not fit", which the bound rules out; checked anyway, so
    // that a faulty library gives an error rather than a truncated file.
    if (z.empty()) throw std::bad_alloc();

    static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char ihdr[13];
    put_u32(ihdr, static_cast<uint32_t>(image.width));
    put_u32(ihdr + 4, static_cast<uint32_t>(image.height));
    ihdr[8] = 8, ihdr[9] = 2;               // 8 bits per channel, truecolour (RGB)
    ihdr[10] = ihdr[11] = ihdr[12] = 0;     // deflate, adaptive filtering, no interlace
    std::vector<unsigned char> png(signature, signature + 8);
    png.reserve(8 + 25 + 12 + z.size() + 12);
    append_chunk(png, "IHDR", ihdr, sizeof ihdr);
    append_chunk(png, "IDAT", z.data(), z.size());  // one chunk: up to 2^31 - 1 bytes, far above the limits
    append_chunk(png, "IEND", nullptr, 0);
    return png;
}

}  // namespace shadelab
