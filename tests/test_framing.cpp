// test_framing.cpp — the automatic camera on real-asset shapes (planar
// models seen face-on, Z-up models with up-axis z) and the "nothing drawn"
// warning: library-level checks of the camera and the reasons, and
// end-to-end runs of the CLI binary ($SHADELAB_BIN or bin/shadelab, as in
// test_cli.cpp) on OBJ and scene files generated into a TempDir.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <stb_image.h>

#include "shadelab/error.hpp"
#include "shadelab/render.hpp"
#include "shadelab/scene.hpp"
#include "shadelab/scene_file.hpp"
#include "temp_dir.hpp"

namespace shadelab {
namespace {

namespace fs = std::filesystem;

const std::string suzanne = "../shared/models/suzanne/suzanne.obj";

bool contains(std::string_view s, std::string_view part) { return s.find(part) != std::string_view::npos; }

void write_file(const std::string& path, std::string_view text) {
    std::ofstream out(path, std::ios::binary);
    out << text;
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// ------------------------------------------------------------ the models

// A concave 66-gon (a 33-pointed star, radii 1 and 0.45) in the plane
// x = 2.5, as one face: seen from +Z it is exactly edge-on.
std::string star_66_gon_obj() {
    std::ostringstream o;
    o << "# concave 66-gon in the plane x = 2.5\n";
    for (int i = 0; i < 66; ++i) {
        const double a = 2.0 * M_PI * i / 66.0, r = i % 2 ? 0.45 : 1.0;
        o << "v 2.5 " << r * std::cos(a) << " " << r * std::sin(a) << "\n";
    }
    o << "f";
    for (int i = 1; i <= 66; ++i) o << " " << i;
    o << "\n";
    return o.str();
}

// A 10-gon parcel from a GIS export turned Y-up: x easting, y the constant
// elevation, z minus northing (UTM metres, far from the origin).
std::string gis_10_gon_obj() {
    return "# parcel 4711, exported from GIS (Y up)\n"
           "v 683012.50 312.5 -4512001.25\nv 683040.75 312.5 -4512003.50\nv 683061.00 312.5 -4512015.75\n"
           "v 683070.25 312.5 -4512036.00\nv 683064.50 312.5 -4512058.25\nv 683045.00 312.5 -4512070.50\n"
           "v 683021.75 312.5 -4512068.00\nv 683004.00 312.5 -4512052.75\nv 682997.25 312.5 -4512030.50\n"
           "v 683001.50 312.5 -4512012.00\n"
           "f 1 2 3 4 5 6 7 8 9 10\n";
}

// A Z-up house (CAD convention): red walls from z = 0 to 1, a green gable
// roof from z = 1 to 1.6 whose eaves overhang the walls, so that from
// straight above (the old camera) no wall pixel shows. Faces wound outwards.
std::string house_mtl() { return "newmtl walls\nKd 0.8 0.05 0.05\nnewmtl roof\nKd 0.05 0.8 0.05\n"; }
std::string house_obj() {
    return "mtllib house.mtl\n"
           "v -1 -0.75 0\nv 1 -0.75 0\nv 1 0.75 0\nv -1 0.75 0\n"
           "v -1 -0.75 1\nv 1 -0.75 1\nv 1 0.75 1\nv -1 0.75 1\n"
           "v -1.15 -0.9 1\nv 1.15 -0.9 1\nv 1.15 0.9 1\nv -1.15 0.9 1\nv -1.15 0 1.6\nv 1.15 0 1.6\n"
           "usemtl walls\nf 1 2 6 5\nf 3 4 8 7\nf 2 3 7 6\nf 4 1 5 8\nf 1 4 3 2\n"
           "usemtl roof\nf 9 10 14 13\nf 11 12 13 14\nf 10 11 14\nf 12 9 13\nf 9 12 11 10\n";
}

// A unit square in z = 0 wound clockwise seen from +Z: all back faces there.
std::string inverted_square_obj() { return "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 4 3 2\n"; }

const std::string benchmark_camera_statement = "camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 near 0.1 far 100\n";

// ------------------------------------------------------------- the CLI

std::string cli_binary() {
    const char* env = std::getenv("SHADELAB_BIN");
    return env && *env ? env : "bin/shadelab";
}

struct Result {
    int status = -1;
    std::string out, err;
};

struct Png {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;
    const uint8_t* at(int x, int y) const { return &rgb[(static_cast<size_t>(y) * width + x) * 3]; }
    bool one_colour() const {
        for (size_t i = 3; i < rgb.size(); ++i)
            if (rgb[i] != rgb[i % 3]) return false;
        return true;
    }
};

Png read_png(const std::string& path) {
    Png png;
    int n = 0;
    unsigned char* px = stbi_load(path.c_str(), &png.width, &png.height, &n, 3);
    if (px) png.rgb.assign(px, px + static_cast<size_t>(png.width) * png.height * 3);
    stbi_image_free(px);
    return png;
}

class Framing : public ::testing::Test {
protected:
    std::string path(const std::string& name) const { return dir_.path() + "/" + name; }

    // Runs the CLI with `args` (paths in the temp folder need no quoting:
    // gtest's TempDir and the test names hold no blanks).
    Result run(const std::string& args) const {
        const std::string out = path("stdout.txt"), err = path("stderr.txt");
        const std::string cmd = cli_binary() + " " + args + " >" + out + " 2>" + err + " </dev/null";
        const int raw = std::system(cmd.c_str());
        Result r;
        if (raw != -1 && WIFEXITED(raw)) r.status = WEXITSTATUS(raw);
        r.out = read_file(out);
        r.err = read_file(err);
        return r;
    }

    // Renders `input` (a file in the temp folder) to name.png, small.
    Result render(const std::string& input, const std::string& flags = "") const {
        return run("render " + path(input) + " --size 160x120 " + flags + " -o " + path("out.png"));
    }

    const TempDir dir_{"shadelab_framing_"};
};

// A successful render that covered pixels: exit 0, no warning, not one colour.
void expect_drawn(const Result& r, const Png& png) {
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_FALSE(contains(r.err, "nothing drawn")) << r.err;
    ASSERT_FALSE(png.rgb.empty());
    EXPECT_FALSE(png.one_colour());
}

// A render that drew nothing: exit 0, the picture written (background
// only), and exactly one warning line naming the input and `reason`.
void expect_nothing_drawn(const Result& r, const std::string& input, const std::string& reason, const Png& png) {
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(contains(r.err, "warning: " + input + ": nothing drawn: ")) << r.err;
    EXPECT_TRUE(contains(r.err, reason)) << r.err;
    ASSERT_FALSE(png.rgb.empty()) << "the picture must still be written";
    EXPECT_TRUE(png.one_colour());
    EXPECT_TRUE(contains(r.out, "wrote ")) << r.out;
}

// ------------------------------------------------- planar models, face-on

TEST_F(Framing, EdgeOn66GonIsSeenFaceOn) {
    write_file(path("gon66.obj"), star_66_gon_obj());
    const Result r = render("gon66.obj", "--explain");
    expect_drawn(r, read_png(path("out.png")));
    EXPECT_TRUE(contains(r.out, "face-on along x")) << r.out;
    const SceneDescription d = describe_lone_obj(path("gon66.obj"));
    const Scene scene = load_scene(d, nullptr);
    EXPECT_GT(scene.settings.camera.eye.x, 1.0);  // from the + side of x
    RenderStats st;
    shadelab::render(scene, &st);
    EXPECT_GT(st.pixels_covered, 0u);
    EXPECT_EQ(st.triangles_zero_area, 0u);
}

TEST_F(Framing, Gis10GonIsSeenFaceOn) {
    write_file(path("parcel.obj"), gis_10_gon_obj());
    Result r = render("parcel.obj");  // before reading the PNG: arguments are unordered
    expect_drawn(r, read_png(path("out.png")));
    // Unfitted in a scene too (far from the origin: the general rule).
    write_file(path("parcel.scn"), "model parcel.obj\n");
    r = render("parcel.scn");
    expect_drawn(r, read_png(path("out.png")));
    const Scene scene = load_scene(parse_scene_file(path("parcel.scn")), nullptr);
    const Camera& c = scene.settings.camera;
    EXPECT_GT(c.eye.y, c.target.y);  // looking down -Y at the parcel
    EXPECT_EQ(c.eye.x, c.target.x);
    EXPECT_EQ(c.eye.z, c.target.z);
    EXPECT_EQ(c.up, glm::dvec3(0, 0, -1));  // north (-Z) up on screen
}

TEST(FramingCamera, PlanarBoxesAreSeenAlongTheirThinAxis) {
    const auto box = [](glm::dvec3 lo, glm::dvec3 hi) {
        Bounds b;
        b.min = lo, b.max = hi;
        return b;
    };
    for (int k = 0; k < 3; ++k) {
        glm::dvec3 lo(-5.0), hi(5.0);
        lo[k] = 2.0, hi[k] = 2.0 + 0.09;  // 0.9% of the largest extent
        for (UpAxis up : {UpAxis::x, UpAxis::y, UpAxis::z}) {
            const Camera c = auto_camera(box(lo, hi), up);
            const glm::dvec3 back = glm::normalize(c.eye - c.target);
            EXPECT_NEAR(back[k], 1.0, 1e-12) << k;
            EXPECT_GT(glm::length(glm::cross(c.up, back)), 0.99) << "up parallel to the view, axis " << k;
        }
    }
    // 1% and more is not planar; a needle (two thin axes) keeps the usual camera.
    const Camera thick = auto_camera(box({-5, -5, 2}, {5, 5, 2.1}));
    EXPECT_EQ(thick.up, glm::dvec3(0, 1, 0));
    EXPECT_EQ(glm::normalize(thick.eye - thick.target), glm::dvec3(0, 0, 1));
    // Upright for each up axis (not planar): from +Z with +X up, from -Y with +Z up.
    const Camera x_up = auto_camera(box({-5, -5, -5}, {5, 5, 5}), UpAxis::x);
    EXPECT_EQ(x_up.up, glm::dvec3(1, 0, 0));
    EXPECT_GT(x_up.eye.z, 5.0);
    const Camera z_up = auto_camera(box({-5, -5, -5}, {5, 5, 5}), UpAxis::z);
    EXPECT_EQ(z_up.up, glm::dvec3(0, 0, 1));
    EXPECT_LT(z_up.eye.y, -5.0);
    EXPECT_EQ(z_up.eye.x, 0.0);
    EXPECT_EQ(z_up.eye.z, 0.0);
    const Camera needle = auto_camera(box({-5, 0, 0}, {5, 0.01, 0.01}));
    EXPECT_EQ(needle.eye.x, needle.target.x);
    EXPECT_GT(needle.eye.z, needle.target.z);
}

// The default rig follows the camera: for the face-on view its key light
// is on the viewer's side of the plane, up and to the right on screen.
TEST_F(Framing, DefaultLightsFollowTheFaceOnCamera) {
    write_file(path("gon66.obj"), star_66_gon_obj());
    const Scene scene = load_scene(describe_lone_obj(path("gon66.obj")), nullptr);
    const Camera& c = scene.settings.camera;
    ASSERT_EQ(scene.settings.point_lights.size(), 3u);
    const glm::dvec3 back = glm::normalize(c.eye - c.target);
    const glm::dvec3 right = glm::normalize(glm::cross(c.up, back));
    const glm::dvec3 key = glm::dvec3(scene.settings.point_lights[0].position) - c.target;
    EXPECT_GT(glm::dot(key, back), 1.0);
    EXPECT_GT(glm::dot(key, right), 1.0);
    EXPECT_GT(glm::dot(key, glm::normalize(c.up)), 1.0);
}

// ------------------------------------------------------ non-planar models

TEST(FramingCamera, NonPlanarModelsKeepTodaysCamera) {
    // A lone OBJ: exactly the benchmark camera.
    const Scene fitted = load_scene(describe_lone_obj(suzanne), nullptr);
    const Camera bench;
    EXPECT_EQ(fitted.settings.camera.eye, bench.eye);
    EXPECT_EQ(fitted.settings.camera.target, bench.target);
    EXPECT_EQ(fitted.settings.camera.up, bench.up);
    EXPECT_EQ(fitted.settings.camera.near, bench.near);
    // Placed off the origin: from +Z of the centre, +Y up, distance 3r.
    SceneDescription d = parse_scene_text("model " + suzanne + " fit scale 3 translate 5 -2 1\n", "placed.scn");
    const Camera c = load_scene(d, nullptr).settings.camera;
    EXPECT_EQ(c.eye.x, c.target.x);
    EXPECT_EQ(c.eye.y, c.target.y);
    EXPECT_NEAR(c.eye.z - c.target.z, 9.0, 1e-4);
    EXPECT_EQ(c.up, glm::dvec3(0, 1, 0));
    EXPECT_NEAR(c.near, 0.3, 1e-5);
}

// ------------------------------------------------------------- up-axis z

struct ColourRows {
    int count = 0;
    double row_sum = 0;
    int top = 1 << 30;
    double mean_row() const { return count ? row_sum / count : -1; }
};

// The rows of the pixels where channel `c` dominates (twice either other).
ColourRows rows_of(const Png& png, int c) {
    ColourRows out;
    for (int y = 0; y < png.height; ++y)
        for (int x = 0; x < png.width; ++x) {
            const uint8_t* p = png.at(x, y);
            if (p[c] > 2 * p[(c + 1) % 3] && p[c] > 2 * p[(c + 2) % 3] && p[c] > 8) {
                ++out.count;
                out.row_sum += y;
                out.top = std::min(out.top, y);
            }
        }
    return out;
}

TEST_F(Framing, ZUpHouseStandsUprightWithUpAxisZ) {
    write_file(path("house.obj"), house_obj());
    write_file(path("house.mtl"), house_mtl());
    // Y up (the default): seen from straight above, only the roof shows.
    ASSERT_EQ(render("house.obj").status, 0);
    const Png above = read_png(path("out.png"));
    EXPECT_GT(rows_of(above, 1).count, 100);
    EXPECT_EQ(rows_of(above, 0).count, 0) << "the overhanging roof hides the walls from above";
    // Z up: a front view, the roof above the walls.
    const Result r = render("house.obj", "--up-axis z --explain");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(contains(r.out, "automatic, up-axis z")) << r.out;
    const Png front = read_png(path("out.png"));
    const ColourRows walls = rows_of(front, 0), roof = rows_of(front, 1);
    ASSERT_GT(walls.count, 100);
    ASSERT_GT(roof.count, 100);
    EXPECT_LT(roof.mean_row(), walls.mean_row());
    EXPECT_LT(roof.top, walls.top);  // row 0 is the top of the image
    // The scene-file statement does the same, byte for byte.
    write_file(path("house.scn"), "model house.obj fit\nup-axis z\nsize 160 120\n");
    ASSERT_EQ(run("render " + path("house.scn") + " -o " + path("scn.png")).status, 0);
    EXPECT_EQ(read_file(path("scn.png")), read_file(path("out.png")));
}

TEST_F(Framing, UpAxisZLooksFromMinusYAndTurnsTheLights) {
    write_file(path("house.obj"), house_obj());
    write_file(path("house.mtl"), house_mtl());
    SceneDescription d = describe_lone_obj(path("house.obj"));
    d.settings.up_axis = UpAxis::z;
    const Scene scene = load_scene(d, nullptr);
    const Camera& c = scene.settings.camera;
    EXPECT_EQ(c.eye, glm::dvec3(0, -3, 0));
    EXPECT_EQ(c.up, glm::dvec3(0, 0, 1));
    // The key light (3, 3, 3 in the camera's frame): right = +X, up = +Z, towards the viewer = -Y.
    EXPECT_NEAR(scene.settings.point_lights[0].position.x, 3.0f, 1e-5f);
    EXPECT_NEAR(scene.settings.point_lights[0].position.y, -3.0f, 1e-5f);
    EXPECT_NEAR(scene.settings.point_lights[0].position.z, 3.0f, 1e-5f);
}

TEST_F(Framing, UpAxisLeavesAGivenCameraAlone) {
    write_file(path("house.obj"), house_obj());
    write_file(path("house.mtl"), house_mtl());
    write_file(path("a.scn"), "model house.obj fit\ncamera eye 1 2 3 target 0 0 0 up 0 1 0 fov 45 near 0.1 far 100\n");
    write_file(path("b.scn"), read_file(path("a.scn")) + "up-axis z\n");
    ASSERT_EQ(run("render " + path("a.scn") + " --size 80x60 -o " + path("a.png")).status, 0);
    ASSERT_EQ(run("render " + path("b.scn") + " --size 80x60 -o " + path("b.png")).status, 0);
    EXPECT_EQ(read_file(path("a.png")), read_file(path("b.png")));
    const Result r = run("render " + path("b.scn") + " --size 80x60 --explain -o " + path("b.png"));
    EXPECT_TRUE(contains(r.out, "camera       given (up-axis z turns only the automatic camera)")) << r.out;
}

TEST_F(Framing, UpAxisValuesAreChecked) {
    const SceneDescription d = parse_scene_text("model m.obj\nup-axis x\nup-axis z\n", "u.scn");
    EXPECT_EQ(d.settings.up_axis, UpAxis::z);
    EXPECT_EQ(parse_scene_text("model m.obj\n", "u.scn").settings.up_axis, UpAxis::y);
    try {
        parse_scene_text("up-axis w\n", "u.scn");
        ADD_FAILURE() << "up-axis w was accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.line, 1);
        EXPECT_TRUE(contains(e.what(), "'w'")) << e.what();
    }
    write_file(path("sq.obj"), inverted_square_obj());
    const Result r = render("sq.obj", "--up-axis up");
    EXPECT_EQ(r.status, 2);
    EXPECT_TRUE(contains(r.err, "--up-axis")) << r.err;
    EXPECT_TRUE(contains(run("--help").out, "--up-axis"));
}

// ------------------------------------------------------ nothing drawn

TEST_F(Framing, EdgeOnModelIsSaid) {
    write_file(path("gon66.obj"), star_66_gon_obj());
    write_file(path("edge.scn"), "model gon66.obj fit\n" + benchmark_camera_statement);
    const Result r = render("edge.scn");
    expect_nothing_drawn(r, path("edge.scn"), "edge-on", read_png(path("out.png")));
}

TEST_F(Framing, ModelOutsideTheViewIsSaid) {
    write_file(path("house.obj"), house_obj());
    write_file(path("house.mtl"), house_mtl());
    write_file(path("away.scn"), "model house.obj fit\ncamera eye 0 0 3 target 0 0 6 up 0 1 0 fov 45 near 0.1 far 100\n");
    const Result r = render("away.scn");
    expect_nothing_drawn(r, path("away.scn"), "outside the view", read_png(path("out.png")));
}

TEST_F(Framing, EveryTriangleCulledIsSaid) {
    write_file(path("sq.obj"), inverted_square_obj());
    Result r = render("sq.obj");  // without --cull the back face is drawn
    expect_drawn(r, read_png(path("out.png")));
    r = render("sq.obj", "--cull");
    expect_nothing_drawn(r, path("sq.obj"), "culled", read_png(path("out.png")));
    // --quiet leaves the warning out, not the picture.
    const Result quiet = run("render " + path("sq.obj") + " --cull --quiet --size 16x12 -o " + path("q.png"));
    EXPECT_EQ(quiet.status, 0);
    EXPECT_EQ(quiet.err, "");
    EXPECT_TRUE(fs::exists(path("q.png")));
}

// The loader refuses a model without faces (an error, exit 1), so an
// empty mesh reaches the renderer only from a library caller.
TEST(FramingNothingDrawn, EmptySceneIsSaid) {
    Scene scene;
    add_default_lights(scene.settings);
    scene.settings.width = 32, scene.settings.height = 24;
    RenderStats st;
    shadelab::render(scene, &st);
    EXPECT_EQ(st.pixels_covered, 0u);
    EXPECT_EQ(nothing_drawn(st), "nothing drawn: the scene has no triangles");
}

TEST(FramingNothingDrawn, ReasonsFromTheCounts) {
    RenderStats s;
    s.triangles = 10;
    s.pixels_covered = 5;
    EXPECT_EQ(nothing_drawn(s), "");
    s.pixels_covered = 0;
    EXPECT_TRUE(contains(nothing_drawn(s), "too small")) << nothing_drawn(s);
    s.triangles_outside = 10;
    EXPECT_TRUE(contains(nothing_drawn(s), "outside the view (all 10 triangles)")) << nothing_drawn(s);
    s.triangles_outside = 0, s.triangles_culled = 10;
    EXPECT_TRUE(contains(nothing_drawn(s), "culled")) << nothing_drawn(s);
    s.triangles_culled = 0, s.triangles_zero_area = 10;
    EXPECT_TRUE(contains(nothing_drawn(s), "edge-on")) << nothing_drawn(s);
    s.triangles_zero_area = 4, s.triangles_outside = 3, s.triangles_culled = 2;
    EXPECT_EQ(nothing_drawn(s),
              "nothing drawn: of 10 triangles, 4 have zero area on screen (seen edge-on), 3 lie outside the view, "
              "2 were culled as back faces (--cull) and 1 covers no pixel centre (too small)");
}

}  // namespace
}  // namespace shadelab
