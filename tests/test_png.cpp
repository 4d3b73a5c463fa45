// PNG writing (src/base/png.cpp, write_png in src/base/image.cpp): the
// file decodes to exactly the pixels written, at odd sizes, across band
// ends and on a real render; every chunk's CRC and the zlib checksum are
// right (libdeflate inflates it as the reference); it is the same bytes
// for any thread count; it is no larger than 1.25x what stb_image_write
// made of the same image (the encoder it replaced); a failed write names
// the file and leaves the old file and no temporary behind.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdint>
#include <random>
#include <thread>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <libdeflate.h>
#include <stb_image.h>
#include <stb_image_write.h>
#include <sys/resource.h>

#include "base/png.hpp"
#include "shadelab/error.hpp"
#include "shadelab/image.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

namespace {

using namespace shadelab;
namespace fs = std::filesystem;
using Bytes = std::vector<unsigned char>;

// Deterministic pixels that no filter predicts well: a gradient plus a
// hash, so the round trip exercises every byte value and both row ends.
Image pattern(int w, int h) {
    Image img = make_image(w, h, glm::vec3(0.0f));
    uint32_t s = 12345;
    for (size_t i = 0; i < img.rgb.size(); ++i) {
        s = s * 1664525u + 1013904223u;
        img.rgb[i] = static_cast<uint8_t>((i % 3 == 0 ? (i / 3) % 256 : 0) + (i % 3 == 1 ? s >> 24 : 0) +
                                          (i % 3 == 2 ? 200 : 0));
    }
    return img;
}

// The pixels stb_image decodes from `png` (empty when it refuses).
Bytes decode(const Bytes& png, int& w, int& h) {
    int ch = 0;
    unsigned char* px = stbi_load_from_memory(png.data(), static_cast<int>(png.size()), &w, &h, &ch, 3);
    if (!px) return {};
    Bytes out(px, px + static_cast<size_t>(w) * h * 3);
    stbi_image_free(px);
    return out;
}

uint32_t be32(const unsigned char* p) { return uint32_t{p[0]} << 24 | uint32_t{p[1]} << 16 | uint32_t{p[2]} << 8 | p[3]; }

// CRC-32 bit by bit (ISO 3309, the PNG polynomial), independent of libdeflate's.
uint32_t crc32_bitwise(const unsigned char* p, size_t n) {
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return ~c;
}

// Walks the chunks: each CRC right, IHDR first, IEND last; returns the
// IDAT data joined (stb_image checks neither CRCs nor the zlib checksum).
Bytes checked_idat(const Bytes& png) {
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    EXPECT_TRUE(png.size() > 8 && std::equal(sig, sig + 8, png.begin()));
    Bytes idat;
    std::vector<std::string> types;
    for (size_t at = 8; at + 12 <= png.size();) {
        const uint32_t len = be32(&png[at]);
        EXPECT_LE(at + 12 + len, png.size());
        if (at + 12 + len > png.size()) break;
        types.emplace_back(reinterpret_cast<const char*>(&png[at + 4]), 4);
        EXPECT_EQ(be32(&png[at + 8 + len]), crc32_bitwise(&png[at + 4], 4 + len)) << types.back();
        if (types.back() == "IDAT") idat.insert(idat.end(), &png[at + 8], &png[at + 8] + len);
        at += 12 + len;
    }
    EXPECT_GE(types.size(), 3u);
    if (!types.empty()) {
        EXPECT_EQ(types.front(), "IHDR");
        EXPECT_EQ(types.back(), "IEND");
    }
    return idat;
}

// The bands png.cpp splits `img` into (as many as the image has).
int band_count(const Image& img) {
    const int rows = png_rows_per_band(static_cast<size_t>(img.width) * 3 + 1);
    return (img.height + rows - 1) / rows;
}

// Decodes exactly, inflates with its Adler-32 right, and every thread
// count gives the same bytes as one.
void expect_round_trip(const Image& img) {
    const Bytes png = encode_png(img);
    for (int threads : {2, 3, 8})
        EXPECT_TRUE(encode_png(img, threads) == png) << img.width << "x" << img.height << ", " << threads << " threads";
    int w = 0, h = 0;
    const Bytes px = decode(png, w, h);
    ASSERT_EQ(w, img.width);
    ASSERT_EQ(h, img.height);
    EXPECT_TRUE(px == img.rgb) << img.width << "x" << img.height << ": decoded pixels differ";
    // The zlib stream inflates (checking its Adler-32) to one filter byte plus each row.
    const Bytes idat = checked_idat(png);
    Bytes raw((static_cast<size_t>(img.width) * 3 + 1) * img.height);
    libdeflate_decompressor* d = libdeflate_alloc_decompressor();
    EXPECT_EQ(libdeflate_zlib_decompress(d, idat.data(), idat.size(), raw.data(), raw.size(), nullptr),
              LIBDEFLATE_SUCCESS);
    libdeflate_free_decompressor(d);
}

TEST(Png, OddSizesRoundTripExactly) {
    for (auto [w, h] : {std::pair{1, 1}, {3, 2}, {2, 3}, {1, 7}, {7, 1}, {1917, 1081}}) expect_round_trip(pattern(w, h));
}

TEST(Png, FlatImageRoundTripsExactly) {
    expect_round_trip(make_image(33, 17, glm::vec3(0.25f, 0.5f, 1.0f)));
}

// Band ends: a height of exactly k bands, one row more and one less; rows
// longer than a band (one row a band); a flat image in many bands (each
// band igzip's run of one repeated byte); noise, which does not compress
// and is stored (igzip's fallback, in the bound png.cpp allows it).
TEST(Png, BandEndsRoundTripExactly) {
    const int rows = png_rows_per_band(640 * 3 + 1);
    ASSERT_GT(rows, 1);
    for (int h : {rows - 1, rows, rows + 1, 3 * rows, 3 * rows + 1}) expect_round_trip(pattern(640, h));
    const int wide = static_cast<int>(png_band_bytes / 3) + 5;  // a row of more than png_band_bytes
    ASSERT_EQ(png_rows_per_band(static_cast<size_t>(wide) * 3 + 1), 1);
    expect_round_trip(pattern(wide, 3));
    const Image flat = make_image(700, 4 * rows, glm::vec3(0.5f));
    EXPECT_GE(band_count(flat), 4);
    expect_round_trip(flat);
    Image noise = make_image(512, 3 * png_rows_per_band(512 * 3 + 1) + 7, glm::vec3(0.0f));
    std::mt19937 rng(7);
    for (uint8_t& b : noise.rgb) b = static_cast<uint8_t>(rng() >> 24);
    expect_round_trip(noise);
    EXPECT_LE(encode_png(noise).size(), noise.rgb.size() + noise.rgb.size() / 64 + 1024) << "stored noise grew";
}

// Two encodes at once: one of them finds the encoder's pool busy and
// runs alone; both give the one-thread bytes.
TEST(Png, ConcurrentEncodesGiveTheSameBytes) {
    const Image img = pattern(1917, 1081);
    ASSERT_GE(band_count(img), 8);
    const Bytes one = encode_png(img, 1);
    Bytes a, b;
    std::thread other([&] {
        for (int i = 0; i < 4; ++i) a = encode_png(img, 2);
    });
    for (int i = 0; i < 4; ++i) b = encode_png(img, 2);
    other.join();
    EXPECT_TRUE(a == one);
    EXPECT_TRUE(b == one);
}

// Adler's combination against the checksum of the whole, at lengths
// around the modulus 65521 (where the length's residue wraps) and empty parts.
TEST(Png, Adler32CombineIsTheWholeChecksum) {
    std::mt19937 rng(11);
    Bytes data(3 * 65521 + 17);
    for (unsigned char& b : data) b = static_cast<unsigned char>(rng() >> 24);
    std::fill(data.begin() + 1000, data.begin() + 70000, 0xff);  // large sums too
    for (size_t cut : {size_t{0}, size_t{1}, size_t{65520}, size_t{65521}, size_t{65522}, size_t{2 * 65521}, data.size() - 1,
                       data.size()}) {
        const uint32_t a = libdeflate_adler32(1, data.data(), cut);
        const uint32_t b = libdeflate_adler32(1, data.data() + cut, data.size() - cut);
        EXPECT_EQ(adler32_combine(a, b, data.size() - cut), libdeflate_adler32(1, data.data(), data.size())) << cut;
    }
}

void append_bytes(void* context, void* data, int size) {
    auto* out = static_cast<Bytes*>(context);
    out->insert(out->end(), static_cast<unsigned char*>(data), static_cast<unsigned char*>(data) + size);
}

Image render_showcase_1080p() {
    SceneDescription desc = parse_scene_file("models/showcase.scn");
    apply_statement(desc, "size 1920 1080", "test", 1, "models");
    std::vector<std::string> warnings;
    return render(load_scene(desc, &warnings));
}

TEST(Png, RealRenderIsExactAndNoLargerThanStbWouldWrite) {
    const Image img = render_showcase_1080p();
    EXPECT_GE(band_count(img), 2) << "the parallel path is not exercised";
    expect_round_trip(img);
    Bytes stb;
    ASSERT_TRUE(stbi_write_png_to_func(append_bytes, &stb, img.width, img.height, 3, img.rgb.data(), img.width * 3));
    const Bytes ours = encode_png(img);
    EXPECT_LE(static_cast<double>(ours.size()), 1.25 * static_cast<double>(stb.size()))
        << "ours " << ours.size() << " bytes, stb_image_write " << stb.size();
}

std::string read_all(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::string> listing(const std::string& folder) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(folder)) names.push_back(e.path().filename().string());
    return names;
}

// The error of write_png(path, img), or "" when it succeeded.
std::string write_error(const std::string& path, const Image& img) {
    try {
        write_png(path, img);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}

TEST(Png, WriteToUnwritableFolderIsOneLineNamingTheFile) {
    // The tests may run as root, which ignores permission bits; /proc/self
    // is a folder that refuses new files for everyone.
    const std::string target = "/proc/self/shadelab-test.png";
    const std::string err = write_error(target, pattern(4, 3));
    EXPECT_NE(err.find(target), std::string::npos) << err;
    EXPECT_NE(err.find("cannot write PNG"), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(target));
}

TEST(Png, FailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
    const TempDir dir("shadelab_png_");
    const std::string target = dir.path() + "/out.png";
    write_png(target, pattern(8, 8));
    const std::string before = read_all(target);
    // A file size limit below the new PNG's size makes write() fail part way
    // (EFBIG; the signal it would raise is ignored).
    rlimit old{};
    ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
    const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit low = old;
    low.rlim_cur = 1000;
    ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &low), 0);
    const std::string err = write_error(target, pattern(64, 64));
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, old_handler);
    EXPECT_NE(err.find(target), std::string::npos) << err;
    EXPECT_EQ(err.find('\n'), std::string::npos) << err;
    EXPECT_EQ(read_all(target), before) << "the old PNG was changed";
    EXPECT_EQ(listing(dir.path()), std::vector<std::string>{"out.png"}) << "a temporary file was left";
}

}  // namespace
