// obj_load_plain.cpp — the plain-OBJ parse of obj_load_plain.hpp.
//
// Every rule here is tinyobjloader's (tiny_obj_loader.h, LoadObj), kept
// for the lines it calls plain; each place where tinyobjloader would do
// something else (a default value, a warning, an error, a prefix read as
// the number) is a line this parser refuses, so the caller starts over.
#include "scene/obj_load_plain.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>

namespace shadelab::obj_plain {

namespace {

// tinyobjloader's table of 10^-k for the first decimals.
constexpr double pow_lut[] = {1.0, 0.1, 0.01, 0.001, 0.0001, 0.00001, 0.000001, 0.0000001};
constexpr int lut_entries = sizeof pow_lut / sizeof pow_lut[0];

// x as rounded to double, never fused into an FMA with what comes next:
// this build contracts a*b+c (-ffp-contract=fast) and tinyobjloader's
// does not, so each product and sum of read_real is rounded on its own.
inline double rounded(double x) {
#if defined(__x86_64__) || defined(__i386__)
    asm("" : "+x"(x));  // x must be in an SSE register here: an opaque value to the optimiser
    return x;
#else
    volatile double kept = x;
    return kept;
#endif
}

inline bool is_digit(char c) { return static_cast<unsigned>(c - '0') < 10u; }
inline bool is_blank(char c) { return c == ' ' || c == '\t'; }  // tinyobjloader's IS_SPACE

// The exponent digits of read_real from c; false where tinyobjloader
// fails, and where it would overflow int (undefined there: left to it).
bool read_exponent(const char*& c, const char* end, int& exponent) {
    ++c;  // the 'e' or 'E'
    bool negative = false;
    if (c != end && (*c == '+' || *c == '-')) negative = *c++ == '-';
    else if (c == end || !is_digit(*c)) return false;  // an empty exponent
    const char* from = c;
    for (; c != end && is_digit(*c); ++c) {
        const int d = *c - '0';
        if (exponent > 214748364 || (exponent == 214748364 && d > 7)) return false;
        exponent = exponent * 10 + d;
    }
    if (c == from) return false;
    if (negative) exponent = -exponent;
    return true;
}

}  // namespace

bool read_real(const char* s, const char* end, double& out) {
    if (s >= end) return false;
    const char* c = s;
    const bool negative = *c == '-';
    bool leading_dot = false;  // `.5`, `-.5`
    if (*c == '+' || *c == '-') {
        ++c;
        leading_dot = c != end && *c == '.';
    } else if (*c == '.') {
        leading_dot = true;
    } else if (!is_digit(*c)) {
        return false;
    }
    double mantissa = 0.0;
    if (!leading_dot) {
        const char* from = c;
        for (; c != end && is_digit(*c); ++c) mantissa = rounded(rounded(mantissa * 10) + (*c - '0'));
        if (c == from) return false;
    }
    if (c != end && *c == '.') {
        ++c;
        for (int read = 1; c != end && is_digit(*c); ++read, ++c) {
            const double scale = read < lut_entries ? pow_lut[read] : std::pow(10.0, -read);
            mantissa = rounded(mantissa + rounded((*c - '0') * scale));
        }
    }
    int exponent = 0;
    if (c != end && (*c == 'e' || *c == 'E') && !read_exponent(c, end, exponent)) return false;
    if (c != end) return false;  // tinyobjloader would read a prefix of the token
    const double magnitude = exponent ? std::ldexp(mantissa * std::pow(5.0, exponent), exponent) : mantissa;
    // A multiplication by -1, not a negation: 0e400 is 0 * inf, a NaN,
    // whose sign bit the product keeps where a negation would flip it.
    out = rounded(negative ? -1.0 : 1.0) * magnitude;
    return true;
}

namespace {

// The parse's state across blocks (which hold whole lines).
struct PlainParser {
    std::vector<double>& v;
    std::vector<double>& vn;
    std::vector<double>& vt;
    tinyobj::mesh_t& mesh;
    unsigned smoothing = 0;  // the current `s` group (0: off)

    bool line(const char*& c, const char* end);
    bool numbers(const char*& c, const char* end, std::vector<double>& to, int need, int most);
    bool face(const char*& c, const char* end);
    bool corner(const char*& c, const char* end, int nv, int nt, int nn);
    bool smoothing_group(const char*& c, const char* end);
};

inline bool at_line_end(const char* c, const char* end) { return c == end || *c == '\n' || *c == '\r'; }
inline char peek(const char* c, const char* end, size_t k) { return static_cast<size_t>(end - c) > k ? c[k] : '\n'; }
inline void skip_blanks(const char*& c, const char* end) {
    while (c != end && is_blank(*c)) ++c;
}
inline void skip_to_line_end(const char*& c, const char* end) {
    while (!at_line_end(c, end)) ++c;
}

// tinyobjloader's fixIndex: 1-based, or relative to the `n` read so far when negative.
inline int fix_index(int idx, int n) { return idx > 0 ? idx - 1 : n + idx; }

// One index of a corner: an optional '-' and 1 to 9 digits, not zero
// (tinyobjloader's atoi reads it whole; zero is its error).
bool read_index(const char*& c, const char* end, int& idx) {
    const bool negative = c != end && *c == '-';
    if (negative) ++c;
    const char* from = c;
    int x = 0;
    for (; c != end && is_digit(*c) && c - from < 9; ++c) x = x * 10 + (*c - '0');
    if (c == from || x == 0 || (c != end && is_digit(*c))) return false;
    idx = negative ? -x : x;
    return true;
}

// `count` numbers (need <= count <= most; those past `need` are read but
// not kept, as tinyobjloader ignores them), then the line's end.
bool PlainParser::numbers(const char*& c, const char* end, std::vector<double>& to, int need, int most) {
    int count = 0;
    for (skip_blanks(c, end); !at_line_end(c, end); skip_blanks(c, end)) {
        const char* from = c;
        while (!at_line_end(c, end) && !is_blank(*c)) ++c;
        double x = 0.0;
        if (++count > most || !read_real(from, c, x)) return false;
        if (count <= need) to.push_back(x);
    }
    return count >= need;
}

// One face corner v, v/vt, v//vn or v/vt/vn, ended by a blank or the line's end.
bool PlainParser::corner(const char*& c, const char* end, int nv, int nt, int nn) {
    tinyobj::index_t ix{-1, -1, -1};
    int x = 0;
    if (!read_index(c, end, x)) return false;
    ix.vertex_index = fix_index(x, nv);
    if (c != end && *c == '/') {
        ++c;
        const bool no_vt = c != end && *c == '/';
        if (!no_vt) {
            if (!read_index(c, end, x)) return false;
            ix.texcoord_index = fix_index(x, nt);
        }
        if (c != end && *c == '/') {
            ++c;
            if (!read_index(c, end, x)) return false;
            ix.normal_index = fix_index(x, nn);
        } else if (no_vt) {
            return false;
        }
    }
    if (!at_line_end(c, end) && !is_blank(*c)) return false;
    mesh.indices.push_back(ix);
    return true;
}

// An `f` line of 3 to 255 corners (fewer is tinyobjloader's warning, more
// does not fit its per-face count).
bool PlainParser::face(const char*& c, const char* end) {
    const size_t first = mesh.indices.size();
    const int nv = static_cast<int>(v.size() / 3), nn = static_cast<int>(vn.size() / 3);
    const int nt = static_cast<int>(vt.size() / 2);
    for (skip_blanks(c, end); !at_line_end(c, end); skip_blanks(c, end))
        if (!corner(c, end, nv, nt, nn)) return false;
    const size_t count = mesh.indices.size() - first;
    if (count < 3 || count > 255) return false;
    mesh.num_face_vertices.push_back(static_cast<unsigned char>(count));
    mesh.smoothing_group_ids.push_back(smoothing);
    return true;
}

// `s off`, `s N` (N of 1 to 9 digits) or a bare `s` (no change).
bool PlainParser::smoothing_group(const char*& c, const char* end) {
    skip_blanks(c, end);
    if (at_line_end(c, end)) return true;
    if (peek(c, end, 0) == 'o' && peek(c, end, 1) == 'f' && peek(c, end, 2) == 'f') {
        c += 3;
        smoothing = 0;
    } else {
        const char* from = c;
        unsigned x = 0;
        for (; c != end && is_digit(*c) && c - from < 9; ++c) x = x * 10 + unsigned(*c - '0');
        if (c == from) return false;
        smoothing = x;
    }
    if (!at_line_end(c, end) && !is_blank(*c)) return false;
    skip_blanks(c, end);
    return at_line_end(c, end);
}

// One line from c (left at its end); false when it is not plain.
bool PlainParser::line(const char*& c, const char* end) {
    skip_blanks(c, end);
    if (at_line_end(c, end)) return true;
    const char k0 = *c, k1 = peek(c, end, 1);
    if (k0 == '#') return skip_to_line_end(c, end), true;
    if (k0 == 'v' && is_blank(k1)) return c += 2, numbers(c, end, v, 3, 3);
    if (k0 == 'v' && k1 == 'n' && is_blank(peek(c, end, 2))) return c += 3, numbers(c, end, vn, 3, 3);
    if (k0 == 'v' && k1 == 't' && is_blank(peek(c, end, 2))) return c += 3, numbers(c, end, vt, 2, 3);
    if (k0 == 'f' && is_blank(k1)) return c += 2, face(c, end);
    if (k0 == 's' && is_blank(k1)) return c += 2, smoothing_group(c, end);
    if (k0 == 'o' && is_blank(k1)) return skip_to_line_end(c, end), true;
    if (k0 == 'g' && is_blank(k1)) {  // a named group (an empty name is tinyobjloader's warning)
        c += 2;
        skip_blanks(c, end);
        if (at_line_end(c, end)) return false;
        return skip_to_line_end(c, end), true;
    }
    return false;
}

// The lines of text, each ended as tinyobjloader's safeGetline ends it:
// "\n", "\r\n" or a lone "\r".
bool parse_lines(PlainParser& parser, std::string_view text) {
    const char* c = text.data();
    const char* end = c + text.size();
    while (c != end) {
        if (!parser.line(c, end)) return false;
        if (c == end) break;
        if (*c++ == '\r' && c != end && *c == '\n') ++c;  // c was at '\n' or '\r'
    }
    return true;
}

// Runs `feed` (which calls parse_lines on each piece of text) and files
// the shape away.
template <class Feed>
bool parse_into(obj_mesh::Parsed& p, Feed&& feed) {
    tinyobj::shape_t shape;
    PlainParser parser{p.attrib.vertices, p.attrib.normals, p.attrib.texcoords, shape.mesh};
    if (!feed(parser)) return false;
    if (!shape.mesh.indices.empty()) p.shapes.push_back(std::move(shape));
    return true;
}

}  // namespace

bool parse_plain_obj(obj_scan::ScannedObj& scanned, obj_mesh::Parsed& p) {
    return parse_into(p, [&](PlainParser& parser) {
        for (std::string_view block; scanned.next_block(block);)
            if (!parse_lines(parser, block)) return false;
        return true;
    });
}

bool parse_plain_text(std::string_view text, obj_mesh::Parsed& p) {
    return parse_into(p, [&](PlainParser& parser) { return parse_lines(parser, text); });
}

}  // namespace shadelab::obj_plain
