// fuzz_image.cpp — libFuzzer target for texture decoding (decode_texture).
//
// Arbitrary bytes must give either null with a one-line reason, or a
// texture whose mip chain is consistent (each level half the one before,
// rounded down, at least 1, down to 1x1; width*height texels each) and
// whose texels are finite and in [0, 1]. Anything else aborts, so
// libFuzzer keeps the input. Both encodings are tried (the low bit of the
// size picks one).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <string_view>

#include <stb_image.h>

#include "scene/texture_load.hpp"
#include "shadelab/error.hpp"

namespace {

using namespace shadelab;

[[noreturn]] void broken(const char* what) {
    std::fprintf(stderr, "fuzz_image: invariant broken: %s\n", what);
    std::abort();
}

void check_line(std::string_view s) {
    if (s.empty()) broken("empty reason");
    for (const char ch : s)
        if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) {
            std::fprintf(stderr, "fuzz_image: reason: %s\n", printable(s).c_str());
            broken("reason has a control byte");
        }
}

bool unit(float v) { return std::isfinite(v) && v >= 0.0f && v <= 1.0f; }

void check(const Texture& t) {
    if (t.levels.empty()) broken("no levels");
    if (t.channels < 1 || t.channels > 4) broken("channels");
    if (t.bits != 8 && t.bits != 16) broken("bits");
    for (size_t k = 0; k < t.levels.size(); ++k) {
        const MipLevel& l = t.levels[k];
        if (l.width < 1 || l.height < 1 || l.width > max_texture_side || l.height > max_texture_side)
            broken("level size");
        if (l.texels.size() != static_cast<size_t>(l.width) * l.height) broken("texel count");
        if (k > 0 && (l.width != std::max(1, t.levels[k - 1].width / 2) ||
                      l.height != std::max(1, t.levels[k - 1].height / 2)))
            broken("level not half the one before");
        for (const glm::vec4& v : l.texels)
            if (!unit(v.r) || !unit(v.g) || !unit(v.b) || !unit(v.a)) broken("texel not finite in [0, 1]");
    }
    if (t.levels.back().width != 1 || t.levels.back().height != 1) broken("chain does not end at 1x1");
    if (t.bytes() > max_texture_bytes) broken("texture over max_texture_bytes");
}

// Images the limits accept but that would take hundreds of MB here: the
// refusals above a few megatexels are still fuzzed (nothing is allocated
// for them), the decoding of such sizes is not (it would only hit
// libFuzzer's memory limit).
bool too_big_to_fuzz(const uint8_t* data, size_t size) {
    int w = 0, h = 0, c = 0;
    if (size > static_cast<size_t>(INT32_MAX) || !stbi_info_from_memory(data, static_cast<int>(size), &w, &h, &c))
        return false;
    const bool refused = w <= 0 || h <= 0 || w > max_texture_side || h > max_texture_side;
    return !refused && static_cast<int64_t>(w) * h > (int64_t{1} << 22);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (too_big_to_fuzz(data, size)) return 0;
    std::string why;
    const TexelEncoding enc = (size & 1) ? TexelEncoding::srgb : TexelEncoding::linear;
    const SharedTexture t = decode_texture(std::span<const uint8_t>(data, size), "fuzz", enc, &why);
    if (t) check(*t);
    else check_line(why);
    return 0;
}
