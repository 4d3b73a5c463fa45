// test_hostile.cpp — hostile input: the limits (limits.hpp), input that
// tinyobjloader would read silently wrong or empty, bad MTL values, and the
// crashers the fuzzers (tests/fuzz/) found, kept as regression tests.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "shadelab/error.hpp"
#include "shadelab/limits.hpp"
#include "shadelab/obj_load.hpp"
#include "shadelab/scene.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

namespace shadelab {
namespace {

std::string write_file(const std::string& dir, const std::string& name, const std::string& bytes) {
    const std::string path = dir + "/" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}

Mesh load(const std::string& path, std::vector<std::string>* warnings) { return load_obj(path, {}, warnings); }

// The InputError a call throws (fails the test when none is thrown).
template <class F>
InputError error_of(F&& f) {
    try {
        f();
    } catch (const InputError& e) {
        return e;
    }
    ADD_FAILURE() << "no InputError";
    return InputError("", 0, "");
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// One printable line (error.hpp): no control byte, no line break.
bool one_printable_line(const std::string& s) {
    for (const char c : s)
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
    return !s.empty();
}

// The warnings that contain `part`.
std::vector<std::string> warnings_with(const std::vector<std::string>& w, const std::string& part) {
    std::vector<std::string> out;
    for (const std::string& s : w)
        if (contains(s, part)) out.push_back(s);
    return out;
}

const std::string kTriangle = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

// ---------------------------------------------------------------- limits

RenderSettings sized(int w, int h, int threads = 1) {
    RenderSettings s;
    s.width = w;
    s.height = h;
    s.threads = threads;
    return s;
}

TEST(HostileLimits, EstimateCountsEveryBufferAndGrowsWithEachInput) {
    const uint64_t base = estimate_render_bytes(800, 600, 1000, 2000, 2);
    // At least the visibility buffer (4 x 4 bytes) and the RGB image per pixel.
    EXPECT_GE(base, uint64_t{800} * 600 * 19);
    EXPECT_GT(estimate_render_bytes(801, 600, 1000, 2000, 2), base);
    EXPECT_GT(estimate_render_bytes(800, 601, 1000, 2000, 2), base);
    EXPECT_GT(estimate_render_bytes(800, 600, 1001, 2000, 2), base);
    EXPECT_GT(estimate_render_bytes(800, 600, 1000, 2001, 2), base);
    EXPECT_GT(estimate_render_bytes(800, 600, 1000, 2000, 3), base);
    // Linear in the pixel count: each further 1000 rows add the same bytes.
    const uint64_t h1 = estimate_render_bytes(1000, 1000, 0, 0, 1), h2 = estimate_render_bytes(1000, 2000, 0, 0, 1),
                   h3 = estimate_render_bytes(1000, 3000, 0, 0, 1);
    EXPECT_EQ(h3 - h2, h2 - h1);
    EXPECT_GE(h2 - h1, uint64_t{1000} * 1000 * 19);
}

TEST(HostileLimits, EstimateSaturatesInsteadOfWrapping) {
    constexpr uint64_t big = std::numeric_limits<uint64_t>::max();
    EXPECT_EQ(estimate_render_bytes(big, big, 0, 0, 1), big);
    EXPECT_EQ(estimate_render_bytes(1, 1, big, big, big), big);
    EXPECT_EQ(estimate_render_bytes(uint64_t{1} << 31, uint64_t{1} << 31, 0, 0, 1), big);  // 2^62 pixels x 19 bytes
    EXPECT_GT(estimate_render_bytes(100000, 100000, 0, 0, 1), render_memory_budget);
}

TEST(HostileLimits, LargestImageFitsTheBudgetWithAModestMesh) {
    // The limits agree with each other: the largest image the scene format
    // accepts is renderable with a million-triangle mesh on 64 threads.
    EXPECT_NO_THROW(check_render_limits(sized(max_image_side, max_image_side, 64), 500'000, 1'000'000, "s.scn"));
    EXPECT_NO_THROW(check_render_limits(sized(800, 600, 0), 10'000'000, 20'000'000, "s.scn"));
}

TEST(HostileLimits, OverBudgetRenderIsRefusedWithOneLineNamingTheNumbers) {
    const InputError e = error_of([] {
        check_render_limits(sized(max_image_side, max_image_side), 30'000'000, 60'000'000, "big.scn");
    });
    EXPECT_EQ(e.file, "big.scn");
    EXPECT_TRUE(one_printable_line(e.what()));
    EXPECT_TRUE(contains(e.message, "16384x16384")) << e.message;
    EXPECT_TRUE(contains(e.message, "60000000 triangles")) << e.message;
    EXPECT_TRUE(contains(e.message, "GiB")) << e.message;
    EXPECT_TRUE(contains(e.message, "render_memory_budget")) << e.message;
}

TEST(HostileLimits, ImageSideAndTriangleCountAreCapped) {
    const InputError wide = error_of([] { check_render_limits(sized(100000, 100000), 0, 0, "a.scn"); });
    EXPECT_TRUE(contains(wide.message, "100000x100000")) << wide.message;
    EXPECT_TRUE(contains(wide.message, "max_image_side")) << wide.message;
    EXPECT_TRUE(contains(error_of([] { check_render_limits(sized(0, 10), 0, 0, "a.scn"); }).message,
                         "max_image_side"));
    EXPECT_TRUE(contains(error_of([] { check_render_limits(sized(10, max_image_side + 1), 0, 0, "a.scn"); }).message,
                         "max_image_side"));
    EXPECT_NO_THROW(check_render_limits(sized(64, 64), 3, max_scene_triangles / 1000, "a.scn"));
    const InputError tris =
        error_of([] { check_render_limits(sized(64, 64), 3, max_scene_triangles + 1, "a.scn"); });
    EXPECT_TRUE(contains(tris.message, "max_scene_triangles")) << tris.message;
    EXPECT_TRUE(contains(tris.message, std::to_string(max_scene_triangles + 1))) << tris.message;
}

TEST(HostileLimits, HugeImageIsRefusedBeforeAnyModelIsRead) {
    // The model does not exist: the error must be about the size, so the
    // check ran before load_obj (and before any frame buffer).
    SceneDescription desc;
    desc.source_file = "huge.scn";
    desc.settings = sized(100000, 100000);
    desc.models.push_back({"/nonexistent/model.obj", {}, "huge.scn", 3, {}});
    std::vector<std::string> w;
    const InputError e = error_of([&] { load_scene(desc, &w); });
    EXPECT_EQ(e.file, "huge.scn");
    EXPECT_TRUE(contains(e.message, "max_image_side")) << e.message;
    EXPECT_FALSE(contains(e.message, "model")) << e.message;
}

TEST(HostileLimits, LoadSceneChecksTheMergedMeshAgainstTheBudget) {
    // 16384 x 16384 on many threads with a real mesh still loads (the
    // check counts the mesh it has), and the same scene within limits is
    // what the frame then sizes its buffers for.
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    SceneDescription desc;
    desc.source_file = dir + "/s.scn";
    desc.settings = sized(max_image_side, max_image_side, 8);
    desc.models.push_back({write_file(dir, "t.obj", kTriangle + "f 1 2 3\n"), {}, desc.source_file, 1, {}});
    std::vector<std::string> w;
    const Scene scene = load_scene(desc, &w);
    EXPECT_EQ(scene.mesh.triangles.size(), 1u);
    EXPECT_LE(estimate_render_bytes(max_image_side, max_image_side, 3, 1, 8), render_memory_budget);
}

TEST(HostileLimits, SceneFileRefusesAHundredThousandPixelSide) {
    const InputError e = error_of([] { parse_scene_text("size 100000 100000\n", "big.scn"); });
    EXPECT_EQ(e.line, 1);
    EXPECT_TRUE(contains(e.message, "max_image_side")) << e.message;
}

TEST(HostileLimits, TraceDepthIsBoundedByTheSceneParser) {
    // 2^d rays per pixel in the worst case: the bound is checked where the
    // depth is read, so no render ever sees a deeper one.
    EXPECT_EQ(parse_scene_text("max-depth 16\n", "d.scn").settings.max_depth, max_depth_limit);
    const InputError e = error_of([] { parse_scene_text("max-depth 17\n", "d.scn"); });
    EXPECT_EQ(e.line, 1);
    EXPECT_TRUE(contains(e.message, "0..16")) << e.message;
}

// ---------------------------------------------------------------- OBJ read silently wrong or empty

TEST(HostileObj, Utf16ObjWithOrWithoutBomFailsNamingTheFile) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::string le;  // "v 0 0 0\n" as UTF-16LE
    for (const char c : std::string("v 0 0 0\nf 1 1 1\n")) le += std::string(1, c) + '\0';
    const std::string with_bom = write_file(dir, "bom.obj", "\xFF\xFE" + le);
    const std::string without = write_file(dir, "nobom.obj", le);
    const std::string be = write_file(dir, "be.obj", "\xFE\xFF" + le.substr(1) + '\0');
    std::vector<std::string> w;
    for (const std::string& path : {with_bom, without, be}) {
        const InputError e = error_of([&] { load(path, &w); });
        EXPECT_EQ(e.file, path);
        EXPECT_TRUE(contains(e.message, "UTF-16")) << e.message;
        EXPECT_TRUE(one_printable_line(e.what()));
    }
}

TEST(HostileObj, Utf16MtlWarnsNamingTheMtlAndUsesTheDefault) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::string le;
    for (const char c : std::string("newmtl red\nKd 1 0 0\n")) le += std::string(1, c) + '\0';
    write_file(dir, "m.mtl", "\xFF\xFE" + le);
    std::vector<std::string> w;
    const Mesh m = load(write_file(dir, "a.obj", "mtllib m.mtl\n" + kTriangle + "usemtl red\nf 1 2 3\n"), &w);
    ASSERT_EQ(m.triangles.size(), 1u);
    EXPECT_EQ(m.materials[m.material_of[0]].kd, default_material().kd);
    EXPECT_EQ(warnings_with(w, dir + "/m.mtl").size(), 1u);
    EXPECT_FALSE(warnings_with(w, "UTF-16").empty());
}

TEST(HostileObj, NoFacesFailsClearly) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    for (const std::string& text : {std::string(), kTriangle, "# only a comment\n" + kTriangle + "vn 0 0 1\n"}) {
        const std::string path = write_file(dir, "none.obj", text);
        const InputError e = error_of([&] { load(path, &w); });
        EXPECT_EQ(e.file, path);
        EXPECT_TRUE(contains(e.message, "no faces")) << e.message;
    }
}

TEST(HostileObj, OutOfRangeFaceIndicesNameFileAndLine) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    struct Case {
        std::string face;
        int line;
    };
    for (const Case& c : {Case{"f 1 2 4\n", 4}, Case{"f -4 1 2\n", 4}, Case{"f 1 2 3\nf 1 2 99\n", 5}}) {
        const std::string path = write_file(dir, "oor.obj", kTriangle + c.face);
        const InputError e = error_of([&] { load(path, &w); });
        EXPECT_EQ(e.file, path);
        EXPECT_EQ(e.line, c.line) << c.face;
        EXPECT_TRUE(contains(e.message, "out of range")) << e.message;
    }
}

TEST(HostileObj, LinesAndPointsBesideFacesAreIgnoredWithAWarning) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    const std::string path = write_file(dir, "mixed.obj", kTriangle + "f 1 2 3\nl 1 2\nl 2 3 1\np 1 2\n");
    const Mesh m = load(path, &w);
    EXPECT_EQ(m.triangles.size(), 1u);
    const auto hits = warnings_with(w, "ignored 2 line (l) and 2 point (p)");
    ASSERT_EQ(hits.size(), 1u) << testing::PrintToString(w);
    EXPECT_TRUE(hits[0].starts_with(path + ": "));
    // Faces only: no such warning.
    w.clear();
    load(write_file(dir, "faces.obj", kTriangle + "f 1 2 3\n"), &w);
    EXPECT_TRUE(warnings_with(w, "ignored").empty());
}

TEST(HostileObj, LinesAndPointsOnlyFailSayingNothingIsDrawn) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    for (const std::string body : {"l 1 2 3\n", "p 1 2 3\n", "l 1 2\np 3\n"}) {
        const std::string path = write_file(dir, "lp.obj", kTriangle + body);
        const InputError e = error_of([&] { load(path, &w); });
        EXPECT_TRUE(contains(e.message, "no faces (only lines/points")) << e.message;
    }
}

// ---------------------------------------------------------------- bad MTL values

// Loads one triangle with material `m` defined by `body` in a.mtl.
Material load_material(const std::string& dir, const std::string& body, std::vector<std::string>* w) {
    write_file(dir, "a.mtl", "newmtl m\n" + body);
    const Mesh mesh = load(write_file(dir, "a.obj", "mtllib a.mtl\n" + kTriangle + "usemtl m\nf 1 2 3\n"), w);
    return mesh.materials.at(mesh.material_of.at(0));
}

TEST(HostileMtl, NegativeNiWarnsWithFileAndLineAndUsesOne) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    const Material m = load_material(dir, "Kd 0.5 0.5 0.5\nNi -1.5\n", &w);
    EXPECT_EQ(m.ni, default_material().ni);
    EXPECT_EQ(m.kd, glm::vec3(0.5f));  // the good values stay
    ASSERT_EQ(w.size(), 1u) << testing::PrintToString(w);
    EXPECT_EQ(w[0], dir + "/a.mtl:3: material 'm': Ni value '-1.5' is not positive; using the default");
}

TEST(HostileMtl, NegativeOrNanNsWarnsAndUsesTheDefault) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    for (const std::string v : {"-5", "nan", "-nan", "-inf", "1e999"}) {
        std::vector<std::string> w;
        const Material m = load_material(dir, "Ns " + v + "\n", &w);
        EXPECT_EQ(m.ns, default_material().ns) << v;
        ASSERT_EQ(w.size(), 1u) << v << testing::PrintToString(w);
        EXPECT_TRUE(w[0].starts_with(dir + "/a.mtl:2: material 'm': Ns value '" + v + "'")) << w[0];
    }
}

// The value of one MTL field of a material, as floats.
std::vector<float> field_of(const Material& m, const std::string& word) {
    const auto v3 = [](glm::vec3 c) { return std::vector<float>{c.x, c.y, c.z}; };
    if (word == "Ka") return v3(m.ka);
    if (word == "Kd") return v3(m.kd);
    if (word == "Ks") return v3(m.ks);
    if (word == "Ke") return v3(m.ke);
    if (word == "Tf") return v3(m.tf);
    if (word == "d") return {m.d};
    if (word == "Ni") return {m.ni};
    if (word == "Ns") return {m.ns};
    if (word == "aniso") return {m.aniso};
    return {m.anisor};
}

TEST(HostileMtl, NanInAnyFieldWarnsNamingItAndTakesTheDefault) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::vector<std::string> fields = {"Ka", "Kd", "Ks", "Ke", "Tf", "d", "Ni", "Ns", "aniso", "anisor"};
    std::vector<std::string> w;
    // Fields a record leaves out keep what they get without the bad line.
    const Material without = load_material(dir, "Kd 0.25 0.25 0.25\n", &w);
    ASSERT_TRUE(w.empty());
    for (const std::string& f : fields) {
        const int components = static_cast<int>(field_of(without, f).size());
        for (int k = 0; k < components; ++k) {
            std::string values;
            for (int c = 0; c < components; ++c) values += c == k ? " nan" : " 0.5";
            w.clear();
            const Material m = load_material(dir, "Kd 0.25 0.25 0.25\n" + f + values + "\n", &w);
            const std::string at = f + " component " + std::to_string(k);
            ASSERT_EQ(w.size(), 1u) << at << testing::PrintToString(w);
            EXPECT_TRUE(w[0].starts_with(dir + "/a.mtl:3: material 'm': " + f + " value 'nan' is not finite"))
                << w[0];
            EXPECT_TRUE(w[0].ends_with("; using the default")) << w[0];
            EXPECT_TRUE(one_printable_line(w[0]));
            // The bad field takes the default material's value (never a NaN,
            // never a half-read colour); every other field is untouched.
            for (const std::string& g : fields)
                EXPECT_EQ(field_of(m, g), field_of(g == f ? default_material() : without, g)) << at << ", field " << g;
        }
    }
}

TEST(HostileMtl, GoodValuesOfTheSameFieldsAreKept) {
    // The counterpart of the test above: the defaults there come from the bad value.
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    const Material m = load_material(
        dir, "Ka 0.1 0.1 0.1\nKd 0.25 0.25 0.25\nKs 0.3 0.3 0.3\nKe 0.4 0.4 0.4\nTf 0.6 0.6 0.6\n"
             "d 0.7\nNi 1.5\nNs 64\naniso 0.8\nanisor 0.9\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    EXPECT_EQ(m.ka, glm::vec3(0.1f));
    EXPECT_EQ(m.ks, glm::vec3(0.3f));
    EXPECT_EQ(m.ke, glm::vec3(0.4f));
    EXPECT_EQ(m.tf, glm::vec3(0.6f));
    EXPECT_EQ(m.d, 0.7f);
    EXPECT_EQ(m.ni, 1.5f);
    EXPECT_EQ(m.ns, 64.0f);
    EXPECT_EQ(m.aniso, 0.8f);
    EXPECT_EQ(m.anisor, 0.9f);
}

// ---------------------------------------------------------------- fuzz crashers (tests/fuzz/)

// fuzz_obj, first finding: a control byte inside an MTL value (`Kd 0.45<SUB>Ks`)
// went raw into the warning, so the warning was not one printable line.
TEST(HostileFuzzCrashers, ControlByteInAnMtlValueGivesAPrintableWarning) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    const Material m = load_material(dir, "Kd 0.45\x1aKs 0.1 0.1 0.1\n", &w);
    EXPECT_EQ(m.kd, default_material().kd);
    ASSERT_EQ(w.size(), 1u) << testing::PrintToString(w);
    EXPECT_TRUE(one_printable_line(w[0])) << w[0];
    EXPECT_TRUE(contains(w[0], "'0.45\\x1aKs'")) << w[0];
}

// The same for errors: a control byte in a face corner or vertex coordinate.
TEST(HostileFuzzCrashers, ControlByteInAnObjTokenGivesAPrintableError) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    for (const std::string& text : {kTriangle + "f 1\x01 2 3\n", "v 0 0\x7f 0\n" + kTriangle + "f 1 2 3\n"}) {
        const std::string path = write_file(dir, "c.obj", text);
        const InputError e = error_of([&] { load(path, &w); });
        EXPECT_TRUE(one_printable_line(e.what())) << printable(e.what());
        EXPECT_TRUE(contains(e.message, "\\x")) << e.message;
    }
}

// fuzz_obj, second finding: `aniso` outside [0, 1] (MTL's PBR extension
// defines it on 0..1) reached the material unchecked.
TEST(HostileFuzzCrashers, AnisoOutsideTheUnitIntervalWarnsAndUsesZero) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    for (const std::string v : {"1.5", "-0.25", "1e30"}) {
        std::vector<std::string> w;
        const Material m = load_material(dir, "aniso " + v + "\n", &w);
        EXPECT_EQ(m.aniso, default_material().aniso) << v;
        ASSERT_EQ(w.size(), 1u) << testing::PrintToString(w);
        EXPECT_EQ(w[0], dir + "/a.mtl:2: material 'm': aniso value '" + v + "' is outside [0, 1]; using the default");
    }
    std::vector<std::string> w;
    EXPECT_EQ(load_material(dir, "aniso 1\n", &w).aniso, 1.0f);
    EXPECT_TRUE(w.empty());
}

// fuzz_obj, third finding: a vertex at z = 1e81 above a unit triangle in
// z = 0, fitted. The fit shrinks the triangle to 2e-81 across (its offsets
// around the centre stay exact), its cross product to 4e-162, and
// |n|^2 = 1e-323 is a subnormal with a few bits: its normal came out 4% off
// unit length. Lengths are now taken after an exact power-of-two scaling.
TEST(HostileFuzzCrashers, TinyFaceBesideAHugeOneKeepsUnitNormalsWhenFitted) {
    const TempDir scratch("shadelab_hostile_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    // |cross|^2 lands deep in the subnormals (1e-321 .. 1e-323) for these.
    for (const std::string far : {"5e80", "7e80", "1e81", "1.3e81"}) {
        const std::string path =
            write_file(dir, "far.obj", kTriangle + "v 0 0 " + far + "\nf 1 2 3\nf 1 2 4\n");
        std::vector<std::string> w;
        ModelPlacement fit;
        fit.fit = true;
        const Mesh m = load_obj(path, fit, &w);
        // The sliver 1 2 4 is dropped as degenerate (relative to its 3e82 edge),
        // but its far corner still sets the fit; the small face keeps +z normals.
        ASSERT_EQ(m.triangles.size(), 1u) << far;
        EXPECT_EQ(w.size(), 1u) << testing::PrintToString(w);
        for (const glm::vec3& n : m.normals) {
            ASSERT_TRUE(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z)) << far;
            EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f) << far;
            EXPECT_NEAR(n.z, 1.0f, 1e-6f) << far;
        }
    }
}

}  // namespace
}  // namespace shadelab
