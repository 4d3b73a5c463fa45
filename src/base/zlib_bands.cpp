// zlib_bands.cpp — zlib_compress_bands of zlib_bands.hpp.
#include "base/zlib_bands.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <memory>
#include <new>
#include <thread>
#include <vector>

#include <libdeflate.h>

#include "base/deflate_walk.hpp"

namespace shadelab {

namespace {

struct CompressorFree {
    void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};
using Compressor = std::unique_ptr<libdeflate_compressor, CompressorFree>;

Compressor make_compressor(int level) {
    Compressor c(libdeflate_alloc_compressor(level));
    if (!c) throw std::bad_alloc();
    return c;
}

// One band as a raw deflate stream; a non-last band ends instead with an
// empty stored block (its final block's BFINAL cleared). Empty when the
// walk did not find the stream's end where libdeflate put it (then the
// caller compresses in one piece).
FrameVector<unsigned char> compress_band(libdeflate_compressor* c, const unsigned char* data, size_t size,
                                         bool last) {
    FrameVector<unsigned char> out(libdeflate_deflate_compress_bound(c, size) + 5);
    out.resize(libdeflate_deflate_compress(c, data, size, out.data(), out.size()));
    if (out.empty()) throw std::bad_alloc();
    if (last) return out;
    const DeflateEnd end = walk_deflate(out.data(), out.size());
    if (!end.ok || (end.end_bit + 7) / 8 != out.size()) return {};
    out[end.final_header_bit / 8] &= static_cast<unsigned char>(~(1u << (end.final_header_bit % 8)));
    if (end.end_bit % 8) out.back() &= static_cast<unsigned char>((1u << (end.end_bit % 8)) - 1);
    out.resize((end.end_bit + 3 + 7) / 8, 0);  // the stored block's 3 header bits (0), then byte alignment
    for (unsigned char b : {0x00, 0x00, 0xff, 0xff}) out.push_back(b);  // LEN 0, NLEN = ~LEN
    return out;
}

// Compresses band b of `bands` for every b, on up to `threads` threads.
std::vector<FrameVector<unsigned char>> compress_bands(const unsigned char* data, size_t size, size_t bands,
                                                       int level) {
    std::vector<FrameVector<unsigned char>> out(bands);
    std::atomic<size_t> next{0};
    std::exception_ptr error;
    std::atomic<bool> failed{false};
    const auto work = [&] {
        try {
            const Compressor c = make_compressor(level);
            for (size_t b = next++; b < bands; b = next++) {
                const size_t first = size * b / bands, end = size * (b + 1) / bands;
                out[b] = compress_band(c.get(), data + first, end - first, b + 1 == bands);
            }
        } catch (...) {
            if (!failed.exchange(true)) error = std::current_exception();
        }
    };
    const size_t threads = std::min<size_t>(bands, std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> pool;
    for (size_t t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    if (error) std::rethrow_exception(error);
    return out;
}

void put_adler(FrameVector<unsigned char>& z, uint32_t a) {  // big-endian, RFC 1950
    for (int shift : {24, 16, 8, 0}) z.push_back(static_cast<unsigned char>(a >> shift));
}

}  // namespace

FrameVector<unsigned char> zlib_compress_bands(const unsigned char* data, size_t size, int level) {
    const size_t bands = std::clamp<size_t>(size / zlib_band_bytes, 1, max_zlib_bands);
    std::vector<FrameVector<unsigned char>> parts;
    if (bands > 1) parts = compress_bands(data, size, bands, level);
    const bool joined = bands > 1 && std::none_of(parts.begin(), parts.end(), [](auto& p) { return p.empty(); });
    if (!joined) parts = {compress_band(make_compressor(level).get(), data, size, true)};
    size_t total = 2 + 4;
    for (const auto& p : parts) total += p.size();
    FrameVector<unsigned char> z;
    z.reserve(total);
    z.push_back(0x78), z.push_back(0x01);  // deflate, 32 KiB window, "fastest"; (0x78 * 256 + 0x01) % 31 == 0
    for (const auto& p : parts) z.insert(z.end(), p.begin(), p.end());
    put_adler(z, libdeflate_adler32(1, data, size));
    return z;
}

}  // namespace shadelab
