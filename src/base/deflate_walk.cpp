// deflate_walk.cpp — walk_deflate of deflate_walk.hpp: block headers,
// stored lengths and canonical Huffman codes as RFC 1951 defines them,
// decoded a bit at a time (the way zlib's contrib/puff does: simple, and
// fast enough for the ~100 KB a band compresses to).
#include "base/deflate_walk.hpp"

#include <cstdint>

namespace shadelab {

namespace {

struct Bits {
    const unsigned char* data;
    size_t size, pos = 0;  // pos in bits
    bool bad = false;
    unsigned get(int n) {  // n bits, least significant first
        unsigned v = 0;
        for (int i = 0; i < n; ++i, ++pos) {
            if (pos >= size * 8) return bad = true, 0;
            v |= ((data[pos >> 3] >> (pos & 7)) & 1u) << i;
        }
        return v;
    }
};

struct Huffman {
    uint16_t count[16] = {};  // codes of each length
    uint16_t symbol[320] = {};
    bool build(const uint8_t* lengths, int n) {
        uint16_t offs[16] = {};
        for (int s = 0; s < n; ++s) ++count[lengths[s]];
        count[0] = 0;
        for (int len = 1; len < 16; ++len) offs[len] = static_cast<uint16_t>(offs[len - 1] + count[len - 1]);
        for (int s = 0; s < n; ++s)
            if (lengths[s]) symbol[offs[lengths[s]]++] = static_cast<uint16_t>(s);
        return true;
    }
    int decode(Bits& in) const {  // canonical codes: first code of each length, then the index
        int code = 0, first = 0, index = 0;
        for (int len = 1; len < 16; ++len) {
            code |= static_cast<int>(in.get(1));
            const int c = count[len];
            if (code - c < first) return symbol[index + (code - first)];
            index += c, first += c, first <<= 1, code <<= 1;
        }
        in.bad = true;
        return -1;
    }
};

constexpr uint16_t length_extra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
constexpr uint16_t dist_extra[30] = {0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

// The symbols of one Huffman block up to its end-of-block code; only the
// extra bits of lengths and distances are read, nothing is copied.
bool skip_codes(Bits& in, const Huffman& lit, const Huffman& dist) {
    for (;;) {
        const int s = lit.decode(in);
        if (in.bad || s > 285) return false;
        if (s == 256) return true;
        if (s < 256) continue;
        in.get(length_extra[s - 257]);
        const int d = dist.decode(in);
        if (in.bad || d > 29) return false;
        in.get(dist_extra[d]);
    }
}

void fixed_tables(Huffman& lit, Huffman& dist) {
    uint8_t l[288];
    for (int s = 0; s < 288; ++s) l[s] = s < 144 ? 8 : s < 256 ? 9 : s < 280 ? 7 : 8;
    lit.build(l, 288);
    uint8_t d[30];
    for (uint8_t& x : d) x = 5;
    dist.build(d, 30);
}

// A dynamic block's code lengths (RFC 1951, 3.2.7) into `lit` and `dist`.
bool dynamic_tables(Bits& in, Huffman& lit, Huffman& dist) {
    static constexpr uint8_t order[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
    const int nlen = static_cast<int>(in.get(5)) + 257, ndist = static_cast<int>(in.get(5)) + 1;
    const int ncode = static_cast<int>(in.get(4)) + 4;
    if (nlen > 286 || ndist > 30) return false;
    uint8_t lengths[320] = {};
    for (int i = 0; i < ncode; ++i) lengths[order[i]] = static_cast<uint8_t>(in.get(3));
    Huffman lencode;
    lencode.build(lengths, 19);
    for (int i = 0; i < nlen + ndist;) {
        const int s = lencode.decode(in);
        if (in.bad || s < 0) return false;
        if (s < 16) {
            lengths[i++] = static_cast<uint8_t>(s);
            continue;
        }
        if (s == 16 && i == 0) return false;
        const uint8_t value = s == 16 ? lengths[i - 1] : 0;
        int repeat = s == 16 ? 3 + static_cast<int>(in.get(2)) : s == 17 ? 3 + static_cast<int>(in.get(3))
                                                                       : 11 + static_cast<int>(in.get(7));
        if (i + repeat > nlen + ndist) return false;
        while (repeat--) lengths[i++] = value;
    }
    lit.build(lengths, nlen);
    dist.build(lengths + nlen, ndist);
    return !in.bad;
}

}  // namespace

DeflateEnd walk_deflate(const unsigned char* data, size_t size) {
    Bits in{data, size};
    for (;;) {
        const size_t header = in.pos;
        const unsigned final = in.get(1), type = in.get(2);
        if (in.bad || type == 3) return {};
        if (type == 0) {
            in.pos = (in.pos + 7) / 8 * 8;
            const unsigned len = in.get(16), nlen = in.get(16);
            if (in.bad || (len ^ 0xffffu) != nlen || in.pos / 8 + len > size) return {};
            in.pos += size_t{len} * 8;
        } else {
            Huffman lit, dist;
            if (type == 1) fixed_tables(lit, dist);
            else if (!dynamic_tables(in, lit, dist)) return {};
            if (!skip_codes(in, lit, dist)) return {};
        }
        if (final) return {header, in.pos, true};
    }
}

}  // namespace shadelab
