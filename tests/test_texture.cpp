// test_texture.cpp — texture loading (formats, sRGB, the V flip, hostile
// files), mip chains, filtering (conventions, level of detail,
// anisotropy), tangent frames, normal and bump maps.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <stb_image_write.h>

#include "scene/tangent_frame.hpp"
#include "scene/texture_filter.hpp"
#include "scene/texture_lod.hpp"
#include "scene/texture_load.hpp"
#include "shade/normal_map.hpp"
#include "shadelab/geometry.hpp"
#include "temp_dir.hpp"

namespace shadelab {
namespace {

using Bytes = std::vector<uint8_t>;
constexpr float inf = std::numeric_limits<float>::infinity();
constexpr float nan_f = std::numeric_limits<float>::quiet_NaN();

// ---------------------------------------------------------------- handmade PNG files

void put32(Bytes& b, uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<uint8_t>(v >> s));
}

uint32_t crc32(const uint8_t* p, size_t n) {  // the PNG/zlib CRC (polynomial 0xEDB88320)
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

void chunk(Bytes& png, const char* type, const Bytes& data) {
    put32(png, static_cast<uint32_t>(data.size()));
    Bytes body(type, type + 4);
    body.insert(body.end(), data.begin(), data.end());
    png.insert(png.end(), body.begin(), body.end());
    put32(png, crc32(body.data(), body.size()));
}

// A zlib stream of stored (uncompressed) deflate blocks, with its Adler-32.
Bytes zlib_stored(const Bytes& raw) {
    Bytes z = {0x78, 0x01};
    size_t at = 0;
    do {
        const size_t n = std::min<size_t>(raw.size() - at, 65535);
        z.push_back(at + n == raw.size() ? 1 : 0);  // BFINAL, BTYPE 00
        z.push_back(static_cast<uint8_t>(n));
        z.push_back(static_cast<uint8_t>(n >> 8));
        z.push_back(static_cast<uint8_t>(~n));
        z.push_back(static_cast<uint8_t>(~n >> 8));
        z.insert(z.end(), raw.begin() + static_cast<long>(at), raw.begin() + static_cast<long>(at + n));
        at += n;
    } while (at < raw.size());
    uint32_t a = 1, b = 0;
    for (const uint8_t v : raw) a = (a + v) % 65521, b = (b + a) % 65521;
    put32(z, (b << 16) | a);
    return z;
}

struct PngSpec {
    uint32_t width = 1, height = 1;
    uint8_t depth = 8, colour = 2;  // colour type: 0 grey, 2 RGB, 3 palette, 4 grey+alpha, 6 RGBA
    Bytes rows;                      // scanlines, top row first, without filter bytes
    Bytes plte, trns;
    bool idat = true;
};

Bytes make_png(const PngSpec& s) {
    Bytes png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    Bytes ihdr;
    put32(ihdr, s.width);
    put32(ihdr, s.height);
    ihdr.insert(ihdr.end(), {s.depth, s.colour, 0, 0, 0});
    chunk(png, "IHDR", ihdr);
    if (!s.plte.empty()) chunk(png, "PLTE", s.plte);
    if (!s.trns.empty()) chunk(png, "tRNS", s.trns);
    if (s.idat) {
        const size_t stride = s.rows.size() / s.height;
        Bytes raw;
        for (uint32_t y = 0; y < s.height; ++y) {
            raw.push_back(0);  // filter type None
            raw.insert(raw.end(), s.rows.begin() + static_cast<long>(y * stride),
                       s.rows.begin() + static_cast<long>((y + 1) * stride));
        }
        chunk(png, "IDAT", zlib_stored(raw));
    }
    chunk(png, "IEND", {});
    return png;
}

// ---------------------------------------------------------------- helpers

void append_bytes(void* context, void* data, int size) {
    auto* out = static_cast<Bytes*>(context);
    out->insert(out->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
}

// stb_image_write's PNG of 8-bit RGBA pixels, top row first.
Bytes stb_png(int w, int h, const Bytes& rgba) {
    Bytes out;
    EXPECT_TRUE(stbi_write_png_to_func(append_bytes, &out, w, h, 4, rgba.data(), w * 4));
    return out;
}

void write_file(const std::string& path, const Bytes& b) {
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<long>(b.size()));
}

SharedTexture decode(const Bytes& b, TexelEncoding enc, std::string* why = nullptr) {
    std::string local;
    SharedTexture t = decode_texture(b, "test", enc, why ? why : &local);
    if (!t && !why) ADD_FAILURE() << "decode failed: " << local;
    return t;
}

// A texture from its level 0, with or without the mip chain.
Texture make_texture(int w, int h, const std::vector<glm::vec4>& texels, bool mips = true) {
    Texture t;
    t.levels.push_back(MipLevel{w, h, texels});
    if (mips) build_mip_chain(t);
    return t;
}

// A chain of the usual sizes whose level k holds (k, 0, 0, 1) everywhere:
// a trilinear read then returns lambda itself.
Texture level_index_texture(int w, int h) {
    Texture t = make_texture(w, h, std::vector<glm::vec4>(static_cast<size_t>(w) * h));
    for (size_t k = 0; k < t.levels.size(); ++k)
        for (glm::vec4& v : t.levels[k].texels) v = glm::vec4(static_cast<float>(k), 0, 0, 1);
    return t;
}

bool finite4(glm::vec4 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w); }

void expect_refused(const SharedTexture& t, const std::string& why, const std::string& needle = "") {
    EXPECT_EQ(t, nullptr);
    EXPECT_FALSE(why.empty());
    EXPECT_EQ(why.find('\n'), std::string::npos) << why;
    if (!needle.empty()) {
        EXPECT_NE(why.find(needle), std::string::npos) << why;
    }
}

glm::vec4 sample(const Texture& t, glm::vec2 uv, TextureFilter f, const TextureMap& map = {}) {
    return sample_texture(t, map, UvFootprint{uv, {0, 0}, {0, 0}}, f);
}

// ---------------------------------------------------------------- names, sizes

TEST(TextureNames, ParseFilterRoundTrips) {
    for (const TextureFilter f :
         {TextureFilter::nearest, TextureFilter::bilinear, TextureFilter::trilinear, TextureFilter::anisotropic})
        EXPECT_EQ(parse_filter(label(f)), f);
    EXPECT_FALSE(parse_filter("Trilinear"));
    EXPECT_FALSE(parse_filter(""));
    EXPECT_FALSE(parse_filter("linear"));
}

TEST(TextureBytes, CountsEveryLevel) {
    const Texture t = make_texture(4, 4, std::vector<glm::vec4>(16));
    EXPECT_EQ(t.bytes(), (16u + 4u + 1u) * sizeof(glm::vec4));
}

// ---------------------------------------------------------------- conventions

// 4x2 texels, red = column, green = row (row 0 is t in [0, 1/2)).
Texture grid4x2() {
    std::vector<glm::vec4> px;
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 4; ++i) px.push_back({float(i), float(j), 0, 1});
    return make_texture(4, 2, px);
}

TEST(TextureSample, TexelCentres) {
    const Texture t = grid4x2();
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 4; ++i) {
            const glm::vec2 c((i + 0.5f) / 4, (j + 0.5f) / 2);
            EXPECT_EQ(sample(t, c, TextureFilter::nearest), glm::vec4(i, j, 0, 1));
            EXPECT_EQ(sample(t, c, TextureFilter::bilinear), glm::vec4(i, j, 0, 1));
        }
    // Halfway between the centres of texels 1 and 2 (s = 1/2): their mean.
    EXPECT_FLOAT_EQ(sample(t, {0.5f, 0.25f}, TextureFilter::bilinear).r, 1.5f);
    // A quarter of a texel right of centre 0 (s = 0.125 + 0.0625).
    EXPECT_FLOAT_EQ(sample(t, {0.1875f, 0.25f}, TextureFilter::bilinear).r, 0.25f);
    // Nearest: texel i covers [i/4, (i+1)/4).
    EXPECT_EQ(sample(t, {0.2499f, 0.1f}, TextureFilter::nearest).r, 0.0f);
    EXPECT_EQ(sample(t, {0.25f, 0.1f}, TextureFilter::nearest).r, 1.0f);
}

TEST(TextureSample, RepeatAndClamp) {
    const Texture t = grid4x2();
    TextureMap clamp;
    clamp.clamp = true;
    // At s = 0 a repeating read blends the first and the last column.
    EXPECT_FLOAT_EQ(sample(t, {0.0f, 0.25f}, TextureFilter::bilinear).r, 1.5f);
    EXPECT_FLOAT_EQ(sample(t, {0.0f, 0.25f}, TextureFilter::bilinear, clamp).r, 0.0f);
    EXPECT_FLOAT_EQ(sample(t, {1.0f, 0.25f}, TextureFilter::bilinear, clamp).r, 3.0f);
    EXPECT_FLOAT_EQ(sample(t, {7.0f, -3.0f}, TextureFilter::bilinear, clamp).r, 3.0f);
    EXPECT_FLOAT_EQ(sample(t, {7.0f, -3.0f}, TextureFilter::bilinear, clamp).g, 0.0f);
    // Repeat is floor-mod: -0.875 reads like 0.125, 5.375 like 0.375.
    EXPECT_EQ(sample(t, {-0.875f, 0.25f}, TextureFilter::bilinear), sample(t, {0.125f, 0.25f}, TextureFilter::bilinear));
    EXPECT_EQ(sample(t, {5.375f, -1.75f}, TextureFilter::bilinear), sample(t, {0.375f, 0.25f}, TextureFilter::bilinear));
    EXPECT_EQ(sample(t, {-0.01f, 0.25f}, TextureFilter::nearest).r, 3.0f);
    EXPECT_EQ(sample(t, {-1e-12f, 0.25f}, TextureFilter::nearest).r, 3.0f);  // folds to 1.0 in float: last texel
}

TEST(TextureSample, OffsetAndScale) {
    const Texture t = grid4x2();
    TextureMap map;
    map.scale = {2.0f, 1.0f};
    map.offset = {0.125f, 0.0f};
    // s = 0.25 * 2 + 0.125 = 0.625: the centre of texel 2.
    EXPECT_EQ(sample(t, {0.25f, 0.25f}, TextureFilter::bilinear, map).r, 2.0f);
}

TEST(TextureSample, NonFiniteAndHugeStayFinite) {
    const Texture t = grid4x2();
    TextureMap clamp;
    clamp.clamp = true;
    const float values[] = {nan_f, inf, -inf, 1e30f, -1e30f, 3e38f, 0.0f};
    for (const TextureFilter f :
         {TextureFilter::nearest, TextureFilter::bilinear, TextureFilter::trilinear, TextureFilter::anisotropic})
        for (const float a : values)
            for (const float d : values)
                for (const TextureMap& map : {TextureMap{}, clamp}) {
                    const glm::vec4 v = sample_texture(t, map, UvFootprint{{a, 0.3f}, {d, 0.0f}, {0.0f, d}}, f);
                    EXPECT_TRUE(finite4(v)) << label(f) << " " << a << " " << d;
                }
    EXPECT_EQ(sample(t, {nan_f, 0.5f}, TextureFilter::bilinear), t.levels[0].texels[0]);
}

// ---------------------------------------------------------------- loading

TEST(TextureLoad, RowsFlippedSoTZeroIsTheBottom) {
    // 1x2: the top row red, the bottom row blue.
    const Bytes png = stb_png(1, 2, {255, 0, 0, 255, 0, 0, 255, 255});
    const SharedTexture t = decode(png, TexelEncoding::linear);
    ASSERT_TRUE(t);
    EXPECT_EQ(sample(*t, {0.5f, 0.9f}, TextureFilter::nearest), glm::vec4(1, 0, 0, 1));
    EXPECT_EQ(sample(*t, {0.5f, 0.1f}, TextureFilter::nearest), glm::vec4(0, 0, 1, 1));
    EXPECT_EQ(t->channels, 4);
    EXPECT_EQ(t->bits, 8);
    EXPECT_EQ(t->path, "test");
}

TEST(TextureLoad, SrgbDecodeAndLinearAlpha) {
    const Bytes png = stb_png(1, 1, {128, 0, 255, 128});
    const SharedTexture s = decode(png, TexelEncoding::srgb), l = decode(png, TexelEncoding::linear);
    ASSERT_TRUE(s && l);
    const glm::vec4 a = s->levels[0].texels[0], b = l->levels[0].texels[0];
    EXPECT_NEAR(a.r, 0.2158605, 1e-6);  // ((128/255 + 0.055)/1.055)^2.4
    EXPECT_EQ(a.g, 0.0f);
    EXPECT_EQ(a.b, 1.0f);
    EXPECT_FLOAT_EQ(a.a, 128.0f / 255.0f);  // alpha is never sRGB
    EXPECT_FLOAT_EQ(b.r, 128.0f / 255.0f);
    EXPECT_EQ(s->encoding, TexelEncoding::srgb);
    // The linear segment: 10/255 / 12.92.
    const SharedTexture dark = decode(stb_png(1, 1, {10, 10, 10, 255}), TexelEncoding::srgb);
    ASSERT_TRUE(dark);
    EXPECT_NEAR(dark->levels[0].texels[0].r, 10.0 / 255.0 / 12.92, 1e-8);
}

TEST(TextureLoad, SixteenBitPng) {
    PngSpec s;
    s.width = 2;
    s.depth = 16;
    s.colour = 2;
    s.rows = {0x80, 0x00, 0xff, 0xff, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x12, 0x34};
    const SharedTexture t = decode(make_png(s), TexelEncoding::linear);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->bits, 16);
    EXPECT_EQ(t->channels, 3);
    const glm::vec4 a = t->levels[0].texels[0], b = t->levels[0].texels[1];
    EXPECT_FLOAT_EQ(a.r, 32768.0f / 65535.0f);
    EXPECT_EQ(a.g, 1.0f);
    EXPECT_FLOAT_EQ(a.b, 1.0f / 65535.0f);  // 8 bits could not hold it
    EXPECT_EQ(a.a, 1.0f);
    EXPECT_FLOAT_EQ(b.b, 0x1234 / 65535.0f);
    const SharedTexture srgb = decode(make_png(s), TexelEncoding::srgb);
    ASSERT_TRUE(srgb);
    EXPECT_NEAR(srgb->levels[0].texels[0].r, std::pow((32768.0 / 65535.0 + 0.055) / 1.055, 2.4), 1e-6);
}

TEST(TextureLoad, PalettePng) {
    PngSpec s;
    s.width = 3;
    s.colour = 3;
    s.plte = {255, 0, 0, 0, 255, 0, 0, 0, 255};
    s.rows = {2, 0, 1};
    SharedTexture t = decode(make_png(s), TexelEncoding::linear);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->channels, 3);
    EXPECT_EQ(t->levels[0].texels[0], glm::vec4(0, 0, 1, 1));
    EXPECT_EQ(t->levels[0].texels[1], glm::vec4(1, 0, 0, 1));
    EXPECT_EQ(t->levels[0].texels[2], glm::vec4(0, 1, 0, 1));
    s.trns = {255, 0};  // entry 1 transparent, the rest opaque
    t = decode(make_png(s), TexelEncoding::linear);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->channels, 4);
    EXPECT_EQ(t->levels[0].texels[2], glm::vec4(0, 1, 0, 0));
    EXPECT_EQ(t->levels[0].texels[0].a, 1.0f);
}

TEST(TextureLoad, GreyAndGreyAlpha) {
    PngSpec g;
    g.width = 2;
    g.colour = 0;
    g.rows = {51, 255};
    const SharedTexture grey = decode(make_png(g), TexelEncoding::linear);
    ASSERT_TRUE(grey);
    EXPECT_EQ(grey->channels, 1);
    EXPECT_EQ(grey->levels[0].texels[0], glm::vec4(0.2f, 0.2f, 0.2f, 1.0f));
    PngSpec ga = g;
    ga.colour = 4;
    ga.rows = {51, 102, 255, 0};
    const SharedTexture alpha = decode(make_png(ga), TexelEncoding::linear);
    ASSERT_TRUE(alpha);
    EXPECT_EQ(alpha->channels, 2);
    EXPECT_EQ(alpha->levels[0].texels[0], glm::vec4(0.2f, 0.2f, 0.2f, 0.4f));
    EXPECT_EQ(alpha->levels[0].texels[1], glm::vec4(1.0f, 1.0f, 1.0f, 0.0f));
}

TEST(TextureLoad, TgaBmpJpegFromFiles) {
    TempDir dir("shadelab_tex_");
    Bytes rgb;
    for (int k = 0; k < 8 * 4; ++k) rgb.insert(rgb.end(), {200, 100, 50});
    const std::string tga = dir.path() + "/a.tga", bmp = dir.path() + "/a.bmp", jpg = dir.path() + "/a.jpg";
    ASSERT_TRUE(stbi_write_tga(tga.c_str(), 8, 4, 3, rgb.data()));
    ASSERT_TRUE(stbi_write_bmp(bmp.c_str(), 8, 4, 3, rgb.data()));
    ASSERT_TRUE(stbi_write_jpg(jpg.c_str(), 8, 4, 3, rgb.data(), 95));
    for (const std::string& p : {tga, bmp, jpg}) {
        std::string why;
        const SharedTexture t = load_texture(p, TexelEncoding::linear, &why);
        ASSERT_TRUE(t) << p << ": " << why;
        EXPECT_EQ(t->path, p);
        EXPECT_EQ(t->levels[0].width, 8);
        EXPECT_EQ(t->levels[0].height, 4);
        EXPECT_EQ(t->levels.size(), 4u);  // 8x4, 4x2, 2x1, 1x1
        EXPECT_NEAR(t->levels[0].texels[5].r, 200.0f / 255.0f, 0.02f);
        EXPECT_NEAR(t->levels[0].texels[5].b, 50.0f / 255.0f, 0.02f);
    }
}

TEST(TextureLoad, SharedModelsDecode) {
    if (!std::filesystem::exists("../shared/models/spot/spot_texture.png")) GTEST_SKIP() << "no ../shared/models";
    std::string why;
    const SharedTexture t = load_texture("../shared/models/spot/spot_texture.png", TexelEncoding::srgb, &why);
    ASSERT_TRUE(t) << why;
    EXPECT_EQ(t->levels.back().width, 1);
    EXPECT_EQ(t->levels.back().height, 1);
}

// ---------------------------------------------------------------- hostile files

TEST(TextureHostile, TruncatedWrongMagicEmpty) {
    Bytes rgba;
    std::mt19937 rng(7);
    for (int k = 0; k < 32 * 32 * 4; ++k) rgba.push_back(static_cast<uint8_t>(rng()));
    const Bytes png = stb_png(32, 32, rgba);
    std::string why;
    expect_refused(decode(Bytes(png.begin(), png.begin() + static_cast<long>(png.size() / 2)), TexelEncoding::srgb,
                          &why),
                   why);
    Bytes magic = png;
    magic[1] = 'Q';
    expect_refused(decode(magic, TexelEncoding::srgb, &why), why, "not an image stb_image can read");
    expect_refused(decode({}, TexelEncoding::srgb, &why), why);
    expect_refused(decode(Bytes(100, 0), TexelEncoding::srgb, &why), why, "not an image stb_image can read");
}

// fuzz_image found a PNG on which stb_image's failure reason is not text:
// the message must still be one printable line.
TEST(TextureHostile, StbReasonThatIsNotText) {
    std::string why;
    expect_refused(load_texture("tests/fuzz/images/regress-stb-reason-not-text.png", TexelEncoding::srgb, &why), why,
                   "cannot decode the image");
    for (const char c : why) EXPECT_TRUE(c >= 0x20 && c < 0x7f) << why;
}

TEST(TextureHostile, HeadersRefusedBeforeDecoding) {
    std::string why;
    PngSpec zero;
    zero.width = 0;
    zero.height = 0;
    zero.idat = false;
    expect_refused(decode(make_png(zero), TexelEncoding::srgb, &why), why);
    PngSpec big = zero;
    big.width = big.height = 65535;
    const auto t0 = std::chrono::steady_clock::now();
    expect_refused(decode(make_png(big), TexelEncoding::srgb, &why), why);
    // A TGA header stb_image itself accepts: our side limit refuses it.
    Bytes tga = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xff, 0xff, 0xff, 0xff, 24, 0};
    expect_refused(decode(tga, TexelEncoding::srgb, &why), why, "max_texture_side");
    // 16000x16000 grey fits the side limit, not the memory one (5.4 GB of floats).
    PngSpec grey = zero;
    grey.width = grey.height = 16000;
    grey.colour = 0;
    expect_refused(decode(make_png(grey), TexelEncoding::srgb, &why), why, "max_texture_bytes");
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5);
}

TEST(TextureHostile, NotRegularFiles) {
    TempDir dir("shadelab_tex_");
    std::string why;
    expect_refused(load_texture(dir.path(), TexelEncoding::srgb, &why), why, "directory");
    const std::string fifo = dir.path() + "/fifo.png";
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    const auto t0 = std::chrono::steady_clock::now();
    expect_refused(load_texture(fifo, TexelEncoding::srgb, &why), why, "not a regular file");
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
    expect_refused(load_texture(dir.path() + "/missing.png", TexelEncoding::srgb, &why), why, "No such file");
    write_file(dir.path() + "/empty.png", {});
    expect_refused(load_texture(dir.path() + "/empty.png", TexelEncoding::srgb, &why), why, "empty");
}

// ---------------------------------------------------------------- mip chains

std::vector<std::pair<int, int>> chain_sizes(int w, int h) {
    const Texture t = make_texture(w, h, std::vector<glm::vec4>(static_cast<size_t>(w) * h, glm::vec4(1)));
    std::vector<std::pair<int, int>> out;
    for (const MipLevel& l : t.levels) {
        EXPECT_EQ(l.texels.size(), static_cast<size_t>(l.width) * l.height);
        out.emplace_back(l.width, l.height);
    }
    return out;
}

TEST(TextureMip, ChainSizes) {
    using V = std::vector<std::pair<int, int>>;
    EXPECT_EQ(chain_sizes(5, 3), (V{{5, 3}, {2, 1}, {1, 1}}));
    EXPECT_EQ(chain_sizes(7, 1), (V{{7, 1}, {3, 1}, {1, 1}}));
    EXPECT_EQ(chain_sizes(1, 1), (V{{1, 1}}));
    const V wide = chain_sizes(1024, 1);
    ASSERT_EQ(wide.size(), 11u);
    for (size_t k = 0; k < wide.size(); ++k) EXPECT_EQ(wide[k], std::make_pair(1024 >> k, 1));
}

glm::dvec4 mean(const MipLevel& l) {
    glm::dvec4 s(0.0);
    for (const glm::vec4& v : l.texels) s += glm::dvec4(v);
    return s / static_cast<double>(l.texels.size());
}

TEST(TextureMip, MeansPreservedForOddSizes) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{5, 3}, {7, 1}, {13, 11}, {1, 9}, {64, 33}}) {
        std::vector<glm::vec4> px(static_cast<size_t>(w) * h);
        for (glm::vec4& v : px) v = {u(rng), u(rng), u(rng), u(rng)};
        const Texture t = make_texture(w, h, px);
        const glm::dvec4 m0 = mean(t.levels[0]);
        for (const MipLevel& l : t.levels)
            for (int c = 0; c < 4; ++c) EXPECT_NEAR(mean(l)[c], m0[c], 1e-5) << w << "x" << h << " level " << l.width;
    }
}

TEST(TextureMip, OddWidthTakesFractionsOfTheMiddleTexel) {
    // 5 texels to 2: each covers 2.5 of them.
    const Texture t = make_texture(5, 1, {{0, 0, 0, 0}, {1, 0, 0, 0}, {2, 0, 0, 0}, {3, 0, 0, 0}, {4, 0, 0, 0}});
    ASSERT_EQ(t.levels[1].width, 2);
    EXPECT_FLOAT_EQ(t.levels[1].texels[0].r, (0 + 1 + 0.5f * 2) / 2.5f);
    EXPECT_FLOAT_EQ(t.levels[1].texels[1].r, (0.5f * 2 + 3 + 4) / 2.5f);
    EXPECT_FLOAT_EQ(t.levels[2].texels[0].r, 2.0f);
}

// ---------------------------------------------------------------- level of detail

// The footprint of a pixel on a floor seen in perspective: a pinhole with
// focal length f (pixels) looks along -z at the plane y = -1, textured
// with (u, v) = (x, -z). Pixel (px, py) (py < 0: below the horizon) sees
// uv = (-px/py, -f/py); the derivatives are exact.
UvFootprint floor_footprint(double px, double py, double f) {
    UvFootprint fp;
    fp.uv = glm::vec2(-px / py, -f / py);
    fp.dx = glm::vec2(-1.0 / py, 0.0);
    fp.dy = glm::vec2(px / (py * py), f / (py * py));
    return fp;
}

TEST(TextureFilterLod, FloorFootprintIsExact) {
    // The closed-form derivatives against central differences.
    const double h = 1e-3, px = 120, py = -50, f = 500;
    auto uv = [&](double x, double y) { return glm::dvec2(-x / y, -f / y); };
    const UvFootprint fp = floor_footprint(px, py, f);
    const glm::dvec2 dx = (uv(px + h, py) - uv(px - h, py)) / (2 * h), dy = (uv(px, py + h) - uv(px, py - h)) / (2 * h);
    EXPECT_NEAR(fp.dx.x, dx.x, 1e-6);
    EXPECT_NEAR(fp.dx.y, dx.y, 1e-6);
    EXPECT_NEAR(fp.dy.x, dy.x, 1e-6);
    EXPECT_NEAR(fp.dy.y, dy.y, 1e-6);
}

TEST(TextureFilterLod, TrilinearLambdaOnTiltedFloor) {
    const Texture t = level_index_texture(256, 256);  // 9 levels
    for (const double py : {-400.0, -120.0, -50.0, -20.0, -5.0}) {
        const UvFootprint fp = floor_footprint(120, py, 500);
        // rho = max(|dx|, |dy|) in texels of level 0 (OpenGL 4.6, 8.14.1).
        const double rho = std::max(glm::length(glm::dvec2(fp.dx) * 256.0), glm::length(glm::dvec2(fp.dy) * 256.0));
        const double lambda = std::clamp(std::log2(rho), 0.0, 8.0);
        EXPECT_NEAR(texture_lod(t, {}, fp, TextureFilter::trilinear).lambda, lambda, 1e-5) << py;
        EXPECT_NEAR(sample_texture(t, {}, fp, TextureFilter::trilinear).r, lambda, 1e-5) << py;
        EXPECT_EQ(texture_lod(t, {}, fp, TextureFilter::bilinear).lambda, 0.0f);
    }
    // -s 4 makes every footprint 4 times longer: two levels up.
    TextureMap map;
    map.scale = glm::vec2(4.0f);
    const UvFootprint fp = floor_footprint(120, -120, 500);
    EXPECT_NEAR(texture_lod(t, map, fp, TextureFilter::trilinear).lambda,
                texture_lod(t, {}, fp, TextureFilter::trilinear).lambda + 2.0f, 1e-5);
}

TEST(TextureFilterLod, ZeroAndHugeFootprints) {
    const Texture t = level_index_texture(64, 16);  // 7 levels
    for (const TextureFilter f : {TextureFilter::trilinear, TextureFilter::anisotropic}) {
        EXPECT_EQ(texture_lod(t, {}, UvFootprint{{0.3f, 0.3f}, {0, 0}, {0, 0}}, f).lambda, 0.0f);
        EXPECT_EQ(texture_lod(t, {}, UvFootprint{{0.3f, 0.3f}, {nan_f, 0}, {0, 1}}, f).lambda, 0.0f);
        EXPECT_EQ(texture_lod(t, {}, UvFootprint{{0.3f, 0.3f}, {1e30f, 0}, {0, 1e30f}}, f).lambda, 6.0f);
        EXPECT_EQ(texture_lod(t, {}, UvFootprint{{0.3f, 0.3f}, {inf, 0}, {0, 1}}, f).lambda, 6.0f);
        EXPECT_EQ(sample_texture(t, {}, UvFootprint{{0.3f, 0.3f}, {3e38f, 3e38f}, {0, 1}}, f).r, 6.0f);
    }
}

TEST(TextureFilterLod, AnisotropicProbesOnTiltedFloor) {
    const Texture t = level_index_texture(256, 256);
    for (const double py : {-400.0, -120.0, -50.0, -20.0, -8.0}) {
        const UvFootprint fp = floor_footprint(120, py, 500);
        const double lx = glm::length(glm::dvec2(fp.dx) * 256.0), ly = glm::length(glm::dvec2(fp.dy) * 256.0);
        const double pmax = std::max(lx, ly), pmin = std::min(lx, ly);
        const int n = static_cast<int>(std::min(std::ceil(pmax / pmin), 16.0));
        const double lambda = std::clamp(std::log2(pmax / n), 0.0, 8.0);
        const TextureLod lod = texture_lod(t, {}, fp, TextureFilter::anisotropic);
        EXPECT_EQ(lod.probes, n) << py;
        EXPECT_NEAR(lod.lambda, lambda, 1e-5) << py;
        EXPECT_NEAR(glm::length(lod.axis), std::max(glm::length(fp.dx), glm::length(fp.dy)), 1e-6);
        EXPECT_NEAR(sample_texture(t, {}, fp, TextureFilter::anisotropic).r, lambda, 1e-5) << py;
        // At most 4 probes; one where lambda reaches the 1x1 level (all probes would read it).
        const int n4 = std::min(n, 4);
        const bool top = std::log2(pmax / n4) >= 8.0;
        EXPECT_EQ(texture_lod(t, {}, fp, TextureFilter::anisotropic, 4).probes, top ? 1 : n4) << py;
    }
    // A round footprint takes one probe, like trilinear.
    const UvFootprint round{{0.5f, 0.5f}, {0.02f, 0}, {0, 0.02f}};
    EXPECT_EQ(texture_lod(t, {}, round, TextureFilter::anisotropic).probes, 1);
    EXPECT_EQ(texture_lod(t, {}, round, TextureFilter::anisotropic).lambda,
              texture_lod(t, {}, round, TextureFilter::trilinear).lambda);
}

TEST(TextureFilterLod, AnisotropicProbesAverageAlongTheMajorAxis) {
    // Columns alternate 0 and 1 on a 64-wide texture; a footprint 8 texels
    // long in s and 1 in t averages them to 1/2 where bilinear on level 0
    // reads one column.
    std::vector<glm::vec4> px;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) px.push_back(glm::vec4(float(i % 2), 0, 0, 1));
    const Texture t = make_texture(64, 64, px);
    const UvFootprint fp{{(10 + 0.5f) / 64, 0.5f}, {8.0f / 64, 0}, {0, 1.0f / 64}};
    EXPECT_EQ(texture_lod(t, {}, fp, TextureFilter::anisotropic).probes, 8);
    EXPECT_NEAR(sample_texture(t, {}, fp, TextureFilter::anisotropic).r, 0.5f, 1e-6);
    EXPECT_EQ(sample_texture(t, {}, fp, TextureFilter::bilinear).r, 0.0f);
}

// ---------------------------------------------------------------- bump heights

TEST(TextureHeight, GradientOfARamp) {
    // Red rises by 1 per texel along s: dh/ds = 8 on a width of 8.
    std::vector<glm::vec4> px;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) px.push_back(glm::vec4(float(i), 5.0f, 0, 1));
    const Texture t = make_texture(8, 4, px);
    TextureMap map;
    map.bump_multiplier = 0.5f;
    glm::vec2 g = height_gradient(t, map, {0.5f, 0.5f});
    EXPECT_FLOAT_EQ(g.x, 4.0f);
    EXPECT_FLOAT_EQ(g.y, 0.0f);
    map.scale = {2.0f, 1.0f};  // s = 2u: twice as steep per u
    g = height_gradient(t, map, {0.25f, 0.5f});
    EXPECT_FLOAT_EQ(g.x, 8.0f);
    EXPECT_EQ(height_gradient(t, map, {nan_f, 0.5f}), glm::vec2(0.0f));
}

// ---------------------------------------------------------------- tangent frames

Mesh quad(const std::vector<glm::vec2>& uv) {
    Mesh m = make_plane();  // corners (-1,-1) (1,-1) (1,1) (-1,1), normal +Z
    m.texcoords = uv;
    return m;
}

TEST(TangentFrame, UvDerivativesOfAKnownTriangle) {
    // P = (2u, 3v, u + v): dP/du = (2, 0, 1), dP/dv = (0, 3, 1).
    auto p = [](double u, double v) { return glm::dvec3(2 * u, 3 * v, u + v); };
    const glm::dvec2 a(0.1, 0.2), b(0.7, 0.3), c(0.2, 0.9);
    const UvDerivatives d = uv_derivatives(p(a.x, a.y), p(b.x, b.y), p(c.x, c.y), a, b, c);
    ASSERT_TRUE(d.usable);
    EXPECT_NEAR(glm::length(d.dpdu - glm::dvec3(2, 0, 1)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(d.dpdv - glm::dvec3(0, 3, 1)), 0.0, 1e-12);
    EXPECT_FALSE(uv_derivatives(p(0, 0), p(1, 0), p(0, 1), a, a, a).usable);
    EXPECT_FALSE(uv_derivatives(p(0, 0), p(1, 0), p(0, 1), a, b, glm::dvec2(std::nan(""), 0)).usable);
}

TEST(TangentFrame, RightHandedQuad) {
    const Mesh m = make_plane();
    for (const glm::vec4& f : vertex_tangent_frames(m)) {
        EXPECT_NEAR(glm::length(glm::vec3(f) - glm::vec3(1, 0, 0)), 0.0f, 1e-6f);
        EXPECT_EQ(f.w, 1.0f);
    }
}

TEST(TangentFrame, MirroredUvsAreLeftHanded) {
    // u runs along -x, v along +y.
    const Mesh m = quad({{1, 0}, {0, 0}, {0, 1}, {1, 1}});
    const std::vector<glm::vec4> frames = vertex_tangent_frames(m);
    for (size_t k = 0; k < frames.size(); ++k) {
        const glm::vec4& f = frames[k];
        EXPECT_NEAR(glm::length(glm::vec3(f) - glm::vec3(-1, 0, 0)), 0.0f, 1e-6f);
        EXPECT_EQ(f.w, -1.0f);
        // B = w cross(N, T) points along increasing v: +y.
        const glm::vec3 b = f.w * glm::cross(m.normals[k], glm::vec3(f));
        EXPECT_NEAR(b.y, 1.0f, 1e-6f);
    }
}

TEST(TangentFrame, DegenerateUvsFallBack) {
    const float nan = std::nanf("");
    Mesh none = make_plane();
    none.texcoords.clear();
    for (const Mesh& m : {quad({{0, 0}, {0, 0}, {0, 0}, {0, 0}}), quad({{0, 0}, {1, 1}, {2, 2}, {3, 3}}),
                          quad({{nan, 0}, {nan, 0}, {nan, 1}, {0, nan}}), quad({{1e30f, 0}, {-1e30f, 1e-30f}, {0, 1e30f}, {1, 1}}), none}) {
        for (const glm::vec4& f : vertex_tangent_frames(m)) {
            EXPECT_TRUE(finite4(f));
            EXPECT_EQ(std::fabs(f.w), 1.0f);
            EXPECT_NEAR(glm::length(glm::vec3(f)), 1.0f, 1e-6f);
            EXPECT_NEAR(glm::dot(glm::vec3(f), glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
        }
    }
    // Without usable UVs the frame is fallback_tangent's.
    const std::vector<glm::vec4> f = vertex_tangent_frames(quad({{0, 0}, {0, 0}, {0, 0}, {0, 0}}));
    EXPECT_EQ(glm::vec3(f[0]), fallback_tangent(glm::vec3(0, 0, 1)));
}

TEST(TangentFrame, VertexTangentsAreTheFramesXyz) {
    Mesh m = make_uv_sphere(12, 6);
    const std::vector<glm::vec4> frames = vertex_tangent_frames(m);
    const std::vector<glm::vec3> tangents = vertex_tangents(m);
    ASSERT_EQ(frames.size(), tangents.size());
    for (size_t k = 0; k < frames.size(); ++k) EXPECT_EQ(glm::vec3(frames[k]), tangents[k]);
}

// ---------------------------------------------------------------- normal and bump maps

glm::vec3 encode(glm::vec3 m) { return (m + 1.0f) * 0.5f; }

TEST(NormalMap, ConstantTiltIsTheTiltedPlanesNormal) {
    // The plane z = 0.5 x tilted about y has the normal (-0.5, 0, 1)/|...|;
    // in the frame T = +x, B = +y, N = +z a map of that normal gives it back.
    const glm::vec3 tilted = glm::normalize(glm::vec3(-0.5f, 0.0f, 1.0f));
    const glm::vec3 n(0, 0, 1);
    const glm::vec3 got = normal_from_map(n, glm::vec4(1, 0, 0, 1), encode(tilted));
    EXPECT_NEAR(glm::length(got - tilted), 0.0f, 1e-6f);
    // A tangent tilted out of the plane by interpolation is made orthogonal again.
    const glm::vec3 again = normal_from_map(n, glm::vec4(2, 0, 0.7f, 1), encode(tilted));
    EXPECT_NEAR(glm::length(again - tilted), 0.0f, 1e-6f);
    // Green up (+Y along increasing v); a left-handed frame flips B.
    const glm::vec3 up = glm::normalize(glm::vec3(0, 0.6f, 0.8f));
    EXPECT_NEAR(normal_from_map(n, glm::vec4(1, 0, 0, 1), encode(up)).y, 0.6f, 1e-6f);
    EXPECT_NEAR(normal_from_map(n, glm::vec4(-1, 0, 0, -1), encode(up)).y, 0.6f, 1e-6f);
    EXPECT_NEAR(normal_from_map(n, glm::vec4(1, 0, 0, -1), encode(up)).y, -0.6f, 1e-6f);
    // The flat texel (1/2, 1/2, 1) leaves n as it is.
    EXPECT_NEAR(glm::length(normal_from_map(n, glm::vec4(1, 0, 0, 1), {0.5f, 0.5f, 1.0f}) - n), 0.0f, 1e-6f);
}

TEST(NormalMap, DegenerateFallsBackToN) {
    const glm::vec3 n(0, 0, 1);
    EXPECT_EQ(normal_from_map(n, glm::vec4(1, 0, 0, 1), glm::vec3(0.5f)), n);  // m = 0
    EXPECT_EQ(normal_from_map(n, glm::vec4(0, 0, 3, 1), glm::vec3(0.5f, 0.5f, 1)), n);  // T parallel to n
    EXPECT_EQ(normal_from_map(n, glm::vec4(nan_f), glm::vec3(0.5f, 0.5f, 1)), n);
    EXPECT_EQ(normal_from_map(n, glm::vec4(1, 0, 0, 1), glm::vec3(nan_f)), n);
    EXPECT_EQ(normal_from_bump(n, {0, 0, 0}, {0, 1, 0}, {1, 1}), n);
    EXPECT_EQ(normal_from_bump(n, {1, 0, 0}, {2, 0, 0}, {1, 1}), n);
    EXPECT_EQ(normal_from_bump(n, {1, 0, 0}, {0, 1, 0}, {nan_f, 0}), n);
}

TEST(NormalMap, BumpOfALinearRampTiltsTowardsMinusU) {
    const glm::vec3 n(0, 0, 1);
    // P = (u, v, 0) displaced by h = 0.5 u: the plane z = 0.5 x.
    EXPECT_NEAR(glm::length(normal_from_bump(n, {1, 0, 0}, {0, 1, 0}, {0.5f, 0}) -
                            glm::normalize(glm::vec3(-0.5f, 0, 1))),
                0.0f, 1e-6f);
    // h = 0.5 v: the plane z = 0.5 y.
    EXPECT_NEAR(glm::length(normal_from_bump(n, {1, 0, 0}, {0, 1, 0}, {0, 0.5f}) -
                            glm::normalize(glm::vec3(0, -0.5f, 1))),
                0.0f, 1e-6f);
    // Stretched UVs (P = (2u, v, 0)): h = 0.5 u rises 0.25 per unit x.
    EXPECT_NEAR(glm::length(normal_from_bump(n, {2, 0, 0}, {0, 1, 0}, {0.5f, 0}) -
                            glm::normalize(glm::vec3(-0.25f, 0, 1))),
                0.0f, 1e-6f);
    // Mirrored UVs (P = (-u, v, 0)): +u is -x, so the normal tilts to +x.
    EXPECT_NEAR(glm::length(normal_from_bump(n, {-1, 0, 0}, {0, 1, 0}, {0.5f, 0}) -
                            glm::normalize(glm::vec3(0.5f, 0, 1))),
                0.0f, 1e-6f);
    // End to end: a ramp texture's gradient on the quad of make_plane
    // (P = (2u - 1, 2v - 1, 0)): red rises 1 per texel of 8, h = 8 s, so z = 4 x.
    std::vector<glm::vec4> px;
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 8; ++i) px.push_back(glm::vec4(float(i), 0, 0, 1));
    const Texture t = make_texture(8, 8, px);
    const glm::vec2 g = height_gradient(t, {}, {0.5f, 0.5f});
    EXPECT_NEAR(glm::length(normal_from_bump(n, {2, 0, 0}, {0, 2, 0}, g) - glm::normalize(glm::vec3(-4, 0, 1))),
                0.0f, 1e-6f);
}

}  // namespace
}  // namespace shadelab

// The level of detail comes from rho² through log2_approx (texture_lod.hpp):
// exact where rho is a power of two (so the level picked there is log2's),
// within 1e-6 of log2 in double elsewhere, clamped to [0, top].
TEST(TextureFilterLod, FastLambdaFromRhoSquared) {
    using shadelab::lambda_from_rho2;
    for (int e = 0; e <= 14; ++e) {
        const float rho = std::ldexp(1.0f, e);
        EXPECT_EQ(lambda_from_rho2(rho * rho, 20.0f), static_cast<float>(e)) << e;
    }
    double worst = 0;
    for (float rho = 1.0f; rho < 16384.0f; rho *= 1.0009765f)
        worst = std::max(worst, std::abs(lambda_from_rho2(rho * rho, 20.0f) - std::log2(static_cast<double>(rho) * rho) / 2));
    EXPECT_LT(worst, 1e-6);
    EXPECT_EQ(lambda_from_rho2(0.25f, 8.0f), 0.0f);
    EXPECT_EQ(lambda_from_rho2(std::numeric_limits<float>::quiet_NaN(), 8.0f), 0.0f);
    EXPECT_EQ(lambda_from_rho2(std::numeric_limits<float>::infinity(), 8.0f), 8.0f);
}
