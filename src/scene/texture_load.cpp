// texture_load.cpp — image files in (stb_image), linear-light RGBA
// textures with their mip chains out.
#include "scene/texture_load.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <stb_image.h>

#include "shadelab/image.hpp"

namespace shadelab {

namespace {

bool fail(std::string* why, const std::string& text) {
    if (why) *why = text;
    return false;
}

// stb_image's own reason, in parentheses. Some of its failure paths leave
// a pointer to bytes that are not text (found by fuzz_image), so only a
// short printable reason is quoted; the message must stay one line.
std::string stb_reason() {
    const char* r = stbi_failure_reason();
    if (!r) return {};
    std::string text;
    for (size_t k = 0; r[k] != '\0'; ++k) {
        const unsigned char c = static_cast<unsigned char>(r[k]);
        if (c < 0x20 || c > 0x7e || k >= 60) return {};
        text += static_cast<char>(c);
    }
    return text.empty() ? text : " (" + text + ")";
}

// What the header says, before anything is decoded.
struct Header {
    int width = 0, height = 0, channels = 0;
    bool sixteen = false;
};

// Bytes of all levels as float RGBA, each level half the one before
// (rounded down, at least 1) down to 1x1; exact in 64 bits for any sides
// up to INT_MAX.
uint64_t mip_chain_bytes(int width, int height) {
    uint64_t total = 0;
    for (uint64_t w = static_cast<uint64_t>(width), h = static_cast<uint64_t>(height);;
         w = std::max<uint64_t>(1, w / 2), h = std::max<uint64_t>(1, h / 2)) {
        total += w * h * sizeof(glm::vec4);
        if (w == 1 && h == 1) return total;
    }
}

// The header checked against the limits of texture_load.hpp: stb_image
// allocates what the header says, so a hostile header must be refused
// before stbi_load sees it.
bool read_header(std::span<const uint8_t> bytes, Header& h, std::string* why) {
    if (bytes.empty()) return fail(why, "empty file");
    if (bytes.size() > static_cast<size_t>(INT_MAX)) return fail(why, "file too large for stb_image (over 2 GiB)");
    const int len = static_cast<int>(bytes.size());
    if (!stbi_info_from_memory(bytes.data(), len, &h.width, &h.height, &h.channels))
        return fail(why, "not an image stb_image can read" + stb_reason());
    if (h.width <= 0 || h.height <= 0) return fail(why, "image has a zero side");
    if (h.width > max_texture_side || h.height > max_texture_side)
        return fail(why, "image is " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                             ", a side over " + std::to_string(max_texture_side) + " (max_texture_side)");
    if (mip_chain_bytes(h.width, h.height) > max_texture_bytes)
        return fail(why, "image is " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                             ": its mip chain would take over " + std::to_string(max_texture_bytes >> 20) +
                             " MiB (max_texture_bytes)");
    if (h.channels < 1 || h.channels > 4) return fail(why, "image has an unsupported channel count");
    h.sixteen = stbi_is_16_bit_from_memory(bytes.data(), len) != 0;
    return true;
}

// 8-bit sRGB to linear, exact curve (IEC 61966-2-1), once per process.
const std::array<float, 256>& srgb8_table() {
    static const std::array<float, 256> table = [] {
        std::array<float, 256> t{};
        for (int k = 0; k < 256; ++k) t[k] = static_cast<float>(linear_from_srgb(k / 255.0));
        return t;
    }();
    return table;
}

// One channel value of the file to linear light: sRGB-decoded or not
// (alpha never is); 8-bit through the table, 16-bit through the curve.
template <class T>
float decode_value(T v, bool srgb) {
    if constexpr (sizeof(T) == 1) return srgb ? srgb8_table()[v] : static_cast<float>(v) / 255.0f;
    else {
        const double x = static_cast<double>(v) / 65535.0;
        return static_cast<float>(srgb ? linear_from_srgb(x) : x);
    }
}

// stb's RGBA rows (row 0 at the top) into level 0 (row 0 at the bottom).
template <class T>
void fill_level0(const T* px, TexelEncoding encoding, MipLevel& level) {
    const bool srgb = encoding == TexelEncoding::srgb;
    const size_t w = static_cast<size_t>(level.width);
    level.texels.resize(w * static_cast<size_t>(level.height));
    for (int y = 0; y < level.height; ++y) {
        const T* row = px + static_cast<size_t>(level.height - 1 - y) * w * 4;
        glm::vec4* out = &level.texels[static_cast<size_t>(y) * w];
        for (size_t x = 0; x < w; ++x, row += 4)
            out[x] = {decode_value(row[0], srgb), decode_value(row[1], srgb), decode_value(row[2], srgb),
                      decode_value(row[3], false)};
    }
}

struct StbFree {
    void operator()(void* p) const { stbi_image_free(p); }
};

// Decodes the pixels the header announced into level 0 of `t`.
bool decode_pixels(std::span<const uint8_t> bytes, const Header& h, TexelEncoding encoding, Texture& t,
                   std::string* why) {
    const int len = static_cast<int>(bytes.size());
    int w = 0, hh = 0, comp = 0;
    std::unique_ptr<void, StbFree> px(
        h.sixteen ? static_cast<void*>(stbi_load_16_from_memory(bytes.data(), len, &w, &hh, &comp, 4))
                  : static_cast<void*>(stbi_load_from_memory(bytes.data(), len, &w, &hh, &comp, 4)));
    if (!px) return fail(why, "cannot decode the image" + stb_reason());
    if (w != h.width || hh != h.height) return fail(why, "image size differs from its header");
    t.levels.assign(1, MipLevel{w, hh, {}});
    if (h.sixteen) fill_level0(static_cast<const uint16_t*>(px.get()), encoding, t.levels[0]);
    else fill_level0(static_cast<const uint8_t*>(px.get()), encoding, t.levels[0]);
    return true;
}

// The source texels one coarser texel covers along one axis, with their
// weights: coarse texel i spans [i*n/n2, (i+1)*n/n2) in fine texels, so
// for an odd n it takes fractions of the texels at its ends. Integer
// arithmetic in units of 1/n2 fine texels keeps the weights exact.
struct AxisWeights {
    int first = 0, count = 0;
    std::array<float, 4> w{};
};

std::vector<AxisWeights> axis_weights(int n, int n2) {
    std::vector<AxisWeights> out(static_cast<size_t>(n2));
    for (int64_t i = 0; i < n2; ++i) {
        const int64_t lo = i * n, hi = (i + 1) * n;  // in units of 1/n2 fine texels
        AxisWeights& a = out[static_cast<size_t>(i)];
        a.first = static_cast<int>(lo / n2);
        const int last = static_cast<int>((hi - 1) / n2);
        a.count = last - a.first + 1;  // at most 3 when n2 = max(1, n/2)
        for (int k = 0; k < a.count; ++k) {
            const int64_t j = a.first + k;
            const int64_t overlap = std::min(hi, (j + 1) * n2) - std::max(lo, j * n2);
            a.w[static_cast<size_t>(k)] = static_cast<float>(static_cast<double>(overlap) / n);
        }
    }
    return out;
}

// One level down: an exact box filter (the coarse texel's area), done
// separably, rows first, in linear light.
MipLevel reduce(const MipLevel& fine) {
    const int w2 = std::max(1, fine.width / 2), h2 = std::max(1, fine.height / 2);
    const std::vector<AxisWeights> wx = axis_weights(fine.width, w2), wy = axis_weights(fine.height, h2);
    std::vector<glm::vec4> rows(static_cast<size_t>(w2) * fine.height);
    for (int y = 0; y < fine.height; ++y) {
        const glm::vec4* src = &fine.texels[static_cast<size_t>(y) * fine.width];
        for (int i = 0; i < w2; ++i) {
            glm::vec4 sum(0.0f);
            for (int k = 0; k < wx[i].count; ++k) sum += wx[i].w[k] * src[wx[i].first + k];
            rows[static_cast<size_t>(y) * w2 + i] = sum;
        }
    }
    MipLevel out{w2, h2, std::vector<glm::vec4>(static_cast<size_t>(w2) * h2)};
    for (int j = 0; j < h2; ++j)
        for (int i = 0; i < w2; ++i) {
            glm::vec4 sum(0.0f);
            for (int k = 0; k < wy[j].count; ++k) sum += wy[j].w[k] * rows[static_cast<size_t>(wy[j].first + k) * w2 + i];
            out.texels[static_cast<size_t>(j) * w2 + i] = sum;
        }
    return out;
}

// The whole file, if it is a regular one. stat comes first: a FIFO or a
// device is refused without being opened (opening a FIFO blocks); the
// open is non-blocking and fstat checks again, in case the path changed
// in between.
bool read_regular_file(const std::string& path, std::vector<uint8_t>& out, std::string* why) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return fail(why, std::string("cannot open file: ") + std::strerror(errno));
    if (S_ISDIR(st.st_mode)) return fail(why, "is a directory, not an image file");
    if (!S_ISREG(st.st_mode)) return fail(why, "not a regular file");
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return fail(why, std::string("cannot open file: ") + std::strerror(errno));
    const bool regular = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
    const bool too_big = regular && static_cast<uint64_t>(st.st_size) > max_texture_bytes;
    if (regular && !too_big) out.resize(static_cast<size_t>(st.st_size));
    size_t got = 0;
    int read_errno = 0;
    while (regular && !too_big && got < out.size()) {
        const ssize_t r = ::read(fd, out.data() + got, out.size() - got);
        if (r < 0 && errno == EINTR) continue;
        if (r < 0) read_errno = errno;
        if (r <= 0) break;
        got += static_cast<size_t>(r);
    }
    ::close(fd);
    if (!regular) return fail(why, "not a regular file");
    if (too_big) return fail(why, "file larger than " + std::to_string(max_texture_bytes >> 20) + " MiB");
    if (read_errno != 0) return fail(why, std::string("cannot read file: ") + std::strerror(read_errno));
    if (got != out.size()) return fail(why, "file shrank while being read");
    return true;
}

}  // namespace

void build_mip_chain(Texture& texture) {
    if (texture.levels.empty()) return;
    texture.levels.resize(1);
    while (texture.levels.back().width > 1 || texture.levels.back().height > 1)
        texture.levels.push_back(reduce(texture.levels.back()));
}

SharedTexture decode_texture(std::span<const uint8_t> bytes, const std::string& name, TexelEncoding encoding,
                             std::string* why) {
    Header h;
    if (!read_header(bytes, h, why)) return nullptr;
    auto t = std::make_shared<Texture>();
    t->path = name;
    t->channels = h.channels;
    t->bits = h.sixteen ? 16 : 8;
    t->encoding = encoding;
    if (!decode_pixels(bytes, h, encoding, *t, why)) return nullptr;
    build_mip_chain(*t);
    return t;
}

SharedTexture load_texture(const std::string& path, TexelEncoding encoding, std::string* why) {
    std::vector<uint8_t> bytes;
    if (!read_regular_file(path, bytes, why)) return nullptr;
    return decode_texture(bytes, path, encoding, why);
}

}  // namespace shadelab
