// png.cpp — PNG chunks written by hand around a zlib stream whose deflate
// data is ISA-L's, band by band (see png.hpp). The PNG format: ISO/IEC
// 15948 (W3C PNG, 2nd edition); zlib: RFC 1950; deflate: RFC 1951.
#include "base/png.hpp"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <mutex>
#include <new>
#include <stdexcept>

#include <isa-l/igzip_lib.h>
#include <libdeflate.h>

#include "base/frame_allocator.hpp"
#include "base/parallel.hpp"

namespace shadelab {

int png_rows_per_band(size_t row_bytes) {
    return static_cast<int>(std::max<size_t>(1, png_band_bytes / std::max<size_t>(1, row_bytes)));
}

// Adler's combination (RFC 1950's sums; the derivation as in zlib's
// adler32_combine): s1 = s1a + s1b - 1, s2 = s2a + s2b + len_b (s1a - 1).
uint32_t adler32_combine(uint32_t adler_a, uint32_t adler_b, size_t length_b) {
    constexpr uint64_t base = 65521;
    const uint64_t r = length_b % base, a1 = adler_a & 0xffff, b1 = adler_b & 0xffff;
    const uint64_t s1 = (a1 + b1 + base - 1) % base;
    const uint64_t s2 = ((adler_a >> 16) + (adler_b >> 16) + r * a1 + base - r) % base;
    return static_cast<uint32_t>(s1 | s2 << 16);
}

namespace {

void put_u32(unsigned char* p, uint32_t v) {  // PNG integers are big-endian
    p[0] = static_cast<unsigned char>(v >> 24), p[1] = static_cast<unsigned char>(v >> 16);
    p[2] = static_cast<unsigned char>(v >> 8), p[3] = static_cast<unsigned char>(v);
}

// The filtered scanlines of rows [y0, y1) into `out`: each row is its
// filter byte, then its bytes. Every row takes filter 2 (Up: the byte minus
// the one above; the row above the first is zero). Measured on the 1080p
// showcase: with libdeflate it gave the smallest stream of the single
// filters but Paeth (within 1%), with igzip level 1 Paeth is 1.3% smaller;
// Up costs a fraction of Paeth, and g++ vectorises it.
void filter_up_rows(const Image& image, int y0, int y1, unsigned char* out) {
    const size_t stride = static_cast<size_t>(image.width) * 3;
    for (int y = y0; y < y1; ++y, out += stride + 1) {
        const unsigned char* __restrict cur = image.rgb.data() + y * stride;
        unsigned char* __restrict row = out + 1;
        out[0] = 2;
        if (y == 0) {
            std::memcpy(row, cur, stride);
            continue;
        }
        const unsigned char* __restrict above = cur - stride;
        for (size_t i = 0; i < stride; ++i) row[i] = static_cast<unsigned char>(cur[i] - above[i]);
    }
}

// The most igzip's stateless call writes for `n` input bytes: when the
// compressed form does not fit it stores them instead, 5 header bytes per
// 65535 (igzip.c, isal_deflate_stateless); it also wants 8 bytes at least.
size_t band_bound(size_t n) { return std::max<size_t>(8, n + 5 * ((n + 65534) / 65535 + 1)); }

// Deflates one band of `n` bytes into `out` (room for band_bound(n)) as
// raw deflate blocks, independent of any other band (no match reaches
// back past its start). The last band ends the stream (BFINAL); any other
// ends with a full flush: an empty stored block, so it stops byte-aligned
// and the next band's blocks follow it directly (as pigz joins its
// pieces). Returns the bytes written.
size_t deflate_band(isal_zstream& s, const unsigned char* in, size_t n, bool last, unsigned char* out) {
    isal_deflate_stateless_init(&s);
    s.level = 1;  // igzip's level 1: 4.5x faster than libdeflate's level 1 for 1.2x its bytes (README)
    s.next_in = const_cast<unsigned char*>(in);
    s.avail_in = static_cast<uint32_t>(n);
    s.next_out = out;
    s.avail_out = static_cast<uint32_t>(band_bound(n));
    s.flush = last ? NO_FLUSH : FULL_FLUSH;  // stateless: NO_FLUSH ends the stream
    s.end_of_stream = last ? 1 : 0;
    if (isal_deflate_stateless(&s) != COMP_OK || s.avail_in != 0)
        throw std::runtime_error("the deflate compressor failed");
    return static_cast<size_t>(s.next_out - out);
}

// The bands of an image: rows [band * rows, min(band * rows + rows, height)).
struct Bands {
    int rows = 1, count = 1;
    size_t row_bytes = 1;  // filter byte + 3 per pixel
    size_t first_row(int band) const { return static_cast<size_t>(band) * rows; }
    int end_row(int band, int height) const { return std::min(height, (band + 1) * rows); }
    size_t bytes(int band, int height) const { return (end_row(band, height) - first_row(band)) * row_bytes; }
    size_t all_bounds(int height) const {  // room for every band's deflate bytes
        size_t sum = 0;
        for (int b = 0; b < count; ++b) sum += band_bound(bytes(b, height));
        return sum;
    }
};

// Where a band's deflate bytes are: [at, at + size) of worker's kept bytes.
struct BandOut {
    int worker = 0;
    size_t at = 0, size = 0;
    uint32_t adler = 1;  // Adler-32 of the band's filtered bytes
};

// One worker's buffers, in one block: igzip's 80 KB state (not on a
// worker's stack), one band's filtered rows (they stay in its L2), and
// room for the deflate bytes of every band of the image (`kept`: the
// bands it takes go there one after the other, each given its bound).
// One FrameVector: nothing is zero-filled, only what is written is
// touched, and from 4 MiB (any image of 1.4 megapixels or more) it is on
// huge pages. On this machine's virtual CPUs a 4 KiB page fault costs
// about 10 us: the scratch in 4 KiB pages took 280 faults in a first
// encode, 3 ms of CPU over a warm one's 4.5.
struct BandScratch {
    FrameVector<unsigned char> block;
    isal_zstream* stream = nullptr;
    unsigned char *filtered = nullptr, *kept = nullptr;
    size_t kept_used = 0;

    void fit(size_t band_bytes, size_t all_bounds) {
        constexpr size_t head = (sizeof(isal_zstream) + 63) / 64 * 64;
        if (block.size() < head + band_bytes + all_bounds) block = FrameVector<unsigned char>(head + band_bytes + all_bounds);
        stream = ::new (static_cast<void*>(block.data())) isal_zstream();  // trivial: zeroed, nothing to destroy
        filtered = block.data() + head;
        kept = filtered + band_bytes;
        kept_used = 0;
    }
};

// The encoder's pool and its workers' scratch, one per process, kept from
// one encode to the next: fresh buffers per call (and a vector per band)
// were measured at 1.2x the CPU time of warm encodes (glibc gave their
// pages back and each call faulted them in again). Used by one encode at
// a time; a call that finds it busy (another thread encoding) runs alone
// with its own scratch, which gives the same bytes.
struct EncoderPool {
    std::mutex busy;
    WorkerPool pool;
    std::vector<BandScratch> scratch;  // per worker
};

constexpr size_t kept_scratch_bytes = size_t{64} << 20;

EncoderPool& encoder_pool() {
    static EncoderPool p;
    return p;
}

// Filters and deflates bands [next, count) with `scratch`, taking them in
// turn with the other workers; each band's bytes depend only on its rows.
void deflate_some_bands(const Image& image, const Bands& bands, std::atomic<int>& next, int worker,
                        BandScratch& scratch, std::vector<BandOut>& out) {
    scratch.fit(bands.rows * bands.row_bytes, bands.all_bounds(image.height));
    for (int b = next++; b < bands.count; b = next++) {
        const size_t n = bands.bytes(b, image.height);
        filter_up_rows(image, static_cast<int>(bands.first_row(b)), bands.end_row(b, image.height), scratch.filtered);
        const size_t size =
            deflate_band(*scratch.stream, scratch.filtered, n, b == bands.count - 1, scratch.kept + scratch.kept_used);
        out[b] = BandOut{worker, scratch.kept_used, size, libdeflate_adler32(1, scratch.filtered, n)};
        scratch.kept_used += size;
    }
}

// Every band, on up to `threads` workers (`scratch` one per worker).
std::vector<BandOut> deflate_bands(const Image& image, const Bands& bands, WorkerPool& pool, int threads,
                                   std::vector<BandScratch>& scratch) {
    std::vector<BandOut> out(bands.count);
    std::atomic<int> next{0};
    const int workers = std::clamp(threads, 1, bands.count);
    if (scratch.size() < static_cast<size_t>(workers)) scratch.resize(workers);
    run_workers(pool, workers, [&](int w) { deflate_some_bands(image, bands, next, w, scratch[w], out); });
    return out;
}

// Appends one chunk's head: length and type; the caller appends the data,
// then end_chunk its CRC-32 (of type and data).
size_t begin_chunk(std::vector<unsigned char>& png, const char type[4], size_t size) {
    const size_t at = png.size();
    png.resize(at + 8);
    put_u32(png.data() + at, static_cast<uint32_t>(size));
    std::memcpy(png.data() + at + 4, type, 4);
    return at;
}

void end_chunk(std::vector<unsigned char>& png, size_t at) {
    unsigned char crc[4];
    put_u32(crc, libdeflate_crc32(0, png.data() + at + 4, png.size() - at - 4));
    png.insert(png.end(), crc, crc + 4);
}

void append_chunk(std::vector<unsigned char>& png, const char type[4], const unsigned char* data, size_t size) {
    const size_t at = begin_chunk(png, type, size);
    png.insert(png.end(), data, data + size);
    end_chunk(png, at);
}

// The IDAT chunk: the zlib stream (RFC 1950: header, the bands' deflate
// data in order, the Adler-32 of all filtered bytes) in one chunk, up to
// 2^31 - 1 bytes, far above the image limits.
void append_idat(std::vector<unsigned char>& png, const Bands& bands, const std::vector<BandOut>& out,
                 const std::vector<BandScratch>& scratch, int height) {
    size_t deflated = 0;
    uint32_t adler = 1;  // of nothing
    for (int b = 0; b < bands.count; ++b) {
        deflated += out[b].size;
        adler = adler32_combine(adler, out[b].adler, bands.bytes(b, height));
    }
    // 0x78 0x01: deflate with a 32 KiB window, "fastest" level, check bits.
    static const unsigned char zlib_header[2] = {0x78, 0x01};
    const size_t at = begin_chunk(png, "IDAT", 2 + deflated + 4);
    png.insert(png.end(), zlib_header, zlib_header + 2);
    for (const BandOut& band : out) {
        const unsigned char* from = scratch[band.worker].kept + band.at;
        png.insert(png.end(), from, from + band.size);
    }
    unsigned char trailer[4];
    put_u32(trailer, adler);
    png.insert(png.end(), trailer, trailer + 4);
    end_chunk(png, at);
}

// The whole file around the bands' deflate bytes.
std::vector<unsigned char> png_file(const Image& image, const Bands& bands, const std::vector<BandOut>& out,
                                    const std::vector<BandScratch>& scratch) {
    static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char ihdr[13];
    put_u32(ihdr, static_cast<uint32_t>(image.width));
    put_u32(ihdr + 4, static_cast<uint32_t>(image.height));
    ihdr[8] = 8, ihdr[9] = 2;               // 8 bits per channel, truecolour (RGB)
    ihdr[10] = ihdr[11] = ihdr[12] = 0;     // deflate, adaptive filtering, no interlace
    std::vector<unsigned char> png(signature, signature + 8);
    size_t deflated = 0;
    for (const BandOut& b : out) deflated += b.size;
    png.reserve(8 + 25 + 12 + 6 + deflated + 12);
    append_chunk(png, "IHDR", ihdr, sizeof ihdr);
    append_idat(png, bands, out, scratch, image.height);
    append_chunk(png, "IEND", nullptr, 0);
    return png;
}

}  // namespace

std::vector<unsigned char> encode_png(const Image& image, int threads) {
    Bands bands;
    bands.row_bytes = static_cast<size_t>(image.width) * 3 + 1;
    const int height = std::max(1, image.height);  // a 0-row image is one empty band
    bands.rows = std::min(png_rows_per_band(bands.row_bytes), height);
    bands.count = (height + bands.rows - 1) / bands.rows;
    EncoderPool& shared = encoder_pool();
    std::unique_lock<std::mutex> lock(shared.busy, std::try_to_lock);
    if (!lock) {  // another thread is encoding: this one alone, same bytes
        WorkerPool unused;  // one worker runs on the caller and starts no thread
        std::vector<BandScratch> own(1);
        return png_file(image, bands, deflate_bands(image, bands, unused, 1, own), own);
    }
    std::vector<unsigned char> png =
        png_file(image, bands, deflate_bands(image, bands, shared.pool, threads, shared.scratch), shared.scratch);
    // Kept for the next encode up to 4K-sized images; a larger block (a
    // 16384 x 16384 image reserves 800 MB) is given back.
    for (BandScratch& s : shared.scratch)
        if (s.block.size() > kept_scratch_bytes) s.block = FrameVector<unsigned char>();
    return png;
}

}  // namespace shadelab
