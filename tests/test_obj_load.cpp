// test_obj_load.cpp — OBJ + MTL loading: real models, tinyobjloader's edge
// files, and small generated inputs written to a temp folder.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/obj_load.hpp"
#include "temp_dir.hpp"

namespace shadelab {
namespace {

const std::string kModels = "../shared/models/";

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

Mesh load(const std::string& path, std::vector<std::string>* warnings = nullptr, bool fit = false) {
    ModelPlacement placement;
    placement.fit = fit;
    return load_obj(path, placement, warnings);
}

// The InputError a load throws (fails the test when none is thrown).
InputError load_error(const std::string& path) {
    try {
        std::vector<std::string> w;
        load(path, &w);
    } catch (const InputError& e) {
        return e;
    }
    ADD_FAILURE() << "no InputError for " << path;
    return InputError(path, 0, "");
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

bool any_warning(const std::vector<std::string>& w, const std::string& part) {
    for (const auto& s : w)
        if (contains(s, part)) return true;
    return false;
}

glm::dvec3 raw_normal(const Mesh& m, const glm::uvec3& t) {
    return face_normal_raw(glm::dvec3(m.positions[t.x]), glm::dvec3(m.positions[t.y]), glm::dvec3(m.positions[t.z]));
}

double total_area(const Mesh& m) {
    double a = 0.0;
    for (const auto& t : m.triangles) a += 0.5 * glm::length(raw_normal(m, t));
    return a;
}

// Invariants every loaded mesh keeps: valid indices, finite positions,
// unit finite normals, materials for every triangle, one-line warnings.
void expect_well_formed(const Mesh& m, const std::vector<std::string>& warnings) {
    ASSERT_FALSE(m.triangles.empty());
    ASSERT_EQ(m.normals.size(), m.positions.size());
    ASSERT_TRUE(m.texcoords.empty() || m.texcoords.size() == m.positions.size());
    ASSERT_EQ(m.material_of.size(), m.triangles.size());
    ASSERT_FALSE(m.materials.empty());
    for (const auto& t : m.triangles) ASSERT_LT(std::max({t.x, t.y, t.z}), m.positions.size());
    for (uint32_t mat : m.material_of) ASSERT_LT(mat, m.materials.size());
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const glm::vec3 p = m.positions[i], n = m.normals[i];
        ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z));
        ASSERT_TRUE(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z));
        ASSERT_NEAR(glm::length(n), 1.0f, 1e-5f) << "vertex " << i;
    }
    for (const auto& w : warnings) EXPECT_EQ(w.find('\n'), std::string::npos) << w;
}

void expect_fitted(const Mesh& m) {
    const Bounds b = mesh_bounds(m);
    const glm::dvec3 c = 0.5 * (b.min + b.max);
    EXPECT_NEAR(c.x, 0.0, 1e-6);
    EXPECT_NEAR(c.y, 0.0, 1e-6);
    EXPECT_NEAR(c.z, 0.0, 1e-6);
    double r = 0.0;
    for (const auto& p : m.positions) r = std::max(r, glm::length(glm::dvec3(p)));
    EXPECT_NEAR(r, 1.0, 1e-6);
}

// ---------------------------------------------------------------- shared models

struct Expected {
    std::string file;
    size_t triangles;
    size_t materials;
    bool texcoords;
};

TEST(ObjLoadModels, EveryModelLoadsFittedWithUnitNormals) {
    // Triangle counts after our triangulation: the spider drops 56 faces
    // whose corners coincide; spot_control_mesh's 5-gons give 3 each.
    const std::vector<Expected> models = {
        {"bunny/stanford-bunny.obj", 69451, 1, false},
        {"suzanne/suzanne.obj", 968, 1, false},
        {"spot/spot_quadrangulated.obj", 5856, 1, true},
        {"spot/spot_control_mesh.obj", 372, 1, true},
        {"teapot/teapot.obj", 6320, 1, false},
        {"koala/koala.obj", 99994, 1, false},
        {"cornell-box/CornellBox-Original.obj", 36, 8, false},
        {"spider/spider.obj", 1312, 5, true},
        {"edge/cornell_box.obj", 36, 5, false},
        {"edge/no_material.obj", 36, 1, false},
        {"edge/missing_material_file.obj", 36, 1, false},
        {"edge/cube-vertexcol.obj", 12, 5, false},
        {"edge/issue-161-inconsistent-f.obj", 12, 6, true},
        {"edge/issue-319-002.obj", 13, 1, false},
        {"edge/leading-decimal-dot-issue-201.obj", 1, 1, false},
        {"edge/smoothing-group-two-squares.obj", 3, 1, false},
    };
    for (const auto& e : models) {
        SCOPED_TRACE(e.file);
        std::vector<std::string> warnings;
        const Mesh m = load(kModels + e.file, &warnings, /*fit=*/true);
        EXPECT_EQ(m.triangles.size(), e.triangles);
        EXPECT_EQ(m.materials.size(), e.materials);
        EXPECT_EQ(!m.texcoords.empty(), e.texcoords);
        expect_well_formed(m, warnings);
        expect_fitted(m);
    }
}

TEST(ObjLoadModels, CleanModelsGiveNoWarnings) {
    for (const char* f : {"suzanne/suzanne.obj", "teapot/teapot.obj", "edge/cornell_box.obj", "edge/no_material.obj", "spot/spot_control_mesh.obj"}) {
        std::vector<std::string> warnings;
        load(kModels + f, &warnings);
        EXPECT_TRUE(warnings.empty()) << f << ": " << (warnings.empty() ? "" : warnings[0]);
    }
}

TEST(ObjLoadModels, SuzanneKeepsFileNormals) {
    // Suzanne has one vn per v: the output normals are the file's (unit length).
    const Mesh m = load(kModels + "suzanne/suzanne.obj");
    EXPECT_EQ(m.positions.size(), 507u);
    // Away from the origin as stored (its bbox x is -3.86..-1.13) when not fitted.
    const Bounds b = mesh_bounds(m);
    EXPECT_NEAR(b.min.x, -3.86125, 1e-5);
    EXPECT_NEAR(b.max.z, 4.95545, 1e-5);
}

TEST(ObjLoadModels, CornellBoxMaterials) {
    const Mesh m = load(kModels + "cornell-box/CornellBox-Original.obj");
    ASSERT_EQ(m.materials.size(), 8u);
    const Material* light = nullptr;
    for (const auto& mat : m.materials)
        if (mat.name == "light") light = &mat;
    ASSERT_NE(light, nullptr);
    EXPECT_EQ(light->ke, glm::vec3(17, 12, 4));
    // The light's two triangles use it.
    size_t lit = 0;
    for (uint32_t mat : m.material_of) lit += m.materials[mat].name == "light";
    EXPECT_EQ(lit, 2u);
}

// The McGuire archive's box puts `usemtl shortBox` after the short box's
// faces: they stay red (leftWall), as the file says, and the one warning
// names the line and what happened.
TEST(ObjLoadModels, CornellBoxOriginalSaysItsShortBoxKeepsLeftWall) {
    std::vector<std::string> w;
    const std::string path = kModels + "cornell-box/CornellBox-Original.obj";
    const Mesh m = load(path, &w);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_EQ(w[0], path +
                        ":109: usemtl 'shortBox' labels nothing (no vertex, face, line or point before line 112's usemtl) and no "
                        "face uses 'shortBox': the 7 face(s) after line 61's usemtl keep 'leftWall' (was it meant "
                        "for them?)");
    size_t red = 0;
    for (uint32_t mat : m.material_of) red += m.materials[mat].name == "leftWall";
    EXPECT_EQ(red, 14u);  // the left wall's 2 triangles and the short box's 12
}

TEST(ObjLoadModels, SpiderDropsCoincidentFacesAndZeroNormals) {
    std::vector<std::string> w;
    const Mesh m = load(kModels + "spider/spider.obj", &w);
    EXPECT_TRUE(any_warning(w, "dropped 56 degenerate face(s)"));
    EXPECT_TRUE(any_warning(w, "zero length"));  // its `vn 0 0 0`
    expect_well_formed(m, w);
}

// ---------------------------------------------------------------- edge files

TEST(ObjLoadEdge, MissingMaterialFileWarnsAndUsesDefault) {
    std::vector<std::string> w;
    const std::string path = kModels + "edge/missing_material_file.obj";
    const Mesh m = load(path, &w);
    ASSERT_EQ(m.materials.size(), 1u);
    EXPECT_EQ(m.materials[0].name, "default");
    EXPECT_EQ(m.materials[0].kd, default_material().kd);
    for (uint32_t mat : m.material_of) EXPECT_EQ(mat, 0u);
    EXPECT_EQ(w.size(), 5u);  // white, light, blue, green, red: each once
    EXPECT_TRUE(any_warning(w, path + ": unknown material 'white'"));
}

// Which `usemtl` lines get the "labels nothing" warning: one that no vertex
// or face follows, whose material no face uses; not one a later face
// re-selects, nor one followed by vertices only (a commented-out face).
TEST(ObjLoadEdge, UsemtlThatLabelsNothingIsNamed) {
    TempDir dir("shadelab_obj_");
    write_file(dir.path(), "m.mtl", "newmtl a\nKd 1 0 0\nnewmtl b\nKd 0 1 0\nnewmtl c\nKd 0 0 1\n");
    const std::string quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3 -2 -1\n";
    const auto warnings_of = [&](const std::string& name, const std::string& text) {
        std::vector<std::string> w;
        load(write_file(dir.path(), name, "mtllib m.mtl\n" + text), &w);
        return w;
    };
    // After the faces it was meant for, then the file ends.
    std::vector<std::string> w = warnings_of("late.obj", "usemtl a\n" + quad + quad + "usemtl b\n");
    ASSERT_EQ(w.size(), 1u);
    EXPECT_TRUE(contains(w[0], "late.obj:11: usemtl 'b' labels nothing (no vertex, face, line or point before the end of the "
                               "file) and no face uses 'b': the 2 face(s) after line 2's usemtl keep 'a'"))
        << w[0];
    // Before any other usemtl: the faces above keep the default material.
    w = warnings_of("first.obj", quad + "usemtl b\nusemtl a\n" + quad);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_TRUE(contains(w[0], "first.obj:6: usemtl 'b' labels nothing (no vertex, face, line or point before line 7's usemtl)"))
        << w[0];
    EXPECT_TRUE(contains(w[0], "the faces above it keep the default material")) << w[0];
    // Re-selected later, followed by vertices only, or doubled: no warning.
    EXPECT_TRUE(warnings_of("again.obj", "usemtl b\nusemtl a\n" + quad + "usemtl b\n" + quad).empty());
    EXPECT_TRUE(warnings_of("commented.obj", "usemtl a\n" + quad + "usemtl b\nv 2 2 2\n#f -1 -2 -3\nusemtl c\n" + quad).empty());
    EXPECT_TRUE(warnings_of("double.obj", "usemtl a\nusemtl a\n" + quad).empty());
    // Followed by lines only (labelled, never drawn), or unknown (warned about as unknown instead).
    EXPECT_FALSE(any_warning(warnings_of("lines.obj", "usemtl a\n" + quad + "usemtl b\nl 1 2\n"), "labels nothing"));
    w = warnings_of("unknown.obj", "usemtl a\n" + quad + "usemtl nowhere\n");
    ASSERT_EQ(w.size(), 1u);
    EXPECT_TRUE(contains(w[0], "unknown material 'nowhere'")) << w[0];
    // Many of them: at most 64 warnings, each one line.
    std::string many = quad;
    for (int k = 0; k < 1000; ++k) many += "usemtl c\nusemtl b\n";
    w = warnings_of("many.obj", many + "usemtl a\n" + quad);
    EXPECT_EQ(w.size(), 64u);
    for (const std::string& s : w) EXPECT_EQ(s.find('\n'), std::string::npos);
}

TEST(ObjLoadEdge, NanVertexIsAnErrorNamingFileAndLine) {
    const std::string path = kModels + "edge/test-nan.obj";
    const InputError e = load_error(path);
    EXPECT_EQ(e.file, path);
    EXPECT_EQ(e.line, 12);
    EXPECT_TRUE(contains(e.what(), path + ":12:"));
    EXPECT_TRUE(contains(e.message, "nan"));
}

TEST(ObjLoadEdge, ZeroFaceIndexIsAnError) {
    const InputError e = load_error(kModels + "edge/issue-140-zero-face-idx.obj");
    EXPECT_EQ(e.line, 16);
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    EXPECT_TRUE(contains(e.message, "zero value for face index"));
}

TEST(ObjLoadEdge, RelativeIndexIntoNothingIsAnError) {
    const InputError e = load_error(kModels + "edge/invalid-relative-vertex-index.obj");
    EXPECT_EQ(e.line, 1);
    EXPECT_TRUE(contains(e.message, "out of range"));
}

TEST(ObjLoadEdge, LinesAndPointsOnlyAreErrors) {
    for (const char* f : {"edge/line-prim.obj", "edge/points-prim.obj"}) {
        const InputError e = load_error(kModels + f);
        EXPECT_TRUE(contains(e.message, "no faces")) << f;
    }
}

TEST(ObjLoadEdge, SmoothingGroupTwoSquaresComputesSmoothNormals) {
    std::vector<std::string> w;
    const Mesh m = load(kModels + "edge/smoothing-group-two-squares.obj", &w);
    ASSERT_EQ(m.triangles.size(), 3u);
    EXPECT_TRUE(any_warning(w, "vn indices"));
    // `s 1`: one vertex per position, the shared edge x=2 leans between the
    // square's +Z and the triangle's normal (1/|..|)(6.51, 0, 4).
    EXPECT_EQ(m.positions.size(), 5u);
    const glm::dvec3 tri_n = glm::normalize(glm::dvec3(6.510596, 0, 4));
    for (size_t i = 0; i < m.positions.size(); ++i) {
        if (m.positions[i].x != 2.0f) continue;
        const glm::dvec3 n(m.normals[i]);
        EXPECT_NEAR(n.y, 0.0, 1e-6);
        EXPECT_LT(n.z, 1.0 - 1e-3);
        EXPECT_LT(glm::dot(n, tri_n), 1.0 - 1e-3);
        EXPECT_GT(n.x, 0.0);
        EXPECT_GT(n.z, 0.0);
    }
    expect_well_formed(m, w);
}

TEST(ObjLoadEdge, LeadingDecimalDotValues) {
    const Mesh m = load(kModels + "edge/leading-decimal-dot-issue-201.obj");
    ASSERT_EQ(m.positions.size(), 3u);
    EXPECT_EQ(m.positions[0], glm::vec3(0.08f, -70.0f, -5.532511f));
    EXPECT_EQ(m.positions[1], glm::vec3(0.575869f, -0.666304f, 5.896140f));
    EXPECT_EQ(m.positions[2], glm::vec3(0.940448f, 1.0f, -1.971128f));
    ASSERT_EQ(m.materials.size(), 1u);
    EXPECT_EQ(m.materials[0].kd, glm::vec3(0.0f));
    EXPECT_EQ(m.materials[0].tf, glm::vec3(0.1f, 0.2f, 0.3f));  // given as `Kt`
}

// Reads v lines and f lines (plain indices) of a small OBJ for an independent area check.
double newell_area_of_faces(const std::string& path) {
    std::ifstream in(path);
    std::vector<glm::dvec3> v;
    double area = 0.0;
    for (std::string line; std::getline(in, line);) {
        std::istringstream ss(line);
        std::string kw;
        ss >> kw;
        if (kw == "v") {
            glm::dvec3 p;
            ss >> p.x >> p.y >> p.z;
            v.push_back(p);
        } else if (kw == "f") {
            std::vector<glm::dvec3> c;
            for (int i; ss >> i;) c.push_back(v[static_cast<size_t>(i - 1)]);
            // Newell: vector area = 1/2 sum p_i x p_{i+1} (relative to c[0] for precision).
            glm::dvec3 s(0.0);
            for (size_t k = 0; k < c.size(); ++k) s += glm::cross(c[k] - c[0], c[(k + 1) % c.size()] - c[0]);
            area += 0.5 * glm::length(s);
        }
    }
    return area;
}

TEST(ObjLoadEdge, Issue319NGonsKeepTheirArea) {
    const std::string path = kModels + "edge/issue-319-002.obj";
    const Mesh m = load(path);
    // 7-gon: 5, 8-gon: 6, 5-gon with a repeated corner: 2.
    EXPECT_EQ(m.triangles.size(), 13u);
    const double want = newell_area_of_faces(path);
    EXPECT_GT(want, 1.0);
    // float positions near 8200: relative precision about 1e-7 per coordinate.
    EXPECT_NEAR(total_area(m), want, 1e-4 * want);
}

// ---------------------------------------------------------------- generated inputs

TEST(ObjLoadErrors, MissingAndUnreadableFiles) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    EXPECT_TRUE(contains(load_error(dir + "/none.obj").message, "cannot open"));
    EXPECT_TRUE(contains(load_error(dir).message, "directory"));
}

TEST(ObjLoadErrors, Utf16IsRejectedUpFront) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    std::string utf16 = "\xFF\xFE";
    for (char c : text) utf16 += std::string{c, '\0'};
    EXPECT_TRUE(contains(load_error(write_file(dir, "bom.obj", utf16)).message, "UTF-16"));
    // Without the byte-order mark: the NUL bytes give it away.
    const InputError e = load_error(write_file(dir, "nobom.obj", utf16.substr(2)));
    EXPECT_TRUE(contains(e.message, "NUL"));
    EXPECT_EQ(e.line, 1);
}

TEST(ObjLoadErrors, BadVertexLines) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string tail = "v 1 0 0\nv 0 1 0\nf 1 2 3\n";
    InputError e = load_error(write_file(dir, "inf.obj", "# x\nv 1e999 0 0\n" + tail));
    EXPECT_EQ(e.line, 2);
    EXPECT_TRUE(contains(e.message, "not finite"));
    e = load_error(write_file(dir, "inf2.obj", "v 0 -inf 0\n" + tail));
    EXPECT_EQ(e.line, 1);
    e = load_error(write_file(dir, "garbage.obj", "v 0 zero 0\n" + tail));
    EXPECT_TRUE(contains(e.message, "not a number"));
    e = load_error(write_file(dir, "short.obj", "v 0 0\n" + tail));
    EXPECT_TRUE(contains(e.message, "3 coordinates"));
    // 1e309 written out in digits: past the scan's quick check of plain numbers, not finite.
    e = load_error(write_file(dir, "long.obj", "v 1" + std::string(309, '0') + " 0 0\n" + tail));
    EXPECT_TRUE(contains(e.message, "not finite"));
    e = load_error(write_file(dir, "dots.obj", "v 1..5 0 0\n" + tail));
    EXPECT_TRUE(contains(e.message, "not a number"));
    // Numbers in the other forms load: "1.", ".5", "+.5", exponents, and 1e299
    // in digits (on a vertex no face uses: it would not fit a float).
    std::vector<std::string> w;
    const Mesh m = load(write_file(dir, "forms.obj", "v 1. .5 +.5\nv -0.000 +2 1e-5\nv 3 4 5\nv 1" +
                                                         std::string(299, '0') + " -7 3\nf 1 2 3\n"), &w);
    EXPECT_EQ(m.triangles.size(), 1u);
}

TEST(ObjLoadErrors, FaceIndexOutOfRange) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    InputError e = load_error(write_file(dir, "big.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n"));
    EXPECT_EQ(e.line, 5);
    EXPECT_TRUE(contains(e.message, "out of range"));
    e = load_error(write_file(dir, "neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"));
    EXPECT_EQ(e.line, 4);
}

TEST(ObjLoadErrors, NonRegularFilesAreRejectedBeforeReading) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    // A device reads as something (/dev/null: empty, /dev/zero: endless), so
    // only the file's kind can tell: followed through a symlink too.
    std::filesystem::create_symlink("/dev/null", dir + "/null.obj");
    InputError e = load_error(dir + "/null.obj");
    ASSERT_TRUE(contains(e.message, "not a regular file")) << e.what();
    EXPECT_EQ(e.file, dir + "/null.obj");
    EXPECT_EQ(e.line, 0);
    EXPECT_TRUE(contains(load_error("/dev/null").message, "not a regular file"));
    std::filesystem::create_symlink("/dev/zero", dir + "/zero.obj");
    EXPECT_TRUE(contains(load_error(dir + "/zero.obj").message, "not a regular file"));
    // A FIFO would block the open forever.
    ASSERT_EQ(mkfifo((dir + "/fifo.obj").c_str(), 0600), 0);
    EXPECT_TRUE(contains(load_error(dir + "/fifo.obj").message, "not a regular file"));
    // As an MTL file: the usual warning, and the default material.
    ASSERT_EQ(mkfifo((dir + "/fifo.mtl").c_str(), 0600), 0);
    std::filesystem::create_symlink("/dev/zero", dir + "/zero.mtl");
    for (const char* mtl : {"fifo.mtl", "zero.mtl"}) {
        const std::string obj = write_file(dir, "m.obj", "mtllib " + std::string(mtl) + "\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        std::vector<std::string> w;
        const Mesh m = load(obj, &w);
        EXPECT_TRUE(any_warning(w, "MTL file '" + dir + "/" + mtl + "' not found or unreadable")) << mtl;
        EXPECT_EQ(m.materials.at(0).name, "default");
    }
    // A symlink to a regular file is fine.
    write_file(dir, "real.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::filesystem::create_symlink(dir + "/real.obj", dir + "/link.obj");
    EXPECT_EQ(load(dir + "/link.obj").triangles.size(), 1u);
}

TEST(ObjLoadErrors, FaceCornersMustBeWholeIndices) {
    // tinyobjloader reads indices with atoi: `4294967299` wraps to 3 and
    // `1x`, `2junk`, `3.7e5` read as 1, 2, 3. Each must be an error naming the token.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nvt 0 0\nvn 0 0 1\n";
    const struct {
        const char* face;
        const char* token;
        const char* why;
    } bad[] = {
        {"f 1 2 4294967299", "'4294967299'", "out of range"},
        {"f 1 2 -4294967295", "'-4294967295'", "out of range"},
        {"f 1 2 2147483648", "'2147483648'", "out of range"},
        {"f 1x 2junk 3.7e5", "'1x'", "not a whole number"},
        {"f 1 2 3.7e5", "'3.7e5'", "not a whole number"},
        {"f 1 2 3.0", "'3.0'", "not a whole number"},
        {"f 1 2 3 # note", "'#'", "not a whole number"},
        {"f 1/1 2/1 3/x", "'3/x'", "not a whole number"},
        {"f 1//1 2//1 3//1x", "'3//1x'", "not a whole number"},
        {"f 1/1/1 2/1/1 3/1/1/1", "'3/1/1/1'", "expected v, v/vt, v//vn or v/vt/vn"},
        {"f 1 2 3/", "'3/'", "expected v"},
        {"f 1 2 3//", "'3//'", "expected v"},
        {"f 1 2 /3", "'/3'", "expected v"},
        {"f 1 2 -", "'-'", "not a whole number"},
        {"f 1 2 +-3", "'+-3'", "not a whole number"},
        {"f 1 2 -0", "'-0'", "zero value for face index"},
        // Past the scan's quick check of plain corners (nonzero, up to 9 digits): the full one.
        {"f 1 2 000", "'000'", "zero value for face index"},
        {"f 1 2 12/", "'12/'", "expected v"},
        {"f 1 2 12/13/", "'12/13/'", "expected v"},
        {"f 1 2 1/-/3", "'1/-/3'", "not a whole number"},
        {"f 1 2 21474836470", "'21474836470'", "out of range"},
    };
    for (const auto& b : bad) {
        const std::string path = write_file(dir, "bad.obj", head + "# faces\n" + b.face + "\n");
        const InputError e = load_error(path);
        EXPECT_EQ(e.line, 8) << b.face;
        EXPECT_TRUE(contains(e.message, std::string("face corner ") + b.token)) << b.face << " -> " << e.what();
        EXPECT_TRUE(contains(e.message, b.why)) << b.face << " -> " << e.what();
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
    // Even on a face too short to draw.
    EXPECT_TRUE(contains(load_error(write_file(dir, "short.obj", head + "f 1 2 3\nf 1 2x\n")).message, "'2x'"));
    // Every valid form, relative indices and a leading '+', and lines and points (left to tinyobjloader) load.
    const std::string ok = write_file(dir, "ok.obj",
                                      head + "f 1 2 3\nf 1/1 2/1 3/1\nf 1//1 2//1 3//1\nf 1/1/1 2/1/1 3/1/1\n"
                                             "f -4 -3 -2\nf +1 +2 +4\nf 01 002 0000000004\nf 1/01/1 2//001 3/1\n"
                                             "l 1 2junk\np 3x\n");
    std::vector<std::string> w;
    EXPECT_EQ(load(ok, &w).triangles.size(), 8u);
}

TEST(ObjLoadErrors, PolygonBeyondTinyobjloadersLimit) {
    // tinyobjloader counts face corners in an unsigned char: a 300-gon cannot be represented.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::string text, face = "f";
    for (int i = 0; i < 300; ++i) {
        const double a = 2.0 * std::numbers::pi * i / 300.0;
        text += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
        face += " " + std::to_string(i + 1);
    }
    EXPECT_TRUE(contains(load_error(write_file(dir, "big.obj", text + face + "\n")).message, "255"));
}

TEST(ObjLoadErrors, AllFacesDegenerateOrNone) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    EXPECT_TRUE(contains(load_error(write_file(dir, "empty.obj", "")).message, "no faces"));
    EXPECT_TRUE(contains(load_error(write_file(dir, "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")).message,
                         "degenerate"));
}

TEST(ObjLoad, DegenerateFacesDroppedWithOneWarning) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string path = write_file(dir, "d.obj",
                                        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\n"
                                        "f 1 2 3\n"
                                        "f 1 1 2\n"      // two distinct corners
                                        "f 1 2 4\n"      // collinear: zero area
                                        "f 3 3 3 3\n"    // one corner
                                        "f 1 2\n");      // too short (tinyobjloader drops it)
    std::vector<std::string> w;
    const Mesh m = load(path, &w);
    EXPECT_EQ(m.triangles.size(), 1u);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_TRUE(contains(w[0], path + ": dropped 4 degenerate face(s)")) << w[0];
    expect_well_formed(m, w);
}

TEST(ObjLoad, ConcaveStarThroughTheLoader) {
    // A 66-corner star (33 spikes): 64 triangles whose areas add up to the shoelace area.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::string text, face = "f";
    std::vector<glm::dvec2> pts;
    for (int i = 0; i < 66; ++i) {
        const double a = std::numbers::pi * i / 33.0, r = i % 2 == 0 ? 2.0 : 0.5;
        pts.push_back({r * std::cos(a), r * std::sin(a)});
        char buf[96];
        std::snprintf(buf, sizeof buf, "v %.17g %.17g 0\n", pts.back().x, pts.back().y);
        text += buf;
        face += " " + std::to_string(i + 1);
    }
    double shoelace = 0.0;  // shoelace formula: A = 1/2 sum (x_i y_{i+1} - x_{i+1} y_i)
    for (size_t i = 0; i < pts.size(); ++i) {
        const auto& p = pts[i];
        const auto& q = pts[(i + 1) % pts.size()];
        shoelace += 0.5 * (p.x * q.y - q.x * p.y);
    }
    const Mesh m = load(write_file(dir, "star.obj", text + face + "\n"));
    ASSERT_EQ(m.triangles.size(), 64u);
    double area = 0.0;
    for (const auto& t : m.triangles) {
        const glm::dvec3 n = raw_normal(m, t);
        EXPECT_GT(n.z, 0.0);  // all wound like the polygon
        area += 0.5 * n.z;
    }
    EXPECT_NEAR(area, shoelace, 1e-5);
    for (const auto& n : m.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
}

TEST(ObjLoad, TwistedQuadKeepsBothTriangles) {
    // A non-planar quad whose projection on its Newell plane crosses itself
    // (from spot_control_mesh): both halves stay, so the surface has no hole.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const Mesh m = load(write_file(dir, "tw.obj",
                                   "v 0.210205 0.758202 -0.246046\nv 0.169506 0.796441 -0.370178\n"
                                   "v 0.17047 0.793819 -0.366116\nv 0.211178 0.765424 -0.239481\nf 1 2 3 4\n"));
    ASSERT_EQ(m.triangles.size(), 2u);
    for (const auto& t : m.triangles) EXPECT_GT(glm::length(raw_normal(m, t)), 1e-8);
}

TEST(ObjLoad, FaceNormalFollowsRightHandRule) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const Mesh ccw = load(write_file(dir, "ccw.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
    for (const auto& n : ccw.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
    const Mesh cw = load(write_file(dir, "cw.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 3 2\n"));
    for (const auto& n : cw.normals) EXPECT_EQ(n, glm::vec3(0, 0, -1));
    EXPECT_EQ(cw.triangles[0], glm::uvec3(0, 1, 2));
    EXPECT_EQ(cw.positions[1], glm::vec3(0, 1, 0));
}

TEST(ObjLoad, AreaWeightedVertexNormal) {
    // Vertex 1 is shared by a big triangle in z=0 (area 50, +Z) and a small
    // one in x=0 (area 0.5, +X): its normal is (1, 0, 100)/|.|.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const Mesh m = load(write_file(dir, "aw.obj", "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 4 5\n"));
    const glm::dvec3 want = glm::normalize(glm::dvec3(1, 0, 100));
    bool found = false;
    for (size_t i = 0; i < m.positions.size(); ++i)
        if (m.positions[i] == glm::vec3(0.0f)) {
            found = true;
            EXPECT_NEAR(m.normals[i].x, want.x, 1e-6);
            EXPECT_NEAR(m.normals[i].y, want.y, 1e-6);
            EXPECT_NEAR(m.normals[i].z, want.z, 1e-6);
        }
    EXPECT_TRUE(found);
    EXPECT_EQ(m.positions.size(), 5u);  // no `s`: one smooth group, shared vertices
}

TEST(ObjLoad, CancellingNormalsTakeTheFaceNormal) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    std::vector<std::string> w;
    const Mesh m = load(write_file(dir, "c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\ns 1\nf 1 2 3\nf 1 3 2\n"), &w);
    ASSERT_EQ(m.triangles.size(), 2u);
    for (const auto& n : m.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
    expect_well_formed(m, w);
}

// Two triangles folded 90 degrees along the y axis (normals +Z and +X) in the given groups.
Mesh fold(const std::string& dir, const std::string& g1, const std::string& g2) {
    return load(write_file(dir, "fold.obj",
                           "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n" + g1 + "\nf 1 2 3\n" + g2 + "\nf 1 3 4\n"));
}

TEST(ObjLoad, SmoothingGroups) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    // Same group: the edge vertices share the normalised sum (1, 0, 1)/sqrt 2.
    const Mesh smooth = fold(dir, "s 1", "s 1");
    EXPECT_EQ(smooth.positions.size(), 4u);
    const glm::vec3 diag = glm::normalize(glm::vec3(1, 0, 1));
    int shared = 0;
    for (size_t i = 0; i < smooth.positions.size(); ++i)
        if (smooth.positions[i].x == 0 && smooth.positions[i].z == 0) {
            ++shared;
            EXPECT_NEAR(glm::length(smooth.normals[i] - diag), 0.0f, 1e-6f);
        }
    EXPECT_EQ(shared, 2);
    // Different groups: a hard edge, each side has its own vertices and face normal.
    for (const auto& [g1, g2] : {std::pair<std::string, std::string>{"s 1", "s 2"}, {"s off", "s off"}, {"s 0", "s 1"}}) {
        const Mesh hard = fold(dir, g1, g2);
        EXPECT_EQ(hard.positions.size(), 6u) << g1 << " / " << g2;
        for (const auto& t : hard.triangles) {
            const glm::vec3 face = glm::vec3(glm::normalize(raw_normal(hard, t)));
            for (uint32_t v : {t.x, t.y, t.z}) EXPECT_EQ(hard.normals[v], face);
        }
    }
}

TEST(ObjLoad, SOffQuadsGetTheirOwnVertices) {
    // A cube of 6 quads with `s off`: 24 vertices, face normals on the axes.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const Mesh m = load(write_file(dir, "cube.obj",
                                   "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
                                   "s off\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n"));
    ASSERT_EQ(m.triangles.size(), 12u);
    EXPECT_EQ(m.positions.size(), 24u);
    for (size_t i = 0; i < m.positions.size(); ++i) {
        // Outward: the normal is the axis on which the corner is extreme.
        const glm::vec3 n = m.normals[i];
        EXPECT_FLOAT_EQ(std::abs(n.x) + std::abs(n.y) + std::abs(n.z), 1.0f);
        EXPECT_GT(glm::dot(n, m.positions[i]), 0.0f);
    }
}

// Flat and smooth faces in one mesh big enough for the normals' two
// workers (more than 16384 slots): a height field whose rows of quads
// alternate `s off` (each corner its own normal: the face's, its diagonal
// corners shared by the quad's two triangles) and `s 1` (area-weighted
// across the rows). Loaded twice: the same bits both times.
TEST(ObjLoad, FlatAndSmoothRowsInOneLargeMesh) {
    const TempDir scratch("shadelab_obj_");
    const int n = 120;  // n x n quads
    std::string text;
    char line[96];
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            std::snprintf(line, sizeof line, "v %d %d %.6f\n", i, j, std::sin(0.3 * i) * std::cos(0.2 * j));
            text += line;
        }
    for (int j = 0; j < n; ++j) {
        text += j % 2 == 0 ? "s off\n" : "s 1\n";
        for (int i = 0; i < n; ++i) {
            const int a = j * (n + 1) + i + 1;
            std::snprintf(line, sizeof line, "f %d %d %d %d\n", a, a + 1, a + n + 2, a + n + 1);
            text += line;
        }
    }
    const std::string path = write_file(scratch.path(), "field.obj", text);
    const Mesh m = load(path);
    ASSERT_EQ(m.triangles.size(), size_t(2 * n * n));
    std::vector<int> uses(m.positions.size(), 0);
    for (const glm::uvec3& t : m.triangles)
        for (uint32_t v : {t.x, t.y, t.z}) ++uses[v];
    for (size_t f = 0; f < m.triangles.size(); ++f) {
        const glm::uvec3 t = m.triangles[f];
        const glm::vec3 face = glm::vec3(glm::normalize(raw_normal(m, t)));
        const bool flat = (f / (2 * n)) % 2 == 0;  // the face's row
        for (uint32_t v : {t.x, t.y, t.z}) {
            ASSERT_NEAR(glm::length(m.normals[v]), 1.0f, 1e-5f);
            if (flat) {  // a corner of this triangle alone is its normal; the diagonal's, both triangles'
                ASSERT_LE(uses[v], 2) << f;
                if (uses[v] == 1) {
                    ASSERT_NEAR(glm::length(m.normals[v] - face), 0.0f, 1e-5f) << f;
                }
                ASSERT_GT(glm::dot(m.normals[v], face), 0.99f) << f;
            } else {
                ASSERT_GT(glm::dot(m.normals[v], face), 0.5f) << f;  // smoothed, yet close to its faces
            }
        }
    }
    const Mesh again = load(path);
    EXPECT_EQ(std::memcmp(m.normals.data(), again.normals.data(), m.normals.size() * sizeof(glm::vec3)), 0);
    EXPECT_EQ(m.positions.size(), again.positions.size());
}

TEST(ObjLoad, FileNormalsAndFallbacks) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string v = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
    // File normals are kept (normalised).
    std::vector<std::string> w;
    Mesh m = load(write_file(dir, "n.obj", v + "vn 0 0 2\nvn 0 1 1\nf 1//1 2//2 3//1\n"), &w);
    EXPECT_TRUE(w.empty());
    ASSERT_EQ(m.positions.size(), 3u);
    EXPECT_EQ(m.normals[0], glm::vec3(0, 0, 1));
    EXPECT_NEAR(glm::length(m.normals[1] - glm::normalize(glm::vec3(0, 1, 1))), 0.0f, 1e-6f);
    // A zero-length vn: that corner gets the computed normal.
    w.clear();
    m = load(write_file(dir, "z.obj", v + "vn 0 1 0\nvn 0 0 0\nf 1//1 2//2 3//1\n"), &w);
    EXPECT_TRUE(any_warning(w, "zero length"));
    EXPECT_EQ(m.normals[0], glm::vec3(0, 1, 0));
    EXPECT_EQ(m.normals[1], glm::vec3(0, 0, 1));
    // A face without vn in a file that has normals: computed, with a warning.
    w.clear();
    m = load(write_file(dir, "mix.obj", v + "v 1 1 0\nvn 1 0 0\nf 1//1 2//1 3//1\nf 2 4 3\n"), &w);
    EXPECT_TRUE(any_warning(w, "1 face(s) have missing or out-of-range vn"));
    expect_well_formed(m, w);
    for (size_t i = 0; i < m.positions.size(); ++i)
        if (m.positions[i] == glm::vec3(1, 1, 0)) {
            EXPECT_EQ(m.normals[i], glm::vec3(0, 0, 1));
        }
    // NaN in a vn reads as zero length: computed normal, never NaN.
    w.clear();
    m = load(write_file(dir, "nan.obj", v + "vn nan nan nan\nf 1//1 2//1 3//1\n"), &w);
    expect_well_formed(m, w);
    EXPECT_EQ(m.normals[0], glm::vec3(0, 0, 1));
}

TEST(ObjLoad, TexcoordsAndDeduplication) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    // A quad with shared corners: 4 vertices; texcoords per vertex.
    const Mesh m = load(write_file(dir, "t.obj",
                                   "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                   "f 1/1 2/2 3/3 4/4\n"));
    ASSERT_EQ(m.positions.size(), 4u);
    ASSERT_EQ(m.texcoords.size(), 4u);
    for (size_t i = 0; i < 4; ++i) EXPECT_EQ(m.texcoords[i], glm::vec2(m.positions[i]));
    // The same position with two texcoords (a UV seam) gives two vertices
    // but one smooth normal.
    const Mesh seam = load(write_file(dir, "s.obj",
                                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nvt 0.5 0.5\n"
                                      "f 1/1 2/2 3/3\nf 1/4 3/3 4/2\n"));
    EXPECT_EQ(seam.positions.size(), 5u);
    std::vector<glm::vec3> at_origin;
    for (size_t i = 0; i < seam.positions.size(); ++i)
        if (seam.positions[i] == glm::vec3(0.0f)) at_origin.push_back(seam.normals[i]);
    ASSERT_EQ(at_origin.size(), 2u);
    EXPECT_EQ(at_origin[0], at_origin[1]);
    // No vt in the file: no texcoords.
    EXPECT_TRUE(load(write_file(dir, "no.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).texcoords.empty());
}

TEST(ObjLoad, FarOffModelFitsLikeTheModelAtTheOrigin) {
    // An irregular closed mesh (a squashed sphere), written once at the
    // origin and once offset by 1e6: fitted, both give the same positions.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const Mesh s = make_uv_sphere(24, 12);
    auto write = [&](const std::string& name, glm::dvec3 off) {
        std::string text;
        char buf[128];
        for (const auto& p : s.positions) {
            std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", 3.0 * p.x + 0.25 * p.y * p.y + off.x,
                          0.5 * p.y + off.y, 2.0 * p.z + off.z);
            text += buf;
        }
        for (const auto& t : s.triangles)
            text += "f " + std::to_string(t.x + 1) + " " + std::to_string(t.y + 1) + " " + std::to_string(t.z + 1) + "\n";
        return write_file(dir, name, text);
    };
    const Mesh a = load(write("origin.obj", {0, 0, 0}), nullptr, true);
    const Mesh b = load(write("far.obj", {1e6, -1e6, 1e6}), nullptr, true);
    ASSERT_EQ(a.positions.size(), b.positions.size());
    for (size_t i = 0; i < a.positions.size(); ++i) {
        EXPECT_NEAR(a.positions[i].x, b.positions[i].x, 1e-6);
        EXPECT_NEAR(a.positions[i].y, b.positions[i].y, 1e-6);
        EXPECT_NEAR(a.positions[i].z, b.positions[i].z, 1e-6);
        EXPECT_NEAR(glm::length(a.normals[i] - b.normals[i]), 0.0f, 1e-5f);
    }
    expect_fitted(b);
}

TEST(ObjLoad, ExtremeScalesFitLikeScaleOne) {
    // A triangle and a concave pentagon at scale 1e-300 .. 1e300: squared
    // lengths there under/overflow, yet the faces are real and the fit must
    // give the positions of the same model at scale 1.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const glm::dvec3 corners[] = {{0.3, 0.1, 0.2}, {1.7, 0.4, -0.5}, {0.2, 1.9, 0.8},  // triangle
                                  {2, 0, 0},       {4, 0, 0},        {4, 2, 0},
                                  {3, 0.5, 0},     {2, 2, 0}};  // dart: reflex corner at (3, 0.5)
    auto write = [&](double scale) {
        std::string text;
        char buf[160];
        for (const auto& p : corners) {
            std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", scale * p.x, scale * p.y, scale * p.z);
            text += buf;
        }
        text += "f 1 2 3\nf 4 5 6 7 8\n";
        std::snprintf(buf, sizeof buf, "s%g.obj", scale);
        return write_file(dir, buf, text);
    };
    const Mesh ref = load(write(1.0), nullptr, true);
    ASSERT_EQ(ref.triangles.size(), 4u);
    for (double scale : {1e-300, 1e-160, 1e-90, 1e160, 1e300, 1e-307}) {
        std::vector<std::string> w;
        const Mesh m = load(write(scale), &w, true);
        EXPECT_TRUE(w.empty()) << scale << ": " << w.front();
        ASSERT_EQ(m.positions.size(), ref.positions.size()) << scale;
        EXPECT_EQ(m.triangles, ref.triangles) << scale;
        for (size_t i = 0; i < m.positions.size(); ++i) {
            EXPECT_NEAR(m.positions[i].x, ref.positions[i].x, 1e-6) << scale;
            EXPECT_NEAR(m.positions[i].y, ref.positions[i].y, 1e-6) << scale;
            EXPECT_NEAR(m.positions[i].z, ref.positions[i].z, 1e-6) << scale;
            EXPECT_NEAR(glm::length(m.normals[i] - ref.normals[i]), 0.0f, 1e-5f) << scale;
        }
        expect_fitted(m);
    }
}

TEST(ObjLoad, PlacementTransformAndNormals) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string path = write_file(dir, "p.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 1 0\nf 1//1 2//1 3//1\n");
    ModelPlacement pl;
    pl.transform = glm::translate(glm::dmat4(1.0), glm::dvec3(5, 0, 0)) * glm::scale(glm::dmat4(1.0), glm::dvec3(2, 1, 1));
    const Mesh m = load_obj(path, pl, nullptr);
    EXPECT_EQ(m.positions[1], glm::vec3(7, 0, 0));
    EXPECT_EQ(m.positions[2], glm::vec3(5, 1, 0));
    // Normals transform by the inverse transpose: diag(1/2, 1, 1) * (1, 1, 0), renormalised.
    const glm::vec3 want = glm::normalize(glm::vec3(0.5f, 1.0f, 0.0f));
    EXPECT_NEAR(glm::length(m.normals[0] - want), 0.0f, 1e-6f);
    // A mirror keeps front faces front: winding and computed normals agree.
    const std::string tri = write_file(dir, "m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    pl.transform = glm::scale(glm::dmat4(1.0), glm::dvec3(-1, 1, 1));
    const Mesh mir = load_obj(tri, pl, nullptr);
    const glm::dvec3 geo = raw_normal(mir, mir.triangles[0]);
    EXPECT_GT(geo.z, 0.0);
    for (const auto& n : mir.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
}

// ---------------------------------------------------------------- materials

TEST(ObjLoadMtl, AllFieldsAreRead) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    write_file(dir, "m.mtl",
               "newmtl shiny\nKa 0.1 0.2 0.3\nKd 0.4 0.5 0.6\nKs 0.7 0.8 0.9\nNs 64\nNi 1.5\nd 0.25\n"
               "Tf 0.9 0.8 0.7\nillum 7\nKe 1 2 3\naniso 0.3\nanisor 0.6\n"
               "newmtl glass\nKd 0.5\nTr 0.75\n");
    const std::string obj = write_file(dir, "m.obj",
                                       "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n"
                                       "usemtl shiny\nf 1 2 3\nusemtl glass\nf 2 4 3\nusemtl\nf 3 2 1\n");
    std::vector<std::string> w;
    const Mesh m = load(obj, &w);
    ASSERT_EQ(m.materials.size(), 3u);  // shiny, glass, then the default for the bare `usemtl`
    const Material& s = m.materials[0];
    EXPECT_EQ(s.name, "shiny");
    EXPECT_EQ(s.ka, glm::vec3(0.1f, 0.2f, 0.3f));
    EXPECT_EQ(s.kd, glm::vec3(0.4f, 0.5f, 0.6f));
    EXPECT_EQ(s.ks, glm::vec3(0.7f, 0.8f, 0.9f));
    EXPECT_EQ(s.ns, 64.0f);
    EXPECT_EQ(s.ni, 1.5f);
    EXPECT_EQ(s.d, 0.25f);
    EXPECT_EQ(s.tf, glm::vec3(0.9f, 0.8f, 0.7f));
    EXPECT_EQ(s.illum, 7);
    EXPECT_EQ(s.ke, glm::vec3(1, 2, 3));
    EXPECT_EQ(s.aniso, 0.3f);
    EXPECT_EQ(s.anisor, 0.6f);
    const Material& g = m.materials[1];
    EXPECT_EQ(g.kd, glm::vec3(0.5f));  // one number: r = g = b
    EXPECT_EQ(g.d, 0.25f);             // Tr = 1 - d
    EXPECT_EQ(g.tf, glm::vec3(1.0f));  // no Tf: no filter
    EXPECT_EQ(m.material_of, (std::vector<uint32_t>{0, 1, 2}));
    EXPECT_EQ(m.materials[2].name, "default");
    EXPECT_TRUE(any_warning(w, "unknown material ''")) << (w.empty() ? "" : w[0]);
}

TEST(ObjLoadMtl, DefaultMaterialValues) {
    const Material d = default_material();
    EXPECT_EQ(d.kd, glm::vec3(0.8f));
    EXPECT_EQ(d.ka, d.kd);
    EXPECT_EQ(d.ks, glm::vec3(0.5f));
    EXPECT_EQ(d.ns, 32.0f);
}

TEST(ObjLoadMtl, MissingMtlFileWarnsOnceNamingBoth) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string obj = write_file(dir, "a.obj", "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    std::vector<std::string> w;
    const Mesh m = load(obj, &w);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_TRUE(contains(w[0], obj + ": MTL file '" + dir + "/gone.mtl'")) << w[0];
    ASSERT_EQ(m.materials.size(), 1u);
    EXPECT_EQ(m.materials[0].name, "default");
}

TEST(ObjLoadMtl, UnknownMaterialWarns) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    write_file(dir, "u.mtl", "newmtl red\nKd 1 0 0\n");
    const std::string obj = write_file(dir, "u.obj", "mtllib u.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl blue\nf 1 2 3\n");
    std::vector<std::string> w;
    const Mesh m = load(obj, &w);
    ASSERT_EQ(w.size(), 1u);
    EXPECT_TRUE(contains(w[0], "unknown material 'blue'"));
    ASSERT_EQ(m.materials.size(), 2u);
    EXPECT_EQ(m.materials[m.material_of[0]].name, "default");
}

TEST(ObjLoadMtl, BadValuesWarnAndTakeDefaults) {
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string mtl = write_file(dir, "bad.mtl",
                                       "newmtl bad\nKd nan nan nan\nKs 0.1 -0.2 0.3\nNs -5\nNi 0\nd 2\n"
                                       "Ka 0.25 0.25 0.25\nKe inf 0 0\nillum 99\naniso nan\n"
                                       "newmtl nanns\nNs nan\nKd 0.1 0.2\n");
    const std::string obj = write_file(dir, "bad.obj",
                                       "mtllib bad.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl bad\nf 1 2 3\n"
                                       "usemtl nanns\nf 1 3 2\n");
    std::vector<std::string> w;
    const Mesh m = load(obj, &w);
    const Material def = default_material();
    ASSERT_EQ(m.materials.size(), 2u);
    const Material& b = m.materials[0];
    EXPECT_EQ(b.kd, def.kd);
    EXPECT_EQ(b.ks, def.ks);
    EXPECT_EQ(b.ns, def.ns);
    EXPECT_EQ(b.ni, def.ni);
    EXPECT_EQ(b.d, def.d);
    EXPECT_EQ(b.ke, def.ke);
    EXPECT_EQ(b.illum, def.illum);
    EXPECT_EQ(b.aniso, def.aniso);
    EXPECT_EQ(b.ka, glm::vec3(0.25f));  // the good field is kept
    EXPECT_EQ(m.materials[1].ns, def.ns);
    EXPECT_EQ(m.materials[1].kd, def.kd);
    EXPECT_EQ(w.size(), 10u);
    EXPECT_TRUE(any_warning(w, mtl + ":2: material 'bad': Kd value 'nan' is not finite"));
    EXPECT_TRUE(any_warning(w, mtl + ":4: material 'bad': Ns value '-5' is negative"));
    EXPECT_TRUE(any_warning(w, mtl + ":12: material 'nanns': Ns"));
    for (const auto& s : w) EXPECT_EQ(s.find('\n'), std::string::npos);
    expect_well_formed(m, w);
}

TEST(ObjLoadMtl, RepeatedNameUsesTheFirstRecordOnly) {
    // tinyobjloader keeps every record but maps a name to its first one; the
    // value checks of a later record with that name must not touch it.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string m1 = write_file(dir, "m1.mtl",
                                      "newmtl a\nKd 1 0 0\nKs 0 0 0\n"
                                      "newmtl a\nKd 0.5\nNs -3\n"
                                      "newmtl b\nKd 0 0 1\nd 0.5\n");
    const std::string m2 = write_file(dir, "m2.mtl",
                                      "newmtl b\nKd 0.25\nNs abc\nd 2\n"
                                      "newmtl c\nKd 0 1 0\nNs 5\n"
                                      "newmtl a\nKa nan\n");
    const std::string obj = write_file(dir, "d.obj",
                                       "mtllib m1.mtl\nmtllib m2.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                       "usemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\nusemtl c\nf 2 1 3\n");
    std::vector<std::string> w;
    const Mesh m = load(obj, &w);
    ASSERT_EQ(m.triangles.size(), 3u);
    const Material& a = m.materials.at(m.material_of[0]);
    EXPECT_EQ(a.name, "a");
    EXPECT_EQ(a.kd, glm::vec3(1, 0, 0));
    EXPECT_EQ(a.ks, glm::vec3(0.0f));
    EXPECT_EQ(a.ka, glm::vec3(0.0f));
    EXPECT_EQ(a.ns, 1.0f);  // left out: tinyobjloader's initial value, not the default for `Ns -3`
    const Material& b = m.materials.at(m.material_of[1]);
    EXPECT_EQ(b.name, "b");
    EXPECT_EQ(b.kd, glm::vec3(0, 0, 1));
    EXPECT_EQ(b.ns, 1.0f);
    EXPECT_EQ(b.d, 0.5f);
    const Material& c = m.materials.at(m.material_of[2]);
    EXPECT_EQ(c.kd, glm::vec3(0, 1, 0));
    EXPECT_EQ(c.ns, 5.0f);
    // Every record is kept in file order, each with its own checks.
    ASSERT_EQ(m.materials.size(), 6u);
    EXPECT_EQ(m.materials[1].kd, glm::vec3(0.5f));
    EXPECT_EQ(m.materials[1].ns, default_material().ns);
    EXPECT_EQ(m.materials[3].kd, glm::vec3(0.25f));
    EXPECT_EQ(m.materials[3].d, default_material().d);
    EXPECT_EQ(m.materials[5].ka, default_material().ka);
    // Once per repeated name, at the second definition, naming the first.
    int repeated = 0;
    for (const auto& s : w) repeated += contains(s, "is defined again");
    EXPECT_EQ(repeated, 2);
    EXPECT_TRUE(any_warning(w, m1 + ":4: material 'a' is defined again (first at " + m1 +
                                   ":1); faces use the first definition"));
    EXPECT_TRUE(any_warning(w, m2 + ":1: material 'b' is defined again (first at " + m1 + ":7)"));
    EXPECT_TRUE(any_warning(w, m1 + ":6: material 'a': Ns value '-3' is negative"));
    expect_well_formed(m, w);
}

TEST(ObjLoadMtl, MissingKdWithATextureMapIsOne) {
    // A map_Kd without Kd shows its texture as it is (Kd 1, README
    // "Textures"), whatever an earlier record said (tinyobjloader's own
    // default, 0.6 or the previous Kd, is not used); without a map, Kd 0.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string tail = "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl t\nf 1 2 3\nusemtl u\nf 1 3 2\n";
    for (const std::string mtl : {"newmtl t\nmap_Kd tex.png\nnewmtl u\nKs 1 1 1\n",
                                  "newmtl u\nKd 0.1 0.2 0.3\nnewmtl t\nmap_Kd tex.png\n"}) {
        write_file(dir, "t.mtl", mtl);
        const Mesh m = load(write_file(dir, "t.obj", "mtllib t.mtl\n" + tail));
        const Material& t = m.materials.at(m.material_of[0]);
        ASSERT_EQ(t.name, "t");
        EXPECT_EQ(t.kd, glm::vec3(1.0f)) << mtl;
        const Material& u = m.materials.at(m.material_of[1]);
        EXPECT_EQ(u.kd, u.ks.x == 1.0f ? glm::vec3(0.0f) : glm::vec3(0.1f, 0.2f, 0.3f)) << mtl;
    }
}

TEST(ObjLoadMtl, BadTrDoesNotSpoilAGoodD) {
    // `d` wins over `Tr` in either order; only the one that counts is checked.
    const TempDir scratch("shadelab_obj_");  // removed with everything in it at the end of the test
    const std::string& dir = scratch.path();
    const std::string mtl = write_file(dir, "b.mtl",
                                       "newmtl dtr\nd 0.5\nTr abc\n"
                                       "newmtl trd\nTr 7\nd 0.25\n"
                                       "newmtl badd\nd abc\nTr 0.5\n"
                                       "newmtl tr\nTr 0.75\n"
                                       "newmtl badtr\nTr -1\n");
    const std::string obj = write_file(dir, "b.obj",
                                       "mtllib b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                       "usemtl dtr\nf 1 2 3\nusemtl trd\nf 1 2 3\nusemtl badd\nf 1 2 3\n"
                                       "usemtl tr\nf 1 2 3\nusemtl badtr\nf 1 2 3\n");
    std::vector<std::string> w;
    const Mesh m = load(obj, &w);
    ASSERT_EQ(m.materials.size(), 5u);
    EXPECT_EQ(m.materials[0].d, 0.5f);
    EXPECT_EQ(m.materials[1].d, 0.25f);
    EXPECT_EQ(m.materials[2].d, default_material().d);  // d wins, and it is bad
    EXPECT_EQ(m.materials[3].d, 0.25f);                 // 1 - Tr
    EXPECT_EQ(m.materials[4].d, default_material().d);
    // The bad values are still reported.
    EXPECT_TRUE(any_warning(w, mtl + ":3: material 'dtr': Tr value 'abc' is not a number"));
    EXPECT_TRUE(any_warning(w, mtl + ":5: material 'trd': Tr value '7' is outside [0, 1]"));
    EXPECT_TRUE(any_warning(w, mtl + ":13: material 'badtr': Tr value '-1' is outside [0, 1]"));
}

}  // namespace
}  // namespace shadelab
