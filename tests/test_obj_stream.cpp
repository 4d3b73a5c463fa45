// test_obj_stream.cpp — the loader's streamed text (src/scene/obj_load_scan.hpp)
// and its output vertices (src/scene/obj_load_mesh.cpp) on inputs larger
// than the 256 KiB blocks the scan hands over: lines across block ends,
// every kind of line end, errors far into a file (with the right line),
// the precedence of a NUL byte over a bad line, a line longer than a
// block, and a vertex shared by more faces than its chain holds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "shadelab/error.hpp"
#include "shadelab/obj_load.hpp"
#include "temp_dir.hpp"

namespace shadelab {
namespace {

std::string write(const TempDir& dir, const std::string& name, const std::string& text) {
    const std::string path = dir.path() + "/" + name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

// A grid of n x n quads, about 60 bytes a face: n = 200 is past 1 MiB.
std::string grid(int n, const std::string& eol) {
    std::string s;
    for (int y = 0; y <= n; ++y)
        for (int x = 0; x <= n; ++x) s += "v " + std::to_string(x) + " " + std::to_string(y) + " 0" + eol;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const int a = y * (n + 1) + x + 1;
            s += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + n + 2) + " " +
                 std::to_string(a + n + 1) + eol;
        }
    return s;
}

std::string load_error(const std::string& path) {
    try {
        std::vector<std::string> w;
        load_obj(path, ModelPlacement{}, &w);
    } catch (const InputError& e) {
        return e.what();
    }
    return "(no error)";
}

TEST(ObjStream, EveryLineEndAcrossBlocksGivesTheSameMesh) {
    const TempDir dir("shadelab_stream_");
    std::vector<std::string> w;
    const Mesh lf = load_obj(write(dir, "lf.obj", grid(200, "\n")), ModelPlacement{}, &w);
    ASSERT_GT(grid(200, "\n").size(), size_t(1) << 20);
    EXPECT_EQ(lf.triangles.size(), 2u * 200 * 200);
    for (const std::string eol : {"\r\n", "\r"}) {
        const Mesh m = load_obj(write(dir, "e.obj", "\xEF\xBB\xBF" + grid(200, eol)), ModelPlacement{}, &w);
        EXPECT_EQ(m.positions, lf.positions);
        EXPECT_EQ(m.triangles, lf.triangles);
        EXPECT_EQ(m.normals, lf.normals);
    }
    EXPECT_TRUE(w.empty());
}

TEST(ObjStream, ABadLineFarIntoTheFileHasItsLine) {
    const TempDir dir("shadelab_stream_");
    const std::string text = grid(200, "\r\n");
    const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    const std::string path = write(dir, "bad.obj", text + "v 1 nan 2\r\nf 1 2 3\r\n");
    EXPECT_EQ(load_error(path), path + ":" + std::to_string(lines + 1) + ": vertex coordinate 'nan' is not finite (NaN/Inf)");
    const std::string corner = write(dir, "corner.obj", text + "f 1 2 3x\n");
    EXPECT_EQ(load_error(corner), corner + ":" + std::to_string(lines + 1) +
                                      ": face corner '3x': index '3x' is not a whole number");
}

TEST(ObjStream, ANulAnywhereComesBeforeABadLine) {
    const TempDir dir("shadelab_stream_");
    const std::string text = "v 1 x 2\n" + grid(200, "\n");
    const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n'));
    const std::string path = write(dir, "nul.obj", text + std::string("# \0\n", 4));
    EXPECT_EQ(load_error(path),
              path + ":" + std::to_string(lines + 1) +
                  ": file contains NUL bytes (UTF-16 or binary?); save it as UTF-8 or ASCII text");
}

TEST(ObjStream, ALineLongerThanABlock) {
    const TempDir dir("shadelab_stream_");
    const std::string comment = "# " + std::string(3 << 20, 'x') + "\n";
    std::vector<std::string> w;
    const Mesh m = load_obj(write(dir, "long.obj", comment + "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), ModelPlacement{}, &w);
    EXPECT_EQ(m.triangles.size(), 1u);
    const std::string bad = write(dir, "longbad.obj", comment + "v 0 0\n");
    EXPECT_EQ(load_error(bad), bad + ":2: vertex needs 3 coordinates (v x y z)");
}

TEST(ObjStream, AVertexInThousandsOfFacesWithDistinctTexcoords) {
    // A fan: vertex 1 in 2000 triangles, each with its own texcoord there,
    // past the 32 entries of a vertex's chain (its keys then move to a map).
    const TempDir dir("shadelab_stream_");
    const int n = 2000;
    std::string s = "v 0 0 0\n";
    for (int k = 0; k <= n; ++k) s += "v " + std::to_string(std::cos(k * 0.003)) + " " + std::to_string(std::sin(k * 0.003)) + " 0\n";
    for (int k = 0; k <= n; ++k) s += "vt " + std::to_string(k) + " 0.5\n";
    s += "vt 0 0\n";
    for (int k = 0; k < n; ++k)
        s += "f 1/" + std::to_string(k + 1) + " " + std::to_string(k + 2) + "/" + std::to_string(n + 2) + " " +
             std::to_string(k + 3) + "/" + std::to_string(n + 2) + "\n";
    std::vector<std::string> w;
    const Mesh m = load_obj(write(dir, "fan.obj", s), ModelPlacement{}, &w);
    ASSERT_EQ(m.triangles.size(), size_t(n));
    EXPECT_EQ(m.positions.size(), size_t(n) + (n + 1));  // the centre once per texcoord, the rim once each
    for (int k = 0; k < n; ++k) {
        const glm::uvec3 t = m.triangles[size_t(k)];
        EXPECT_EQ(m.texcoords[t.x], glm::vec2(float(k), 0.5f)) << k;
        EXPECT_EQ(m.positions[t.x], glm::vec3(0.0f)) << k;
        EXPECT_EQ(m.normals[t.x], m.normals[m.triangles[0].x]) << k;  // one smooth normal at the centre
    }
    // Reloading gives the same bits (the map's numbering is the chain's).
    const Mesh again = load_obj(write(dir, "fan2.obj", s), ModelPlacement{}, &w);
    EXPECT_EQ(again.triangles, m.triangles);
    EXPECT_EQ(again.normals, m.normals);
}

}  // namespace
}  // namespace shadelab
