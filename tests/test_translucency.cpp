// test_translucency.cpp — `Tf` is the glass filter only; thin translucent
// sheets say `translucency` (shadelab's MTL key).
//
// Exporters (3ds Max, for one) write `Tf 1 1 1` on opaque materials. When
// Tf on illum 0-2 meant "translucent", a light above a closed box shone
// through its ceiling; these tests keep that fixed.
#include <gtest/gtest.h>

#include "mtl_fixture.hpp"

#include <fstream>
#include <string>
#include <vector>

#include "shadelab/obj_load.hpp"
#include "shadelab/plan.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

using namespace shadelab;

namespace {

using fixture::load_material;
using fixture::write_file;

}  // namespace

TEST(Translucency, TfOnAnOpaqueModelIsOnlyTheFilter) {
    const TempDir scratch("shadelab_translucency_");
    for (int illum : {0, 1, 2, 3}) {
        SCOPED_TRACE(illum);
        std::vector<std::string> w;
        const Material m =
            load_material(scratch.path(), "Kd 0.5 0.5 0.5\nTf 1 1 1\nillum " + std::to_string(illum) + "\n", &w);
        EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
        EXPECT_EQ(m.kt, glm::vec3(0.0f));  // opaque: nothing comes through from behind
        EXPECT_EQ(m.tf, glm::vec3(1.0f));  // still read (it is glass's filter)
    }
}

TEST(Translucency, TfIsStillTheGlassFilter) {
    const TempDir scratch("shadelab_translucency_");
    std::vector<std::string> w;
    const Material m = load_material(scratch.path(), "Ni 1.5\nTf 0.9 0.8 0.7\nillum 7\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    EXPECT_EQ(m.tf, glm::vec3(0.9f, 0.8f, 0.7f));
    EXPECT_EQ(m.kt, glm::vec3(0.0f));
}

TEST(Translucency, TheKeySetsTheDiffuseTransmittance) {
    const TempDir scratch("shadelab_translucency_");
    std::vector<std::string> w;
    const Material m = load_material(scratch.path(), "Kd 0.1 0.3 0.1\ntranslucency 0.25 0.6 0.1\nillum 2\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    EXPECT_EQ(m.kt, glm::vec3(0.25f, 0.6f, 0.1f));
    EXPECT_EQ(m.tf, glm::vec3(1.0f));  // no Tf: no filter
    EXPECT_EQ(m.kd, glm::vec3(0.1f, 0.3f, 0.1f));
    const Material grey = load_material(scratch.path(), "translucency 0.4\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    EXPECT_EQ(grey.kt, glm::vec3(0.4f));  // one number: r = g = b, as for every MTL colour
    // CRLF line ends and blanks around the values (the McGuire files have both).
    const Material crlf = load_material(scratch.path(), "  translucency\t0.5  0.25 0.125  \r\nillum 2\r\n", &w);
    EXPECT_TRUE(w.empty()) << testing::PrintToString(w);
    EXPECT_EQ(crlf.kt, glm::vec3(0.5f, 0.25f, 0.125f));
}

TEST(Translucency, BadValuesWarnWithTheLineAndTakeTheDefault) {
    const TempDir scratch("shadelab_translucency_");
    const std::string& dir = scratch.path();
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"translucency nan 0 0", "value 'nan' is not finite"},
        {"translucency 0.5 -1 0.5", "value '-1' is negative"},
        {"translucency 0.5 0.5", "needs 1 or 3 numbers"},
        {"translucency leaf", "value 'leaf' is not a number"},
        {"translucency", "has no value"},
    };
    for (const auto& [line, why] : cases) {
        SCOPED_TRACE(line);
        std::vector<std::string> w;
        const Material m = load_material(dir, "Kd 0.5 0.5 0.5\n" + line + "\nillum 2\n", &w);
        EXPECT_EQ(m.kt, glm::vec3(0.0f));
        EXPECT_EQ(m.kd, glm::vec3(0.5f));  // the other fields are untouched
        ASSERT_EQ(w.size(), 1u) << testing::PrintToString(w);
        EXPECT_TRUE(w[0].starts_with(dir + "/a.mtl:3: material 'm': translucency " + why)) << w[0];
        EXPECT_TRUE(w[0].ends_with("; using the default")) << w[0];
    }
}

namespace {

// A closed room [-1, 1]^3 whose faces (and normals) point inwards, every
// wall of material `wall`, seen from its centre looking straight up at the
// ceiling; a point light 2 above the ceiling, outside. Shadows off, no
// ambient: only light that comes through the ceiling can show.
Scene closed_box_under_a_light(const TempDir& dir, const std::string& wall) {
    write_file(dir.path(), "box.mtl", "newmtl wall\nKa 0 0 0\nKd 0.8 0.8 0.8\nKs 0.2 0.2 0.2\nNs 10\n" + wall);
    // Corners 1..8 at (±1, ±1, ±1); each face wound counter-clockwise seen from inside.
    const std::string obj =
        "mtllib box.mtl\n"
        "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
        "usemtl wall\n"
        "f 1 2 3 4\n"   // back wall z = -1, normal +z
        "f 5 8 7 6\n"   // front wall z = +1, normal -z
        "f 1 4 8 5\n"   // left x = -1, normal +x
        "f 2 6 7 3\n"   // right x = +1, normal -x
        "f 1 5 6 2\n"   // floor y = -1, normal +y
        "f 4 3 7 8\n";  // ceiling y = +1, normal -y
    write_file(dir.path(), "box.obj", obj);
    const std::string scn = write_file(dir.path(), "box.scn",
                                       "size 24 24\nbackground 0 0 0\nambient 0 0 0\n"
                                       "camera eye 0 0 0 target 0 1 0 up 0 0 -1 fov 60 near 0.05 far 10\n"
                                       "model box.obj\nlight point position 0 3 0 intensity 10 10 10\n");
    std::vector<std::string> warnings;
    Scene s = load_scene(parse_scene_file(scn), &warnings);
    EXPECT_TRUE(warnings.empty()) << testing::PrintToString(warnings);
    return s;
}

float brightest(const std::vector<glm::vec3>& image) {
    float m = 0.0f;
    for (const glm::vec3& c : image) m = std::max({m, c.r, c.g, c.b});
    return m;
}

}  // namespace

TEST(Translucency, ALightAboveAClosedBoxOfTf111LeavesTheInsideDark) {
    const TempDir dir("shadelab_translucency_");
    const Scene s = closed_box_under_a_light(dir, "Tf 1 1 1\nillum 2\n");
    ASSERT_FALSE(s.settings.shadows);
    for (const Material& m : s.mesh.materials) EXPECT_EQ(m.kt, glm::vec3(0.0f)) << m.name;
    EXPECT_FALSE(make_plan(s).extended);  // no translucent kernel at all
    std::vector<glm::vec3> linear;
    render(s, nullptr, &linear);
    ASSERT_EQ(linear.size(), 24u * 24u);
    // The ceiling's inside faces away from the light: with shadows off only
    // transmission could light it, and an opaque wall transmits nothing.
    EXPECT_EQ(brightest(linear), 0.0f);
}

TEST(Translucency, TheSameBoxDeclaredTranslucentLetsTheLightThrough) {
    // The counterpart of the test above: the scene can show transmitted light.
    const TempDir dir("shadelab_translucency_");
    const Scene s = closed_box_under_a_light(dir, "translucency 0.5 0.5 0.5\nillum 2\n");
    EXPECT_TRUE(make_plan(s).extended);
    std::vector<glm::vec3> linear;
    render(s, nullptr, &linear);
    // Straight above the eye: Kt·max(0, −N·L)·I/r² = 0.5·1·10/2² = 1.25.
    const glm::vec3 centre = linear[12 * 24 + 12];
    EXPECT_GT(centre.r, 1.0f);
    EXPECT_LT(centre.r, 1.3f);
}
