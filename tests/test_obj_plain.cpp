// test_obj_plain.cpp — the plain-OBJ parse (src/scene/obj_load_plain.hpp)
// against tinyobjloader itself: the same doubles bit for bit (numbers of
// every form tinyobjloader reads, random and at the edges), the same
// corners, relative indices and smoothing groups on random files with
// every line end, the same arrays on every shared model it takes as
// plain; the lines it must refuse; and a file that turns non-plain after
// several blocks (tinyobjloader starts over: the same mesh, its warning).
#define TINYOBJLOADER_USE_DOUBLE
#include <tiny_obj_loader.h>

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "shadelab/obj_load.hpp"
#include "scene/obj_load_plain.hpp"
#include "scene/obj_load_text.hpp"
#include "temp_dir.hpp"

namespace shadelab {
namespace {

// tinyobjloader's reading of `text`, its faces flattened across shapes.
struct TinyParse {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::index_t> indices;
    std::vector<unsigned> counts, groups;
    std::vector<int> materials;
};
TinyParse tiny_parse(const std::string& text) {
    TinyParse t;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> mats;
    std::string warn, err;
    std::istringstream in(text);
    EXPECT_TRUE(tinyobj::LoadObj(&t.attrib, &shapes, &mats, &warn, &err, &in, nullptr, false, false)) << err;
    for (const tinyobj::shape_t& s : shapes) {
        t.indices.insert(t.indices.end(), s.mesh.indices.begin(), s.mesh.indices.end());
        t.counts.insert(t.counts.end(), s.mesh.num_face_vertices.begin(), s.mesh.num_face_vertices.end());
        t.groups.insert(t.groups.end(), s.mesh.smoothing_group_ids.begin(), s.mesh.smoothing_group_ids.end());
        t.materials.insert(t.materials.end(), s.mesh.material_ids.begin(), s.mesh.material_ids.end());
    }
    return t;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// The plain parse of `text` (which must be plain) equals tinyobjloader's.
void expect_same_as_tinyobjloader(const std::string& text, const std::string& what) {
    obj_mesh::Parsed p;
    ASSERT_TRUE(obj_plain::parse_plain_text(text, p)) << what;
    const TinyParse t = tiny_parse(text);
    EXPECT_TRUE(same_bits(p.attrib.vertices, t.attrib.vertices)) << what;
    EXPECT_TRUE(same_bits(p.attrib.normals, t.attrib.normals)) << what;
    EXPECT_TRUE(same_bits(p.attrib.texcoords, t.attrib.texcoords)) << what;
    ASSERT_LE(p.shapes.size(), 1u);
    const tinyobj::mesh_t none;
    const tinyobj::mesh_t& m = p.shapes.empty() ? none : p.shapes[0].mesh;
    ASSERT_EQ(m.indices.size(), t.indices.size()) << what;
    for (size_t i = 0; i < t.indices.size(); ++i) {
        EXPECT_EQ(m.indices[i].vertex_index, t.indices[i].vertex_index) << what << " corner " << i;
        EXPECT_EQ(m.indices[i].normal_index, t.indices[i].normal_index) << what << " corner " << i;
        EXPECT_EQ(m.indices[i].texcoord_index, t.indices[i].texcoord_index) << what << " corner " << i;
    }
    EXPECT_EQ(std::vector<unsigned>(m.num_face_vertices.begin(), m.num_face_vertices.end()), t.counts) << what;
    EXPECT_EQ(m.smoothing_group_ids, t.groups) << what;
    for (int id : t.materials) EXPECT_EQ(id, -1) << what;  // the plain parse leaves material ids out: none
}

std::string digits(std::mt19937& rng, int n) {
    std::string s;
    for (int i = 0; i < n; ++i) s += static_cast<char>('0' + rng() % 10);
    return s;
}

// A number in one of the forms tinyobjloader reads: sign, integer part
// (or a leading dot), decimals (past its 7-entry table too), exponent.
std::string random_number(std::mt19937& rng) {
    std::string s;
    if (rng() % 3 == 0) s += rng() % 2 ? "-" : "+";
    const bool leading_dot = rng() % 8 == 0;
    if (!leading_dot) s += digits(rng, 1 + static_cast<int>(rng() % (rng() % 4 == 0 ? 25 : 6)));
    if (leading_dot || rng() % 4 != 0) s += "." + digits(rng, static_cast<int>(rng() % (rng() % 4 == 0 ? 25 : 10)));
    if (rng() % 4 == 0) {
        s += rng() % 2 ? "e" : "E";
        if (rng() % 2) s += rng() % 2 ? "-" : "+";
        s += digits(rng, 1 + static_cast<int>(rng() % 3));
    }
    return s;
}

TEST(ObjPlain, NumbersAreTinyobjloadersBitForBit) {
    std::vector<std::string> numbers = {
        "0", "-0", "+0", ".5", "-.5", "+.5", "1.", "-1.", "1.e5", ".", "-.", "0.0", "00012", "1e0", "1E+0",
        "0e400", "1e400", "1e-400", "-1e400", "4.9e-324", "2.2250738585072014e-308", "1.7976931348623157e308",
        "123456789012345678901234567890", "0.1234567890123456789012345", "9007199254740993", "1e22", "1e23",
        "3.14159265358979323846", "-0.000000000000000000001", "1e-5", "1e+308", "1e309", "99999999e-99999999",
        "2147483647e-2147483647", "0.00000001", "0.000000001e9", "1e214748364", "7.038531e-26",
    };
    std::mt19937 rng(11);
    for (int i = 0; i < 20000; ++i) numbers.push_back(random_number(rng));
    std::string text;
    size_t kept = 0;
    for (size_t i = 0; i < numbers.size(); ++i) {
        const std::string& n = numbers[i];
        double x = 0.0;
        ASSERT_TRUE(obj_plain::read_real(n.data(), n.data() + n.size(), x)) << n;
        text += "vn " + n + " " + numbers[(i + 1) % numbers.size()] + " 1\n";
        ++kept;
    }
    expect_same_as_tinyobjloader(text, "numbers");
    EXPECT_EQ(kept, numbers.size());
}

TEST(ObjPlain, TokensTinyobjloaderWouldReadOnlyInPartAreRefused) {
    for (const std::string n : {"", "+", "-", "e5", "1e", "1e+", "1.5x", "1e5x", "nan", "inf", "0x10", "1,5",
                                "--1", "1..2", "1e2147483648", "1e2147483650"}) {
        double x = 0.0;
        EXPECT_FALSE(obj_plain::read_real(n.data(), n.data() + n.size(), x)) << "'" << n << "'";
    }
}

// A random plain file: vertices, normals, texcoords, faces in every corner
// form with absolute and relative indices, smoothing groups, groups,
// objects, comments, blank lines, leading blanks and tabs.
std::string random_plain_obj(std::mt19937& rng, const std::string& eol) {
    std::string s = "# a random plain file" + eol;
    int nv = 0, nn = 0, nt = 0;
    const auto index = [&](int n) {
        const int k = 1 + static_cast<int>(rng() % static_cast<unsigned>(n));
        return std::to_string(rng() % 4 == 0 ? -k : n + 1 - k);
    };
    for (int line = 0; line < 3000; ++line) {
        const unsigned kind = rng() % 16;
        if (kind < 5 || nv < 3) s += "v " + random_number(rng) + " " + random_number(rng) + "\t" + random_number(rng), ++nv;
        else if (kind < 7) s += "vn " + random_number(rng) + " " + random_number(rng) + " " + random_number(rng), ++nn;
        else if (kind < 9) s += "vt " + random_number(rng) + " " + random_number(rng) + (rng() % 2 ? " 0" : ""), ++nt;
        else if (kind < 13) {
            const unsigned form = rng() % 4, corners = 3 + rng() % 4;
            s += rng() % 5 == 0 ? "  f" : "f";
            for (unsigned c = 0; c < corners; ++c) {
                s += rng() % 6 == 0 ? "\t" : " ";
                s += index(nv);
                if (form == 1 && nt > 0) s += "/" + index(nt);
                if (form == 2 && nn > 0) s += "//" + index(nn);
                if (form == 3 && nt > 0 && nn > 0) s += "/" + index(nt) + "/" + index(nn);
            }
            if (rng() % 5 == 0) s += "  ";
        } else if (kind == 13) s += rng() % 2 ? "s off" : "s " + std::to_string(rng() % 40);
        else if (kind == 14) s += rng() % 2 ? "g part" + std::to_string(line) : "o thing " + std::to_string(line);
        else s += rng() % 2 ? "" : "   # comment";
        s += eol;
    }
    return s;
}

TEST(ObjPlain, RandomPlainFilesParseAsTinyobjloaderParsesThem) {
    std::mt19937 rng(3);
    for (const std::string eol : {"\n", "\r\n", "\r"})
        for (int k = 0; k < 4; ++k) expect_same_as_tinyobjloader(random_plain_obj(rng, eol), "random file, eol " + std::to_string(eol.size()));
    expect_same_as_tinyobjloader("v 1 2 3\nv 4 5 6\nv 7 8 9\nf 1 2 3", "no line end at the end");
    expect_same_as_tinyobjloader("", "an empty file");
}

TEST(ObjPlain, EverySharedModelItTakesIsTinyobjloadersParse) {
    size_t plain = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator("../shared/models")) {
        if (e.path().extension() != ".obj") continue;
        std::string text = obj_text::read_bytes(e.path().string());
        obj_text::strip_utf8_bom(text);
        obj_mesh::Parsed p;
        if (text.find('\0') != std::string::npos || !obj_plain::parse_plain_text(text, p)) continue;
        expect_same_as_tinyobjloader(text, e.path().string());
        ++plain;
    }
    EXPECT_GE(plain, 2u);  // the koala and the bunny at least
    obj_mesh::Parsed koala;
    EXPECT_TRUE(obj_plain::parse_plain_text(obj_text::read_bytes("../shared/models/koala/koala.obj"), koala));
}

TEST(ObjPlain, LinesTinyobjloaderReadsOtherwiseAreRefused) {
    const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\n";
    for (const std::string line :
         {"usemtl red", "mtllib a.mtl", "l 1 2", "p 1", "f 1 2", "f 1 2 3 # note", "f 1 0 2", "f +1 2 3",
          "f 1/1/1/1 2 3", "f 1// 2 3", "f 1/ 2 3", "f 1234567890 2 3", "v 1 2", "v 1 2 3 4", "v 1 2 3 1 0 0",
          "vn 0 1", "vt 0", "vt 1 2 3 4", "g", "s on", "s -1", "s 1 2", "vp 0 0", "cstype bezier", "t a 1/0/0 2",
          "vw 0 0 1", "v\v1 2 3", "f 1\v2 3"}) {
        obj_mesh::Parsed p;
        EXPECT_FALSE(obj_plain::parse_plain_text(head + line + "\n", p)) << line;
    }
}

// A file that is plain for more than a megabyte (several of the scan's
// blocks) and then is not: tinyobjloader reads it again from the start.
TEST(ObjPlain, AFileThatTurnsNonPlainLateIsLoadedByTinyobjloader) {
    const TempDir dir("shadelab_plain_");
    std::string body;
    for (int y = 0; y <= 220; ++y)
        for (int x = 0; x <= 220; ++x) body += "v " + std::to_string(x) + ".25 " + std::to_string(y) + ".5 0\n";
    for (int y = 0; y < 220; ++y)
        for (int x = 0; x < 220; ++x) {
            const int a = y * 221 + x + 1;
            body += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + 222) + "\n";
        }
    ASSERT_GT(body.size(), size_t(1) << 20);
    const std::string plain_path = dir.path() + "/plain.obj", late_path = dir.path() + "/late.obj";
    std::ofstream(plain_path, std::ios::binary) << body;
    std::ofstream(late_path, std::ios::binary) << body << "usemtl nowhere\n";
    std::vector<std::string> w_plain, w_late;
    const Mesh a = load_obj(plain_path, ModelPlacement{}, &w_plain);
    const Mesh b = load_obj(late_path, ModelPlacement{}, &w_late);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.normals, b.normals);
    EXPECT_EQ(a.triangles, b.triangles);
    EXPECT_TRUE(w_plain.empty());
    ASSERT_EQ(w_late.size(), 1u);
    EXPECT_NE(w_late[0].find("unknown material 'nowhere'"), std::string::npos) << w_late[0];
}

}  // namespace
}  // namespace shadelab
