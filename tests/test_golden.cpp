// Golden images: every bundled scene (models/*.scn) rendered small in each
// shading mode, compared with the PNGs in tests/golden/. They guard every
// change to the pipeline: a refactor must leave them identical.
//
// Exact on the machine kind the goldens were made on (tests/golden/CPU
// names its processor): every byte equal. On another processor, glibc's
// libm may pick other code paths (FMA variants of pow, sin, exp), so the
// documented tolerance is at most 1 level (of 255) on at most 0.01% of the
// pixels (at least 4 pixels). The sanitizer build gets the same tolerance:
// its instrumentation splits some expressions, so g++ fuses other a*b+c
// into FMAs there (seen: 1-2 pixels of the subsurface scenes, 1 level); the
// optimised run of the same tests stays exact on the goldens' processor.
//
// To regenerate on purpose (and say why in the commit):
//   make goldens     (SHADELAB_UPDATE_GOLDENS=1 bin/shadelab-tests --gtest_filter='Golden*')
// Run from the repository root; scenes of third-party models need
// ../shared/models beside it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <stb_image.h>

#include "shadelab/image.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene.hpp"
#include "shadelab/scene_file.hpp"

namespace {

using namespace shadelab;
namespace fs = std::filesystem;

const fs::path golden_dir = "tests/golden";
constexpr int golden_width = 160;
const char* const shading_modes[] = {"flat", "gouraud", "phong"};

bool updating() {
    const char* e = std::getenv("SHADELAB_UPDATE_GOLDENS");
    return e && *e && std::string(e) != "0";
}

// The processor's model name (first "model name" line of /proc/cpuinfo).
std::string cpu_name() {
    std::ifstream in("/proc/cpuinfo");
    std::string line;
    while (std::getline(in, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown";
}

std::string recorded_cpu() {
    std::ifstream in(golden_dir / "CPU");
    std::string line;
    std::getline(in, line);
    return line;
}

std::vector<fs::path> bundled_scenes() {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator("models"))
        if (e.path().extension() == ".scn") out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

// The scene at golden size (its aspect kept) in one shading mode.
Image render_golden(const fs::path& scn, const std::string& shading) {
    SceneDescription desc = parse_scene_file(scn.string());
    const RenderSettings& s = desc.settings;
    const int h = std::max(1, static_cast<int>(static_cast<long long>(golden_width) * s.height / s.width));
    const std::string base = scn.parent_path().string();
    apply_statement(desc, "size " + std::to_string(golden_width) + " " + std::to_string(h), "golden", 1, base);
    apply_statement(desc, "shading " + shading, "golden", 2, base);
    std::vector<std::string> warnings;
    const Scene scene = load_scene(desc, &warnings);
    return render(scene);
}

struct Difference {
    int max_level = 0;
    size_t pixels = 0;
};

Difference compare(const Image& got, const unsigned char* want) {
    Difference d;
    for (size_t p = 0; p < got.rgb.size() / 3; ++p) {
        int worst = 0;
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(int{got.rgb[3 * p + c]} - int{want[3 * p + c]}));
        d.max_level = std::max(d.max_level, worst);
        d.pixels += worst > 0;
    }
    return d;
}

void check_golden(const fs::path& scn, const std::string& shading) {
    const std::string name = scn.stem().string() + "-" + shading;
    const fs::path file = golden_dir / (name + ".png");
    const Image got = render_golden(scn, shading);
    if (updating()) {
        write_png(file.string(), got);
        return;
    }
    int w = 0, h = 0, ch = 0;
    unsigned char* want = stbi_load(file.string().c_str(), &w, &h, &ch, 3);
    ASSERT_NE(want, nullptr) << file << " missing: run `make goldens`";
    ASSERT_EQ(w, got.width) << name;
    ASSERT_EQ(h, got.height) << name;
    const Difference d = compare(got, want);
    stbi_image_free(want);
    const size_t pixels = static_cast<size_t>(w) * h;
#if defined(__SANITIZE_ADDRESS__)
    constexpr bool sanitized = true;
#else
    constexpr bool sanitized = false;
#endif
    if (cpu_name() == recorded_cpu() && !sanitized) {
        EXPECT_EQ(d.pixels, 0u) << name << ": " << d.pixels << " pixels differ (up to " << d.max_level
                                << " levels) on the goldens' own processor";
    } else {
        EXPECT_LE(d.max_level, 1) << name << " (another processor or the sanitizer build: tolerance 1 level)";
        EXPECT_LE(d.pixels, std::max<size_t>(4, pixels / 10000))
            << name << " (another processor or the sanitizer build: 0.01% of pixels, at least 4)";
    }
}

TEST(Golden, EveryBundledSceneInEveryShadingModeMatchesItsGolden) {
    const std::vector<fs::path> scenes = bundled_scenes();
    ASSERT_GE(scenes.size(), 8u);
    for (const fs::path& scn : scenes) {
        std::stringstream text;
        text << std::ifstream(scn).rdbuf();
        const bool third_party = text.str().find("../../shared/models") != std::string::npos;
        if (third_party && !fs::is_directory("../shared/models")) continue;
        for (const char* mode : shading_modes) check_golden(scn, mode);
    }
    if (updating()) {
        std::ofstream(golden_dir / "CPU") << cpu_name() << "\n";
    }
}

// The golden set covers each bundled scene in each mode: none went missing.
TEST(Golden, EveryGoldenFileBelongsToABundledScene) {
    if (updating()) GTEST_SKIP() << "regenerating";
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(golden_dir)) {
        if (e.path().extension() != ".png") continue;
        ++files;
        const std::string stem = e.path().stem().string();
        const std::string scene = stem.substr(0, stem.rfind('-'));
        EXPECT_TRUE(fs::exists(fs::path("models") / (scene + ".scn"))) << e.path() << " has no scene";
    }
    EXPECT_EQ(files, bundled_scenes().size() * std::size(shading_modes));
}

}  // namespace
