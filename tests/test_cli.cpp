// test_cli.cpp — end-to-end tests of the shadelab command line.
//
// Every test runs the CLI binary through the shell: bin/shadelab, or the
// one named by $SHADELAB_BIN (make test points the sanitizer run at
// bin/shadelab-asan, so the CLI itself runs under ASan/UBSan too) (the
// test binary runs from the repository root), captures stdout, stderr and
// the exit status, and checks the PNG it wrote byte by byte (signature,
// IHDR size) and pixel by pixel (decoded with stb_image). Outputs and
// generated inputs go to a fresh folder under testing::TempDir(), removed
// after each test (TempFolder).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <stb_image.h>

#include "shadelab/sheet.hpp"

namespace fs = std::filesystem;

namespace {
// The CLI under test (see the file comment).
std::string cli_binary() {
    const char* env = std::getenv("SHADELAB_BIN");
    return env && *env ? env : "bin/shadelab";
}
}  // namespace

namespace {

const std::string bunny = "../shared/models/bunny/stanford-bunny.obj";
const std::string suzanne = "../shared/models/suzanne/suzanne.obj";
const std::string teapot = "../shared/models/teapot/teapot.obj";
const std::string spot = "../shared/models/spot/spot_quadrangulated.obj";
const std::string cornell = "../shared/models/cornell-box/CornellBox-Original.obj";
const std::string nan_obj = "../shared/models/edge/test-nan.obj";
const std::string showcase = "models/showcase.scn";
const std::string sphere_scene = "models/coarse-sphere.scn";
const std::string small = "--size 160x120";

// Every flag of the CLI contract; --help must document each one.
const std::vector<std::string> contract_flags = {
    "-o",      "--size",  "--shading", "--reflection", "--background", "--ambient", "--camera",
    "--light", "--cull",  "--two-sided", "--srgb",     "--threads",    "--explain", "--frames",
    "--no-timing", "--diff", "--quiet", "--help", "--shadows", "--no-shadows", "--max-depth", "--fresnel",
    "--normalized", "--light-samples", "--interp", "--aa"};

// Single-quoted for /bin/sh (a ' inside becomes '\'').
std::string sh_quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void write_file(const std::string& path, std::string_view text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }
bool contains(std::string_view s, std::string_view part) { return s.find(part) != std::string_view::npos; }

struct Result {
    int status = -1;  // exit code; 128 + signal when killed
    std::string out, err;
};

// A decoded PNG (RGB), plus what its header says.
struct Png {
    bool signature = false;
    int ihdr_width = 0, ihdr_height = 0;  // from the IHDR bytes
    int width = 0, height = 0;            // from the decoder
    std::vector<uint8_t> rgb;
    bool decoded() const { return !rgb.empty(); }
    double mean() const {
        double sum = 0;
        for (uint8_t v : rgb) sum += v;
        return rgb.empty() ? 0.0 : sum / static_cast<double>(rgb.size());
    }
    bool one_colour() const {
        for (size_t i = 3; i < rgb.size(); ++i)
            if (rgb[i] != rgb[i % 3]) return false;
        return true;
    }
    const uint8_t* at(int x, int y) const { return &rgb[(static_cast<size_t>(y) * width + x) * 3]; }
};

uint32_t big_endian32(const std::string& b, size_t at) {
    return (uint32_t(uint8_t(b[at])) << 24) | (uint32_t(uint8_t(b[at + 1])) << 16) |
           (uint32_t(uint8_t(b[at + 2])) << 8) | uint32_t(uint8_t(b[at + 3]));
}

Png read_png(const std::string& path) {
    Png png;
    const std::string bytes = read_file(path);
    static const std::string signature("\x89PNG\r\n\x1a\n", 8);
    png.signature = bytes.size() >= 8 && bytes.compare(0, 8, signature) == 0;
    // The first chunk must be IHDR: length, "IHDR", width, height (big-endian).
    if (bytes.size() >= 24 && bytes.compare(12, 4, "IHDR") == 0) {
        png.ihdr_width = static_cast<int>(big_endian32(bytes, 16));
        png.ihdr_height = static_cast<int>(big_endian32(bytes, 20));
    }
    int w = 0, h = 0, n = 0;
    unsigned char* px = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(bytes.data()),
                                              static_cast<int>(bytes.size()), &w, &h, &n, 3);
    if (px) {
        png.width = w;
        png.height = h;
        png.rgb.assign(px, px + static_cast<size_t>(w) * h * 3);
        stbi_image_free(px);
    }
    return png;
}

// A PNG that is complete, of the given size and not all one colour.
::testing::AssertionResult good_png(const std::string& path, int width, int height) {
    if (!fs::is_regular_file(path)) return ::testing::AssertionFailure() << path << " was not written";
    const Png png = read_png(path);
    if (!png.signature) return ::testing::AssertionFailure() << path << " has no PNG signature";
    if (png.ihdr_width != width || png.ihdr_height != height)
        return ::testing::AssertionFailure() << path << " IHDR says " << png.ihdr_width << "x" << png.ihdr_height
                                             << ", expected " << width << "x" << height;
    if (!png.decoded() || png.width != width || png.height != height)
        return ::testing::AssertionFailure() << path << " does not decode as a " << width << "x" << height << " PNG";
    if (png.one_colour()) return ::testing::AssertionFailure() << path << " is all one colour";
    return ::testing::AssertionSuccess();
}

// A failed run's stderr: exactly one line "shadelab: ..." containing every
// one of `parts`, any other line a warning, no crash report.
::testing::AssertionResult one_error_line(const Result& r, const std::vector<std::string>& parts = {}) {
    int errors = 0;
    std::string error;
    for (const std::string& line : lines_of(r.err)) {
        if (starts_with(line, "shadelab:")) {
            ++errors;
            error = line;
        } else if (!starts_with(line, "warning: ")) {
            return ::testing::AssertionFailure() << "unexpected stderr line: " << line << "\nstderr:\n" << r.err;
        }
    }
    if (contains(r.err, "terminate called") || contains(r.err, "Sanitizer") || contains(r.err, "Aborted"))
        return ::testing::AssertionFailure() << "crash report on stderr:\n" << r.err;
    if (errors != 1) return ::testing::AssertionFailure() << errors << " error lines, expected 1; stderr:\n" << r.err;
    for (const std::string& p : parts)
        if (!contains(error, p)) return ::testing::AssertionFailure() << "'" << error << "' does not mention '" << p << "'";
    if (contains(r.out, "wrote ")) return ::testing::AssertionFailure() << "a failed run reports a written file";
    return ::testing::AssertionSuccess();
}

// Runs a value of the form "label NUMBER" inside `line`: the number after `label`.
bool number_after(const std::string& line, const std::string& label, double* value) {
    const size_t at = line.find(label);
    if (at == std::string::npos) return false;
    const char* begin = line.c_str() + at + label.size();
    char* end = nullptr;
    *value = std::strtod(begin, &end);
    return end != begin;
}

// Reads one number at `pos` (digits and '.'), advancing `pos`.
bool read_number(const std::string& s, size_t& pos, double* value) {
    const size_t start = pos;
    while (pos < s.size() && ((s[pos] >= '0' && s[pos] <= '9') || s[pos] == '.')) ++pos;
    if (pos == start) return false;
    *value = std::strtod(s.substr(start, pos - start).c_str(), nullptr);
    return true;
}

bool read_literal(const std::string& s, size_t& pos, std::string_view lit) {
    if (s.compare(pos, lit.size(), lit) != 0) return false;
    pos += lit.size();
    return true;
}

// Parses exactly "frames: N  median X ms  min Y ms  max Z ms".
bool parse_frames_line(const std::string& line, int frames, double* med, double* lo, double* hi) {
    size_t pos = 0;
    return read_literal(line, pos, "frames: " + std::to_string(frames) + "  median ") && read_number(line, pos, med) &&
           read_literal(line, pos, " ms  min ") && read_number(line, pos, lo) &&
           read_literal(line, pos, " ms  max ") && read_number(line, pos, hi) && read_literal(line, pos, " ms") &&
           pos == line.size();
}

// A fresh folder under testing::TempDir(), removed with everything in it
// when the owner goes (also when a test fails or throws part way), so no
// shadelab-cli-* folder outlives the run.
class TempFolder {
public:
    TempFolder() {
        static std::atomic<int> counter{0};
        path_ = fs::path(::testing::TempDir()) /
                ("shadelab-cli-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
        fs::remove_all(path_);
        fs::create_directories(path_);
    }
    ~TempFolder() {
        std::error_code ec;  // a destructor must not throw: a folder that cannot go is left
        fs::remove_all(path_, ec);
    }
    TempFolder(const TempFolder&) = delete;
    TempFolder& operator=(const TempFolder&) = delete;
    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

class Cli : public ::testing::Test {
protected:
    void SetUp() override {
        ASSERT_TRUE(fs::exists(cli_binary())) << "build " << cli_binary() << " first (make all); run from the repo root";
    }

    std::string path(const std::string& name) const { return (dir_ / name).string(); }

    // Runs `prefix bin/shadelab args` through /bin/sh. `args` is shell text:
    // callers quote paths with sh_quote where they may hold blanks.
    Result run_with(const std::string& prefix, const std::string& args) const {
        const std::string out = path("stdout.txt"), err = path("stderr.txt");
        const std::string cmd = "(" + prefix + " exec " + cli_binary() + " " + args + ") >" + sh_quote(out) + " 2>" +
                                sh_quote(err) + " </dev/null";
        const int raw = std::system(cmd.c_str());
        Result r;
        if (raw != -1 && WIFEXITED(raw)) r.status = WEXITSTATUS(raw);
        else if (raw != -1 && WIFSIGNALED(raw)) r.status = 128 + WTERMSIG(raw);
        r.out = read_file(out);
        r.err = read_file(err);
        fs::remove(out);
        fs::remove(err);
        return r;
    }
    Result run(const std::string& args) const { return run_with("", args); }

    // Renders `input` with `flags` to `name` in the temp folder; expects success.
    Png render_ok(const std::string& input, const std::string& flags, const std::string& name) const {
        const Result r = run("render " + sh_quote(input) + " " + flags + " -o " + sh_quote(path(name)));
        EXPECT_EQ(r.status, 0) << input << " " << flags << "\n" << r.err;
        EXPECT_FALSE(contains(r.err, "shadelab:")) << r.err;
        return read_png(path(name));
    }

    // The names in the temp folder other than the capture files.
    std::vector<std::string> listing(const std::string& sub = "") const {
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(sub.empty() ? dir_ : dir_ / sub))
            names.push_back(e.path().filename().string());
        std::sort(names.begin(), names.end());
        return names;
    }

    const TempFolder temp_;
    const fs::path& dir_ = temp_.path();
};

// ---------------------------------------------------------------- renders

TEST_F(Cli, RendersEveryModelAndTheShowcase) {
    for (const std::string& input : {bunny, suzanne, teapot, spot, cornell, showcase}) {
        const std::string out = path(fs::path(input).stem().string() + ".png");
        const Result r = run("render " + input + " " + small + " -o " + sh_quote(out));
        EXPECT_EQ(r.status, 0) << input << "\n" << r.err;
        EXPECT_FALSE(contains(r.err, "shadelab:")) << r.err;
        EXPECT_TRUE(contains(r.out, "wrote " + out + " (160x120")) << r.out;
        EXPECT_TRUE(good_png(out, 160, 120)) << input;
    }
}

TEST_F(Cli, SceneSizeStatementIsHonouredWithoutSizeFlag) {
    const Result r = run("render " + showcase + " --quiet -o " + sh_quote(path("s.png")));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.out, "") << "--quiet prints nothing";
    EXPECT_TRUE(good_png(path("s.png"), 800, 600));  // showcase.scn: size 800 600
}

TEST_F(Cli, CreatesTheOutputFolderAndUsesTheDefaultOutputName) {
    const std::string deep = path("a/b/c/x.png");
    const Result r = run("render " + sphere_scene + " " + small + " -o " + sh_quote(deep));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(good_png(deep, 160, 120));

    // Without -o: out/<input stem>.png (and -compare for compare) under the working directory.
    const std::string bin = fs::absolute(cli_binary()).string();
    const std::string scene = fs::absolute(sphere_scene).string();
    const std::string cmd = "cd " + sh_quote(dir_.string()) + " && " + sh_quote(bin) + " render " + sh_quote(scene) +
                            " " + small + " >/dev/null 2>&1 && " + sh_quote(bin) + " compare " + sh_quote(scene) +
                            " " + small + " --no-timing >/dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    EXPECT_TRUE(good_png(path("out/coarse-sphere.png"), 160, 120));
    EXPECT_TRUE(fs::is_regular_file(path("out/coarse-sphere-compare.png")));
}

TEST_F(Cli, InputPathWithBlanks) {
    fs::create_directories(path("my models"));
    write_file(path("my models/tri.obj"), "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n");
    const Png png = render_ok(path("my models/tri.obj"), small, "my out.png");
    EXPECT_TRUE(good_png(path("my out.png"), 160, 120));
}

// ---------------------------------------------------------------- compare

TEST_F(Cli, CompareSheetIsReproducibleAndDiffAddsARow) {
    const std::string base = "compare " + showcase + " " + small + " --no-timing";
    ASSERT_EQ(run(base + " -o " + sh_quote(path("a.png"))).status, 0);
    ASSERT_EQ(run(base + " -o " + sh_quote(path("b.png"))).status, 0);
    ASSERT_EQ(run(base + " --threads 1 -o " + sh_quote(path("t1.png"))).status, 0);
    const Result r2 = run(base + " --threads 2 -o " + sh_quote(path("t2.png")));
    ASSERT_EQ(r2.status, 0) << r2.err;
    EXPECT_EQ(std::count(r2.out.begin(), r2.out.end(), '\n'), 7) << "six panel labels and the wrote line:\n" << r2.out;

    const std::string a = read_file(path("a.png"));
    EXPECT_FALSE(a.empty());
    EXPECT_TRUE(a == read_file(path("b.png"))) << "two runs differ";
    EXPECT_TRUE(read_file(path("t1.png")) == read_file(path("t2.png"))) << "--threads 1 and 2 differ";

    const Png sheet = read_png(path("a.png"));
    ASSERT_TRUE(good_png(path("a.png"), sheet.ihdr_width, sheet.ihdr_height));
    EXPECT_GE(sheet.width, 3 * 160);  // three shading columns
    EXPECT_GE(sheet.height, 2 * 120);  // two reflection rows

    // With timing (the labels then vary run to run) and the diff row.
    const Result rd = run("compare " + showcase + " " + small + " --diff -o " + sh_quote(path("d.png")));
    ASSERT_EQ(rd.status, 0) << rd.err;
    const Png diff = read_png(path("d.png"));
    ASSERT_TRUE(good_png(path("d.png"), diff.ihdr_width, diff.ihdr_height));
    EXPECT_EQ(diff.width, sheet.width);
    EXPECT_GE(diff.height, sheet.height + 120) << "the diff row is missing";
}

// ---------------------------------------------------------------- scene flags

TEST_F(Cli, ShadingAndReflectionFlags) {
    std::vector<std::string> images;
    for (const char* shading : {"flat", "gouraud", "phong"}) {
        for (const char* reflection : {"phong", "blinn"}) {
            const std::string name = std::string(shading) + "-" + reflection + ".png";
            const Result r = run("render " + sphere_scene + " " + small + " --explain --shading " + shading +
                                 " --reflection " + reflection + " -o " + sh_quote(path(name)));
            ASSERT_EQ(r.status, 0) << r.err;
            EXPECT_TRUE(good_png(path(name), 160, 120));
            bool shading_line = false, reflection_line = false;
            for (const std::string& line : lines_of(r.out)) {
                if (starts_with(line, "  shading ") && contains(line, shading)) shading_line = true;
                if (starts_with(line, "  reflection ") && contains(line, reflection)) reflection_line = true;
            }
            EXPECT_TRUE(shading_line && reflection_line) << shading << "/" << reflection << ":\n" << r.out;
            images.push_back(read_file(path(name)));
        }
    }
    // images: flat/phong, flat/blinn, gouraud/phong, gouraud/blinn, phong/phong, phong/blinn.
    // Each shading mode changes the image; so does the reflection model under
    // Phong shading (Gouraud misses this sphere's highlight by design, see
    // coarse-sphere.scn, so there both models may agree).
    for (size_t r = 0; r < 2; ++r) {
        EXPECT_TRUE(images[r] != images[2 + r]) << "flat = gouraud, reflection " << r;
        EXPECT_TRUE(images[r] != images[4 + r]) << "flat = phong, reflection " << r;
        EXPECT_TRUE(images[2 + r] != images[4 + r]) << "gouraud = phong, reflection " << r;
    }
    EXPECT_TRUE(images[4] != images[5]) << "--reflection has no effect under Phong shading";
    for (const char* bad : {"--shading gourand", "--reflection cook-torrance", "--shading ''"}) {
        const Result r = run("render " + sphere_scene + " " + small + " " + bad + " -o " + sh_quote(path("x.png")));
        EXPECT_EQ(r.status, 2) << bad;
        EXPECT_TRUE(one_error_line(r, {std::string(bad).substr(0, std::string(bad).find(' '))})) << bad;
    }
}

TEST_F(Cli, SizeFlag) {
    render_ok(teapot, "--size 320x200", "teapot.png");
    EXPECT_TRUE(good_png(path("teapot.png"), 320, 200));
    render_ok(showcase, "--size 320x200", "showcase.png");  // overrides the scene's size 800 600
    EXPECT_TRUE(good_png(path("showcase.png"), 320, 200));
    render_ok(sphere_scene, "--size 1x1", "one.png");
    const Png one = read_png(path("one.png"));
    EXPECT_TRUE(one.signature);
    EXPECT_EQ(one.ihdr_width, 1);
    EXPECT_EQ(one.ihdr_height, 1);
}

TEST_F(Cli, SrgbChangesTheImageAndBrightensMidTones) {
    const Png linear = render_ok(suzanne, small, "linear.png");
    const Png srgb = render_ok(suzanne, small + " --srgb", "srgb.png");
    ASSERT_TRUE(linear.decoded() && srgb.decoded());
    EXPECT_TRUE(linear.rgb != srgb.rgb) << "--srgb has no effect";
    // The sRGB curve lies above the identity on (0, 1).
    EXPECT_GT(srgb.mean(), linear.mean());
}

TEST_F(Cli, LightFlagReplacesTheRig) {
    const Png rig = render_ok(bunny, small, "rig.png");
    const Png dim = render_ok(bunny, small + " --light point:0,2,4:0.05,0.05,0.05", "dim.png");
    ASSERT_TRUE(rig.decoded() && dim.decoded());
    EXPECT_LT(dim.mean(), rig.mean()) << "a single dim light must be darker than the three-light rig";
    EXPECT_FALSE(dim.one_colour());  // the ambient term still shows the model

    // In a scene file too (showcase has two point lights); --light repeats.
    const auto lights_line = [&](const std::string& flags) {
        const Result r = run("render " + showcase + " " + small + " --explain " + flags + " -o " +
                             sh_quote(path("l.png")));
        EXPECT_EQ(r.status, 0) << flags << "\n" << r.err;
        for (const std::string& line : lines_of(r.out))
            if (starts_with(line, "  lights ")) return line;
        return std::string("(no lights line)");
    };
    EXPECT_TRUE(contains(lights_line(""), "2 point, 0 directional"));
    EXPECT_TRUE(contains(lights_line("--light point:0,1.5,1:1,1,1"), "1 point, 0 directional"));
    EXPECT_TRUE(contains(lights_line("--light directional:0,-1,-1:1,1,1"), "0 point, 1 directional"));
    EXPECT_TRUE(contains(lights_line("--light point:0,1.5,1:1,1,1 --light directional:0,-1,-1:1,1,1"),
                         "1 point, 1 directional"));
}

// The "triangles: N in, M culled, ..." line of --explain.
double culled_in(const std::string& out) {
    for (const std::string& line : lines_of(out)) {
        double in = 0, culled = -1;
        if (starts_with(line, "triangles: ") && number_after(line, "triangles: ", &in) &&
            number_after(line, "in, ", &culled))
            return culled;
    }
    return -1;
}

TEST_F(Cli, CullDropsBackFaces) {
    for (const std::string& input : {teapot, cornell}) {
        const Result off = run("render " + input + " " + small + " --explain -o " + sh_quote(path("off.png")));
        const Result on = run("render " + input + " " + small + " --explain --cull -o " + sh_quote(path("on.png")));
        ASSERT_EQ(off.status, 0) << off.err;
        ASSERT_EQ(on.status, 0) << on.err;
        EXPECT_EQ(culled_in(off.out), 0) << off.out;
        EXPECT_GT(culled_in(on.out), 0) << on.out;
        EXPECT_TRUE(good_png(path("on.png"), 160, 120));
    }
}

TEST_F(Cli, TwoSidedBackgroundAmbientCameraThreads) {
    // --two-sided shows in the plan.
    const Result ts = run("render " + teapot + " " + small + " --two-sided --explain -o " + sh_quote(path("ts.png")));
    ASSERT_EQ(ts.status, 0) << ts.err;
    EXPECT_TRUE(contains(ts.out, "two-sided lighting")) << ts.out;

    // --background: a corner of the lone-OBJ frame is background.
    const Png red = render_ok(teapot, small + " --background 1,0,0", "red.png");
    ASSERT_TRUE(red.decoded());
    EXPECT_EQ(red.at(0, 0)[0], 255);
    EXPECT_EQ(red.at(0, 0)[1], 0);
    EXPECT_EQ(red.at(0, 0)[2], 0);

    // --ambient: more ambient light, a brighter image.
    const Png dark = render_ok(teapot, small + " --ambient 0,0,0", "dark.png");
    const Png bright = render_ok(teapot, small + " --ambient 1,1,1", "bright.png");
    EXPECT_LT(dark.mean(), bright.mean());

    // --camera: looking away from the model leaves only the background.
    const Png away = render_ok(teapot, small + " --camera 0,0,3:0,0,6:0,1,0:45:0.1:100", "away.png");
    ASSERT_TRUE(away.decoded());
    EXPECT_TRUE(away.one_colour());
    const Png close = render_ok(teapot, small + " --camera 0,0,2:0,0,0:0,1,0:45:0.1:100", "close.png");
    EXPECT_TRUE(good_png(path("close.png"), 160, 120));

    // --threads: the image does not depend on the thread count.
    render_ok(bunny, small + " --threads 1", "t1.png");
    render_ok(bunny, small + " --threads 2", "t2.png");
    render_ok(bunny, small + " --threads 0", "t0.png");
    const std::string t1 = read_file(path("t1.png"));
    EXPECT_FALSE(t1.empty());
    EXPECT_TRUE(t1 == read_file(path("t2.png"))) << "--threads 1 and 2 differ";
    EXPECT_TRUE(t1 == read_file(path("t0.png"))) << "--threads 1 and 0 differ";
}

// ---------------------------------------------------------------- --explain, --frames

TEST_F(Cli, ExplainPrintsThePlanAndEveryStage) {
    const Result r = run("render " + showcase + " " + small + " --explain -o " + sh_quote(path("e.png")));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(contains(r.out, "effect plan:")) << r.out;
    for (const char* part : {"  shading ", "  reflection ", "  lights ", "  kernel "})
        EXPECT_TRUE(contains(r.out, part)) << part << "\n" << r.out;
    int stage_lines = 0;
    for (const std::string& line : lines_of(r.out)) {
        if (!starts_with(line, "stages")) continue;
        ++stage_lines;
        for (const char* stage : {"load", "transform", "clip", "rasterize", "shade", "write"}) {
            double ms = -1;
            EXPECT_TRUE(number_after(line, std::string(stage) + " ", &ms)) << stage << " missing: " << line;
            EXPECT_GE(ms, 0.0) << stage;
        }
    }
    EXPECT_EQ(stage_lines, 1) << r.out;
}

TEST_F(Cli, FramesPrintsMedianMinMax) {
    const Result r = run("render " + sphere_scene + " " + small + " --frames 3 -o " + sh_quote(path("f.png")));
    ASSERT_EQ(r.status, 0) << r.err;
    int frame_lines = 0;
    for (const std::string& line : lines_of(r.out)) {
        if (!starts_with(line, "frames")) continue;
        ++frame_lines;
        double med = -1, lo = -1, hi = -1;
        ASSERT_TRUE(parse_frames_line(line, 3, &med, &lo, &hi)) << "'" << line << "'";
        EXPECT_LE(0.0, lo);
        EXPECT_LE(lo, med);
        EXPECT_LE(med, hi);
    }
    EXPECT_EQ(frame_lines, 1) << r.out;
    EXPECT_TRUE(good_png(path("f.png"), 160, 120));
    // The wrote line names what it timed: the first frame, and the warm median.
    EXPECT_TRUE(contains(r.out, "wrote " + path("f.png") + " (160x120, first frame ")) << r.out;
    EXPECT_TRUE(contains(r.out, " ms, warm frame median ")) << r.out;
    const Result one = run("render " + sphere_scene + " " + small + " -o " + sh_quote(path("g.png")));
    EXPECT_TRUE(contains(one.out, "(160x120, first frame ")) << one.out;
    EXPECT_FALSE(contains(one.out, "warm")) << one.out;

    // The parser itself rejects near misses.
    double a, b, c;
    EXPECT_TRUE(parse_frames_line("frames: 3  median 1.5 ms  min 1 ms  max 2.25 ms", 3, &a, &b, &c));
    EXPECT_FALSE(parse_frames_line("frames: 3 median 1.5 ms  min 1 ms  max 2.25 ms", 3, &a, &b, &c));
    EXPECT_FALSE(parse_frames_line("frames: 3  median 1.5 ms  min 1 ms  max 2.25 ms ", 3, &a, &b, &c));
    EXPECT_FALSE(parse_frames_line("frames: 4  median 1.5 ms  min 1 ms  max 2.25 ms", 3, &a, &b, &c));
}

// ---------------------------------------------------------------- usage

TEST_F(Cli, HelpDocumentsEveryFlag) {
    for (const char* args : {"--help", "-h", "help", "render --help", "compare x.scn --help"}) {
        const Result r = run(args);
        EXPECT_EQ(r.status, 0) << args;
        EXPECT_EQ(r.err, "") << args;
        const std::vector<std::string> lines = lines_of(r.out);
        for (const std::string& flag : contract_flags) {
            // Each flag heads a line of the options list: "  FLAG VALUE   help".
            const bool documented = std::any_of(lines.begin(), lines.end(), [&](const std::string& l) {
                return starts_with(l, "  " + flag + " ") || l == "  " + flag;
            });
            EXPECT_TRUE(documented) << flag << " missing from " << args;
        }
        for (const char* word : {"render", "compare", "bench", "exit codes"}) EXPECT_TRUE(contains(r.out, word)) << word;
    }
    // Output that cannot be written is a failure, not a silent success.
    if (fs::exists("/dev/full")) {
        const int raw = std::system((cli_binary() + " --help >/dev/full 2>/dev/null").c_str());
        EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 1) << "--help to a full disk";
    }
}

TEST_F(Cli, BadUsageExitsTwoWithOneLine) {
    const std::string o = " -o " + sh_quote(path("x.png"));
    const std::string in = sphere_scene + " ";
    struct Case {
        std::string args;
        std::string mention;  // what the message must name
    };
    const std::vector<Case> cases = {
        {"", "command"},
        {"paint " + in, "paint"},
        {"render", "INPUT"},
        {"render " + in + "--bogus" + o, "--bogus"},
        {"render " + in + "-x" + o, "-x"},
        {"render " + in + in + o, "more than one input"},
        {"render " + in + "--diff" + o, "--diff"},
        {"render " + in + "--no-timing" + o, "--no-timing"},
        {"compare " + in + "--explain" + o, "--explain"},
        {"compare " + in + "--frames 2" + o, "--frames"},
        {"render " + in + "-o ''", "-o"},
        {"render " + in + "--size 0x10" + o, "--size"},
        {"render " + in + "--size 20000x10" + o, "--size"},
        {"render " + in + "--size 10x20000" + o, "--size"},
        {"render " + in + "--size abc" + o, "--size"},
        {"render " + in + "--size 10" + o, "--size"},
        {"render " + in + "--size 10x10x10" + o, "--size"},
        {"render " + in + "--size -5x10" + o, "--size"},
        {"render " + in + "--size 1.5x10" + o, "--size"},
        {"render " + in + "--frames 0" + o, "--frames"},
        {"render " + in + "--frames abc" + o, "--frames"},
        {"render " + in + "--frames -1" + o, "--frames"},
        {"render " + in + "--threads abc" + o, "--threads"},
        {"render " + in + "--threads -1" + o, "--threads"},
        {"render " + in + "--light spot:1,2,3:1,1,1" + o, "--light"},
        {"render " + in + "--light point:1,2,3" + o, "--light"},
        {"render " + in + "--light point:1,2,3:-1,1,1" + o, "--light"},
        {"render " + in + "--light directional:0,0,0:1,1,1" + o, "--light"},
        {"render " + in + "--camera 0,0,3:0,0,0" + o, "--camera"},
        {"render " + in + "--camera 0,0,3:0,0,3:0,1,0:45:0.1:100" + o, "--camera"},
        {"render " + in + "--camera 0,0,3:0,0,0:0,1,0:200:0.1:100" + o, "--camera"},
        {"render " + in + "--background 1,0" + o, "--background"},
        {"render " + in + "--ambient a,b,c" + o, "--ambient"},
        {"bench --bogus", "--bogus"},
        // A bad flag value is reported before the (missing) input is read.
        {"render " + path("missing.obj") + " --size 0x10" + o, "--size"},
        // A control byte in an argument stays on the one line.
        {"render " + in + "\"$(printf '%s\\ny' --x)\"" + o, "--x\\x0ay"},
    };
    for (const Case& c : cases) {
        const Result r = run(c.args);
        EXPECT_EQ(r.status, 2) << c.args << "\n" << r.err;
        EXPECT_TRUE(one_error_line(r, {c.mention})) << c.args;
        EXPECT_FALSE(fs::exists(path("x.png"))) << c.args;
    }
    // A missing value, for every flag that takes one.
    for (const char* flag : {"-o", "--size", "--shading", "--reflection", "--background", "--ambient", "--camera",
                             "--light", "--threads", "--frames"}) {
        const Result r = run("render " + in + flag);
        EXPECT_EQ(r.status, 2) << flag;
        EXPECT_TRUE(one_error_line(r, {flag, "needs a value"})) << flag;
    }
}

TEST_F(Cli, MalformedOptionValuesAreUsageErrors) {
    // Each value, pasted into a statement as it was, used to pass: the scene
    // parser read '#' as a comment, blanks and commas as separators and
    // quotes as quoting. Every one must be refused with the flag and the value.
    const std::string o = " -o " + sh_quote(path("x.png"));
    const std::string in = sphere_scene + " ";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"--size", "64x48x"},
        {"--size", "64x48 # junk"},
        {"--size", "x48"},
        {"--size", "64,48"},
        {"--size", "64x48:1"},
        {"--background", ",,1,,1,1,"},
        {"--background", "1,1,1,"},
        {"--background", "1, 1,1"},
        {"--ambient", "1,,1"},
        {"--ambient", "1,1,1#"},
        {"--camera", "0,0,3:0,0,0:0,1,0:45:0.1:100:"},
        {"--camera", "0,0,3:0,0,0:0,1,0:45:0.1:100:200"},
        {"--camera", "0,0,3:0,0,0:0,1,0,0:45:0.1:100"},
        {"--camera", "0,0,3::0,1,0:45:0.1:100"},
        {"--camera", "0,0,3:0,0,0:0,1,0:45,50:0.1:100"},
        {"--light", "point:1,2,3:4,5,6#"},
        {"--light", "point:1,2,3:4,5,6:"},
        {"--light", "point:1,2,3,4:4,5,6"},
        {"--light", ":1,2,3:4,5,6"},
        {"--light", "point,directional:1,2,3:4,5,6"},
        {"--shading", "\"flat\""},
        {"--shading", "'flat'"},
        {"--shading", "flat,phong"},
        {"--shading", "flat phong"},
        {"--shading", ""},
        {"--reflection", "blinn#"},
        {"--threads", "2 "},
        {"--threads", "1,2"},
        {"--frames", " 5"},
    };
    for (const auto& [flag, value] : cases) {
        const std::string args = "render " + in + flag + " " + sh_quote(value) + o;
        const Result r = run(args);
        EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
        EXPECT_TRUE(one_error_line(r, {flag + ": bad value '" + value + "'"})) << args;
        EXPECT_FALSE(fs::exists(path("x.png"))) << args;
    }
    // The well-formed values still work, with every field where it belongs.
    const Png png = render_ok(sphere_scene,
                              "--size 64x48 --background 1,0,0 --ambient 0,0,0 --shading flat --reflection phong "
                              "--threads 2 --camera 0,0,3:0,0,0:0,1,0:45:0.1:100 --light directional:0,0,-1:1,1,1",
                              "ok.png");
    ASSERT_EQ(png.width, 64);
    ASSERT_EQ(png.height, 48);
    EXPECT_EQ(png.at(0, 0)[0], 255);  // the background, red
    EXPECT_EQ(png.at(0, 0)[1], 0);
}

// ---------------------------------------------------------------- bad input

TEST_F(Cli, SceneFileMustBeARegularFileWithoutControlBytes) {
    const std::string o = " " + small + " -o " + sh_quote(path("x.png"));
    // A symlink to a device (the review's /dev/zero read without end; the
    // test uses /dev/null so that a regression fails instead of filling memory).
    fs::create_symlink("/dev/null", path("dev.scn"));
    Result r = run("render " + sh_quote(path("dev.scn")) + o);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_TRUE(one_error_line(r, {path("dev.scn") + ": not a regular file"}));

    // A NUL in a model path would load the path cut at the NUL (s.obj).
    write_file(path("s.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    write_file(path("nul.scn"), std::string("size 8 8\nmodel s.obj\0junk\n", 26));
    r = run("render " + sh_quote(path("nul.scn")) + o);
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_TRUE(one_error_line(r, {path("nul.scn") + ":2:", "control byte '\\x00'"}));
    EXPECT_FALSE(fs::exists(path("x.png")));
}


TEST_F(Cli, MissingAndUnreadableInputs) {
    const std::string o = " " + small + " -o " + sh_quote(path("x.png"));
    for (const std::string& input : {path("missing.obj"), path("missing.scn")}) {
        const Result r = run("render " + sh_quote(input) + o);
        EXPECT_EQ(r.status, 1) << input;
        EXPECT_TRUE(one_error_line(r, {input})) << input;
    }
    write_file(path("notes.txt"), "hello\n");
    Result r = run("render " + sh_quote(path("notes.txt")) + o);
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {path("notes.txt")}));

    fs::create_directories(path("folder.obj"));
    r = run("render " + sh_quote(path("folder.obj")) + o);
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {path("folder.obj")}));

    write_file(path("empty.obj"), "");
    r = run("render " + sh_quote(path("empty.obj")) + o);
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {path("empty.obj"), "no faces"}));

    // A scene naming a missing model: the scene's file:line and the model.
    write_file(path("s.scn"), "size 64 48\nmodel nothere.obj\n");
    r = run("compare " + sh_quote(path("s.scn")) + o);
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {path("s.scn") + ":2:", "nothere.obj"}));
    EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, MalformedObjNamesFileAndLine) {
    const std::string o = " " + small + " -o " + sh_quote(path("x.png"));
    const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    struct Case {
        std::string name, text;
        int line;
    };
    const std::vector<Case> cases = {
        {"broken-f.obj", tri + "f 1/2/3/4 x\n", 5},
        {"zero-index.obj", tri + "f 0 1 2\n", 5},
        {"out-of-range.obj", tri + "f 1 2 9\n", 5},
        {"bad-v.obj", "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n", 2},
        {"inf-v.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", 3},
    };
    for (const Case& c : cases) {
        write_file(path(c.name), c.text);
        const Result r = run("render " + sh_quote(path(c.name)) + o);
        EXPECT_EQ(r.status, 1) << c.name;
        EXPECT_TRUE(one_error_line(r, {path(c.name) + ":" + std::to_string(c.line) + ":"})) << c.name;
    }
    // The NaN vertex of the edge-case file: file:line of its `v nan` line.
    int nan_line = 0, line = 0;
    for (const std::string& l : lines_of(read_file(nan_obj))) {
        ++line;
        if (starts_with(l, "v ") && contains(l, "nan") && nan_line == 0) nan_line = line;
    }
    ASSERT_GT(nan_line, 0) << nan_obj;
    const Result r = run("render " + nan_obj + o);
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {nan_obj + ":" + std::to_string(nan_line) + ":"}));
    EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, ObjWithoutTrianglesIsBadInput) {
    for (const char* name : {"line-prim.obj", "points-prim.obj"}) {
        const std::string input = std::string("../shared/models/edge/") + name;
        const Result r = run("render " + input + " " + small + " -o " + sh_quote(path("x.png")));
        EXPECT_EQ(r.status, 1) << name;
        EXPECT_TRUE(one_error_line(r, {input})) << name;
    }
    EXPECT_FALSE(fs::exists(path("x.png")));
}

TEST_F(Cli, MissingMtlIsAWarning) {
    write_file(path("m.obj"), "mtllib nothere.mtl\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nusemtl red\nf 1 2 3\n");
    const Result r = run("render " + sh_quote(path("m.obj")) + " " + small + " -o " + sh_quote(path("m.png")));
    EXPECT_EQ(r.status, 0) << r.err;
    bool named = false;
    for (const std::string& line : lines_of(r.err)) {
        EXPECT_TRUE(starts_with(line, "warning: ")) << line;
        if (contains(line, "nothere.mtl")) named = true;
    }
    EXPECT_TRUE(named) << r.err;
    EXPECT_TRUE(good_png(path("m.png"), 160, 120));
}

TEST_F(Cli, BadSceneFilesNameFileAndLine) {
    struct Case {
        std::string text;
        int line;
        std::string mention;
    };
    const std::string model = "model " + fs::absolute(teapot).string() + "\n";
    const std::vector<Case> cases = {
        {model + "size 0 10\n", 2, "size"},
        {model + "\nsize 20000 10\n", 3, "size"},
        {model + "size 10 16385\n", 2, "size"},
        {model + "size 64 48\nfrobnicate 3\n", 3, "frobnicate"},
        {"# a comment\nshading glossy\n" + model, 2, "glossy"},
        {model + "camera eye 0 0 3 target 0 0 0 up 0 1 0 fov abc near 0.1 far 100\n", 2, "fov"},
        {model + "light point position 1 2 3\n", 2, "intensity"},
    };
    int k = 0;
    for (const Case& c : cases) {
        const std::string scn = path("bad" + std::to_string(k++) + ".scn");
        write_file(scn, c.text);
        for (const char* command : {"render", "compare"}) {
            const Result r = run(std::string(command) + " " + sh_quote(scn) + " -o " + sh_quote(path("x.png")));
            EXPECT_EQ(r.status, 1) << c.text;
            EXPECT_TRUE(one_error_line(r, {scn + ":" + std::to_string(c.line) + ":", c.mention})) << c.text;
        }
    }
    EXPECT_FALSE(fs::exists(path("x.png")));
}

// ---------------------------------------------------------------- output

TEST_F(Cli, UnwritableOutputNamesTheFileAndLeavesNothing) {
    const std::string flags = "render " + sphere_scene + " " + small + " -o ";
    // A folder that cannot be created.
    Result r = run(flags + "/proc/forbidden/x.png");
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {"/proc/forbidden/x.png"}));

    // A parent that is a regular file.
    write_file(path("plain"), "not a folder");
    r = run(flags + sh_quote(path("plain/x.png")));
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {path("plain/x.png")}));

    // The output path is a folder.
    fs::create_directories(path("dir.png"));
    r = run(flags + sh_quote(path("dir.png")));
    EXPECT_EQ(r.status, 1);
    EXPECT_TRUE(one_error_line(r, {path("dir.png")}));
    EXPECT_TRUE(fs::is_directory(path("dir.png")));
    EXPECT_TRUE(fs::is_empty(path("dir.png")));

    EXPECT_EQ(listing(), (std::vector<std::string>{"dir.png", "plain"})) << "a partial or temporary file was left";
}

TEST_F(Cli, LongOutputNameIsWritten) {
    // 250 bytes: a valid name (the limit is 255), but the old temporary
    // name "<name>.tmp-<pid>-<n>" beside it was longer than the limit.
    const std::string name = std::string(246, 'a') + ".png";
    render_ok(sphere_scene, small, name);
    EXPECT_TRUE(good_png(path(name), 160, 120));
    EXPECT_EQ(listing(), std::vector<std::string>{name}) << "a temporary file was left";
}

TEST_F(Cli, PlantedSymlinkAtTheTemporaryNameIsNotFollowed) {
    // A symlink planted where the CLI will put its temporary file, pointing
    // at a file it must not touch. The shell knows the pid the CLI will
    // have ($$, kept by exec); both the old and the new temporary names are
    // planted. The write must not go through the link.
    fs::create_directories(path("out"));
    write_file(path("victim"), "precious");
    const std::string target = path("out/t.png");
    const std::string script = "ln -s \"$1\" \"$2.tmp-$$-0\" && ln -s \"$1\" \"$3/.shadelab-$$-0.tmp\" && exec \"$4\" render "
                               "\"$5\" --size 32x24 --quiet -o \"$2\"";
    const std::string cmd = "sh -c " + sh_quote(script) + " sh " + sh_quote(path("victim")) + " " + sh_quote(target) +
                            " " + sh_quote(path("out")) + " " + sh_quote(cli_binary()) + " " + sh_quote(sphere_scene) +
                            " >" + sh_quote(path("err.txt")) + " 2>&1";
    const int raw = std::system(cmd.c_str());
    EXPECT_TRUE(raw != -1 && WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << read_file(path("err.txt"));
    EXPECT_EQ(read_file(path("victim")), "precious") << "the write followed the planted symlink";
    EXPECT_TRUE(good_png(target, 32, 24));
    EXPECT_FALSE(fs::is_symlink(fs::symlink_status(target))) << "the PNG is a renamed planted link";
    // Nothing but the PNG and the two planted links is left in the folder.
    std::vector<std::string> names = listing("out");
    names.erase(std::remove_if(names.begin(), names.end(),
                               [](const std::string& n) { return fs::path(n).extension() == ".tmp" || contains(n, ".tmp-"); }),
                names.end());
    EXPECT_EQ(names, std::vector<std::string>{"t.png"});
    size_t links = 0;
    for (const auto& e : fs::directory_iterator(path("out"))) links += fs::is_symlink(e.symlink_status());
    EXPECT_EQ(links, 2u) << "only the two planted links";
}

TEST_F(Cli, FailedRunNeverReplacesAGoodPng) {
    fs::create_directories(path("keep"));
    const std::string target = path("keep/good.png");
    const std::string known = "known bytes of a good PNG";
    write_file(target, known);
    const std::string o = " -o " + sh_quote(target);

    // Bad input, bad usage, a bad scene.
    write_file(path("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    write_file(path("bad.scn"), "size 0 0\n");
    for (const std::string& args : {"render " + sh_quote(path("bad.obj")) + o, "render " + sphere_scene + " --size 0x1" + o,
                                    "compare " + sh_quote(path("bad.scn")) + o, "render " + nan_obj + o}) {
        const Result r = run(args);
        EXPECT_NE(r.status, 0) << args;
        EXPECT_TRUE(one_error_line(r)) << args;
        EXPECT_TRUE(read_file(target) == known) << "the good PNG was replaced: " << args;
    }

    // A write that fails part way (a file size limit stands in for a full
    // disk): the PNG must not be truncated in place, and no temporary stays.
    const std::string limit = "trap '' XFSZ; ulimit -f 2;";  // 1-2 KiB (sh counts 512- or 1024-byte blocks)
    for (const std::string& args : {"render " + bunny + " --size 320x240" + o,
                                    "compare " + bunny + " --size 160x120 --no-timing" + o}) {
        const Result r = run_with(limit, args);
        EXPECT_EQ(r.status, 1) << args << "\n" << r.err;
        EXPECT_TRUE(one_error_line(r, {target})) << args;
        EXPECT_TRUE(read_file(target) == known) << "the good PNG was replaced: " << args;
    }
    EXPECT_EQ(listing("keep"), std::vector<std::string>{"good.png"}) << "a temporary file was left";

    // And a run that succeeds does replace it, with a whole PNG.
    render_ok(bunny, small, "keep/good.png");
    EXPECT_TRUE(good_png(target, 160, 120));
    EXPECT_EQ(listing("keep"), std::vector<std::string>{"good.png"});
}

// ---------------------------------------------------------------- report, --aa, --interp

TEST_F(Cli, AaAndInterpFlags) {
    const Png plain = render_ok(sphere_scene, small, "plain.png");
    const Png aa1 = render_ok(sphere_scene, small + " --aa 1 --interp perspective", "aa1.png");
    EXPECT_EQ(aa1.rgb, plain.rgb);
    const Png aa2 = render_ok(sphere_scene, small + " --aa 2", "aa2.png");
    EXPECT_EQ(aa2.width, 160);
    EXPECT_NE(aa2.rgb, plain.rgb);
    const Result explain = run("render " + sphere_scene + " " + small + " --aa 2 --interp affine --explain -o " +
                               sh_quote(path("e.png")));
    EXPECT_EQ(explain.status, 0) << explain.err;
    EXPECT_TRUE(contains(explain.out, "interpolate  affine")) << explain.out;
    EXPECT_TRUE(contains(explain.out, "rendered at 320x240")) << explain.out;
}

TEST_F(Cli, AaAndInterpBadValues) {
    const struct {
        const char* args;
        const char* needle;
    } cases[] = {
        {"--aa 0", "shadelab: --aa: aa: expected an integer in 1..16"},
        {"--aa 17", "expected an integer in 1..16"},
        {"--aa 2,2", "--aa: bad value '2,2'"},
        {"--interp sideways", "shadelab: --interp: interp: unknown interpolation 'sideways'"},
        {"--size 2000x100 --aa 16", "shadelab: --aa: aa: with aa 16 the supersampled image would be 32000x1600"},
        {"--aa 16 --size 2000x100", "shadelab: --size: size: with aa 16 the supersampled image would be 32000x1600"},
    };
    for (const auto& c : cases) {
        const Result r = run("render " + sphere_scene + " " + c.args + " -o " + sh_quote(path("bad.png")));
        EXPECT_EQ(r.status, 2) << c.args;
        EXPECT_TRUE(contains(r.err, c.needle)) << c.args << ": " << r.err;
        EXPECT_FALSE(fs::exists(path("bad.png")));
    }
}

TEST_F(Cli, ReportQuickWritesTablesAndPlot) {
    const Result r = run("report --quick --quiet -o " + sh_quote(path("rep")));
    ASSERT_EQ(r.status, 0) << r.err;
    const std::string md = read_file(path("rep/accuracy.md"));
    EXPECT_TRUE(starts_with(md, "# Accuracy and its cost")) << md.substr(0, 200);
    for (const char* part : {"### 1. Shading mode", "### 2. Perspective-correct vs affine", "### 3. Anti-aliasing",
                             "### 4. Reflection model", "### 5. Number precision", "### 6. Fresnel",
                             "### 7. Reflection and refraction depth", "### 8. Area-light samples",
                             "### 9. Texture filter", "### 10. Bump map vs geometry", "### 11. Subsurface model",
                             "Fitted convergence slope", "Largest error over all angles", "Reference: "})
        EXPECT_TRUE(contains(md, part)) << part;
    EXPECT_FALSE(contains(md, "nan")) << "no NaN in the tables";
    const Png plot = read_png(path("rep/accuracy.png"));
    EXPECT_TRUE(plot.decoded());
    EXPECT_EQ(plot.width, 900);
    // The same plot as SVG, beside the PNG, its text as text.
    const std::string svg = read_file(path("rep/accuracy.svg"));
    EXPECT_TRUE(starts_with(svg, "<?xml")) << svg.substr(0, 100);
    EXPECT_TRUE(contains(svg, "viewBox=\"0 0 900 " + std::to_string(plot.height) + "\""));
    EXPECT_TRUE(contains(svg, "data-series=\"knob 1: flat shading\""));
    EXPECT_TRUE(contains(svg, "data-series=\"knob 10: bump map (Phong), 64² to 1024² texels\""));
    EXPECT_TRUE(contains(svg, ">time per frame (ms"));
    EXPECT_TRUE(svg.ends_with("</svg>\n"));
    EXPECT_TRUE(contains(md, "(accuracy.svg)"));
    const Result bad = run("report --bogus");
    EXPECT_EQ(bad.status, 2);
    EXPECT_TRUE(contains(bad.err, "report: unknown argument '--bogus'")) << bad.err;
    EXPECT_EQ(run("report -o").status, 2);
}

}  // namespace

// ---- the traced path from the command line (issues 3 and 5) ----------------

TEST_F(Cli, ShadowsFlagCastsRaysAndExplainShowsThem) {
    const std::string scene = "models/hard-shadows.scn";
    const Result off = run("render " + scene + " --size 120x80 --no-shadows --explain -o " + sh_quote(path("n.png")));
    ASSERT_EQ(off.status, 0) << off.err;
    EXPECT_FALSE(contains(off.out, "bvh:")) << off.out;  // no shadows, no mirrors: no BVH at all
    const Result on = run("render " + scene + " --size 120x80 --explain -o " + sh_quote(path("s.png")));
    ASSERT_EQ(on.status, 0) << on.err;
    EXPECT_TRUE(contains(on.out, "bvh: ")) << on.out;
    EXPECT_TRUE(contains(on.out, "shadow rays against the BVH")) << on.out;
    double rays = 0;
    EXPECT_TRUE(number_after(on.out, "rays: ", &rays)) << on.out;
    EXPECT_GT(rays, 0);
    for (const char* light : {"point light 0", "point light 1", "point light 2"})
        EXPECT_TRUE(contains(on.out, light)) << on.out;
    EXPECT_NE(read_file(path("n.png")), read_file(path("s.png")));
}

TEST_F(Cli, OpticsFlagsChangeTheImage) {
    const std::string scene = "models/optics.scn";
    const std::string base = "render " + scene + " --size 96x72 --light-samples 1 ";
    ASSERT_EQ(run(base + "-o " + sh_quote(path("exact.png"))).status, 0);
    ASSERT_EQ(run(base + "--fresnel schlick -o " + sh_quote(path("schlick.png"))).status, 0);
    ASSERT_EQ(run(base + "--max-depth 0 -o " + sh_quote(path("d0.png"))).status, 0);
    ASSERT_EQ(run(base + "--normalized -o " + sh_quote(path("norm.png"))).status, 0);
    const std::string exact = read_file(path("exact.png"));
    EXPECT_NE(exact, read_file(path("schlick.png")));
    EXPECT_NE(exact, read_file(path("d0.png")));
    EXPECT_NE(exact, read_file(path("norm.png")));
    const Result d0 = run(base + "--max-depth 0 --explain -o " + sh_quote(path("d0b.png")));
    EXPECT_TRUE(contains(d0.out, "mirror/glass rays: max-depth is 0")) << d0.out;
}

TEST_F(Cli, TracedFlagsRejectBadValues) {
    for (const char* bad : {"--max-depth 17", "--max-depth -1", "--fresnel fast", "--light-samples 5000",
                            "--light-samples x"}) {
        SCOPED_TRACE(bad);
        const Result r = run(std::string("render ") + showcase + " " + bad + " -o " + sh_quote(path("x.png")));
        EXPECT_EQ(r.status, 2) << r.err;
        EXPECT_TRUE(one_error_line(r));
    }
}

TEST_F(Cli, CompareSweepsOneKnob) {
    const Result r = run("compare models/optics.scn --size 64x48 --no-timing --fresnel all -o " + sh_quote(path("f.png")));
    ASSERT_EQ(r.status, 0) << r.err;
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_GE(lines.size(), 3u) << r.out;
    EXPECT_TRUE(starts_with(lines[0], "  none")) << r.out;
    EXPECT_TRUE(starts_with(lines[1], "  schlick")) << r.out;
    EXPECT_TRUE(contains(lines[1], "rmse")) << r.out;
    EXPECT_TRUE(starts_with(lines[2], "  exact")) << r.out;
    EXPECT_TRUE(contains(lines[2], "reference")) << r.out;
    const Result again = run("compare models/optics.scn --size 64x48 --no-timing --fresnel all -o " + sh_quote(path("g.png")));
    ASSERT_EQ(again.status, 0);
    EXPECT_EQ(read_file(path("f.png")), read_file(path("g.png")));  // reproducible without timing

    const Result samples = run("compare models/cornell-area.scn --size 48x48 --light-samples 1,4,16 --diff -o " +
                               sh_quote(path("l.png")));
    ASSERT_EQ(samples.status, 0) << samples.err;
    EXPECT_TRUE(contains(samples.out, "1 sample ")) << samples.out;
    EXPECT_TRUE(contains(samples.out, "16 samples")) << samples.out;
    // Errors against the last value fall as the sample count grows.
    double e1 = 0, e4 = 0;
    const std::vector<std::string> sl = lines_of(samples.out);
    ASSERT_TRUE(number_after(sl[0], "rmse ", &e1)) << samples.out;
    ASSERT_TRUE(number_after(sl[1], "rmse ", &e4)) << samples.out;
    EXPECT_GT(e1, e4);

    const Result two = run("compare " + showcase + " --fresnel all --max-depth 0,1 -o " + sh_quote(path("t.png")));
    EXPECT_EQ(two.status, 2);
    EXPECT_TRUE(contains(two.err, "one knob at a time")) << two.err;
    const Result empty = run("compare " + showcase + " --max-depth 0,,1 -o " + sh_quote(path("u.png")));
    EXPECT_EQ(empty.status, 2);
    EXPECT_TRUE(one_error_line(empty));
}

// compare --subsurface all: one panel per model (diffuse, dipole, burley,
// walk), each with its time and its error against the walk. A sphere of
// models/ in whole milk, written beside the scene: no third-party model.
TEST_F(Cli, CompareSubsurfaceAllSweepsTheModels) {
    write_file(path("milk.mtl"), "newmtl milk\nKd 0.8 0.8 0.8\nKs 0.1 0.1 0.1\nsubsurface wholemilk\nsubsurface_scale 0.05\n");
    write_file(path("milk.scn"), "size 64 48\ncamera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 near 0.1 far 100\n"
                                 "model " + fs::absolute("models/sphere-320.obj").string() + " material milk.mtl\n"
                                 "light point position -1 2 -3 intensity 12 12 12\nlight point position 3 1 1 intensity 8 8 8\n");
    const Result r = run("compare " + sh_quote(path("milk.scn")) + " --subsurface all --subsurface-samples 2 -o " +
                         sh_quote(path("m.png")));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(r.err, "");  // the scene has a medium: no warning
    const std::vector<std::string> lines = lines_of(r.out);
    ASSERT_EQ(lines.size(), 5u) << r.out;
    const char* models[] = {"  diffuse", "  dipole", "  burley", "  walk"};
    for (int k = 0; k < 4; ++k) {
        EXPECT_TRUE(starts_with(lines[k], models[k])) << lines[k];
        EXPECT_TRUE(contains(lines[k], " ms")) << "a time per panel: " << lines[k];
        EXPECT_TRUE(contains(lines[k], k < 3 ? "rmse" : "reference")) << lines[k];
    }
    const shadelab::SheetLayout L = shadelab::sheet_layout(64, 48, false, 4, 1);
    EXPECT_TRUE(contains(lines[4], "(" + std::to_string(L.width) + "x" + std::to_string(L.height) + ")")) << lines[4];
    EXPECT_TRUE(good_png(path("m.png"), L.width, L.height));
    // Each panel is its own model: none is the walk's image (the scene
    // without a medium below gives rmse 0 everywhere).
    for (int k = 0; k < 3; ++k) {
        double rmse = 0;
        ASSERT_TRUE(number_after(lines[k], "rmse ", &rmse)) << lines[k];
        EXPECT_GT(rmse, 0.001) << lines[k];
    }

    // A scene without a medium: the same panel four times, and a warning that says so.
    const Result none = run("compare " + sphere_scene + " --size 40x30 --no-timing --subsurface all -o " + sh_quote(path("n.png")));
    ASSERT_EQ(none.status, 0) << none.err;
    EXPECT_TRUE(contains(none.err, "warning: " + sphere_scene + ": no material has a subsurface medium")) << none.err;
    EXPECT_TRUE(contains(none.out, "  diffuse  rmse 0.0000 max 0.000")) << none.out;
    const Result quiet = run("compare " + sphere_scene + " --size 40x30 --no-timing --quiet --subsurface all -o " +
                             sh_quote(path("q.png")));
    EXPECT_EQ(quiet.err, "");
    const Result samples = run("compare " + sh_quote(path("milk.scn")) + " --no-timing --subsurface-samples 1,4 -o " +
                               sh_quote(path("s.png")));
    ASSERT_EQ(samples.status, 0) << samples.err;
    EXPECT_TRUE(starts_with(samples.out, "  1 sample ")) << samples.out;
    EXPECT_TRUE(contains(samples.out, "  4 samples  reference")) << samples.out;
}

TEST_F(Cli, BadSubsurfaceModelIsOneLineError) {
    for (const std::string command : {"compare", "render"}) {
        for (const char* bad : {"bogus", "dipole,bogus", "Dipole"}) {
            SCOPED_TRACE(command + " " + bad);
            const Result r = run(command + " " + sphere_scene + " --subsurface " + bad + " -o " + sh_quote(path("x.png")));
            EXPECT_EQ(r.status, 2) << r.err;
            // render takes one model: a list is a bad value there, an unknown model in compare.
            if (command == "render" && std::string(bad).find(',') != std::string::npos)
                EXPECT_TRUE(one_error_line(r, {"--subsurface", bad}));
            else
                EXPECT_TRUE(one_error_line(r, {"--subsurface", "unknown model", "expected 'diffuse'"}));
            EXPECT_FALSE(fs::exists(path("x.png")));
        }
    }
    // `all` is a sweep: compare only.
    const Result all = run("render " + sphere_scene + " --subsurface all -o " + sh_quote(path("x.png")));
    EXPECT_EQ(all.status, 2);
    EXPECT_TRUE(one_error_line(all, {"--subsurface", "'all'"}));
}

// The frame time the CLI reports ("first frame N ms"), or -1.
double first_frame_ms(const std::string& out) {
    const size_t at = out.find("first frame ");
    if (at == std::string::npos) return -1.0;
    return std::atof(out.c_str() + at + std::string_view("first frame ").size());
}

TEST_F(Cli, ProgressBarOnlyOnATerminal) {
    // The bar shows for frames expected to take over a second. The piped run
    // measures this build's speed on the area light (one thread); the
    // terminal runs then take more samples, and past 4096 a larger image, so
    // that theirs takes about 3 s whatever the build (a fixed 640 samples
    // fell under the second once the sampled kernel got faster).
    const std::string scene = "render models/cornell-area.scn --threads 1 ";
    const Result piped = run(scene + "--size 160x160 --light-samples 640 -o " + sh_quote(path("p.png")));
    ASSERT_EQ(piped.status, 0) << piped.err;
    EXPECT_EQ(piped.err, "");  // nothing but the result in pipes and logs
    const double ms = first_frame_ms(piped.out);
    ASSERT_GT(ms, 0.0) << piped.out;
    const double scale = std::clamp(3000.0 / ms, 1.0, 400.0);
    const int samples = static_cast<int>(std::min(640.0 * scale, 4096.0));
    const int size = static_cast<int>(160.0 * std::sqrt(std::max(1.0, 640.0 * scale / 4096.0)));
    const std::string args = scene + "--size " + std::to_string(size) + "x" + std::to_string(size) +
                             " --light-samples " + std::to_string(samples) + " -o ";
    if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1) for a pseudo-terminal";
    // script(1) runs the CLI on a pseudo-terminal: stderr is then a terminal.
    const auto on_terminal = [&](const std::string& extra) {
        const std::string inner = cli_binary() + " " + args + sh_quote(path("q.png")) + extra;
        const std::string log = path("tty.txt");
        const std::string cmd = "script -qec " + sh_quote(inner) + " /dev/null >" + sh_quote(log) + " 2>&1 </dev/null";
        EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
        return read_file(log);
    };
    const std::string tty = on_terminal("");
    EXPECT_TRUE(contains(tty, "% ")) << tty;
    EXPECT_TRUE(contains(tty, "s left")) << tty;
    const std::string quiet = on_terminal(" --quiet");
    EXPECT_FALSE(contains(quiet, "s left")) << quiet;
}
