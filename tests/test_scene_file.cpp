// Tests of the `.scn` parser (scene_file.cpp) and of scene completion
// (scene.cpp): labels, default lights, automatic camera, load_scene.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/error.hpp"
#include "shadelab/scene.hpp"
#include "shadelab/scene_file.hpp"
#include "scene/area_light.hpp"

namespace {

using namespace shadelab;
namespace fs = std::filesystem;

const std::string suzanne = "../shared/models/suzanne/suzanne.obj";

SceneDescription parse(const std::string& text) { return parse_scene_text(text, "file.scn"); }

// The InputError of parsing `text`; fails the test when nothing is thrown.
InputError parse_error(const std::string& text) {
    try {
        parse(text);
    } catch (const InputError& e) {
        return e;
    }
    ADD_FAILURE() << "no error for: " << text;
    return InputError("", 0, "");
}

// `bad` on line 3 (after a comment and a valid statement) must fail with
// "file.scn:3:" and a message containing `needle`.
void expect_bad(const std::string& bad, const std::string& needle) {
    SCOPED_TRACE(bad);
    const InputError e = parse_error("# a scene\nsize 64 48\n" + bad + "\nbackground 0 0 0\n");
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("file.scn:3: ", 0), 0u) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(e.file, "file.scn");
    EXPECT_EQ(e.line, 3);
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message must be one line";
}

void expect_vec_eq(const glm::dvec3& a, const glm::dvec3& b) {
    EXPECT_DOUBLE_EQ(a.x, b.x);
    EXPECT_DOUBLE_EQ(a.y, b.y);
    EXPECT_DOUBLE_EQ(a.z, b.z);
}

void expect_camera_eq(const Camera& a, const Camera& b) {
    EXPECT_EQ(a.eye, b.eye);
    EXPECT_EQ(a.target, b.target);
    EXPECT_EQ(a.up, b.up);
    EXPECT_EQ(a.fov_deg, b.fov_deg);
    EXPECT_EQ(a.near, b.near);
    EXPECT_EQ(a.far, b.far);
}

// ---------------------------------------------------------------------------
// Parsing values

TEST(SceneFile, DefaultsWhenAbsent) {
    const SceneDescription d = parse("");
    const RenderSettings def;
    EXPECT_EQ(d.settings.width, 800);
    EXPECT_EQ(d.settings.height, 600);
    EXPECT_EQ(d.settings.background, def.background);
    expect_camera_eq(d.settings.camera, Camera{});
    EXPECT_FALSE(d.settings.camera_given);
    EXPECT_EQ(d.settings.ambient, def.ambient);
    EXPECT_TRUE(d.settings.point_lights.empty());
    EXPECT_TRUE(d.settings.directional_lights.empty());
    EXPECT_FALSE(d.settings.lights_given);
    EXPECT_EQ(d.settings.shading, Shading::phong);
    EXPECT_EQ(d.settings.reflection, Reflection::blinn);
    EXPECT_FALSE(d.settings.cull);
    EXPECT_FALSE(d.settings.two_sided);
    EXPECT_FALSE(d.settings.srgb);
    EXPECT_EQ(d.settings.threads, 0);
    EXPECT_TRUE(d.models.empty());
    EXPECT_EQ(d.source_file, "file.scn");
}

TEST(SceneFile, EveryStatementWithItsValues) {
    const SceneDescription d = parse(
        "size 320 200\n"
        "background 0.1 0.2 0.3\n"
        "camera eye 1 2 5 target 0 0.5 0 up 0 1 0 fov 60 near 0.5 far 50\n"
        "model a.obj\n"
        "ambient 0.05 0.06 0.07\n"
        "light point position 1 2 3 intensity 4 5 6\n"
        "light directional direction 0 0 -2 radiance 0.5 0.25 1\n"
        "shading gouraud\n"
        "reflection phong\n"
        "cull on\n"
        "two-sided on\n"
        "srgb on\n"
        "threads 3\n");
    const RenderSettings& s = d.settings;
    EXPECT_EQ(s.width, 320);
    EXPECT_EQ(s.height, 200);
    EXPECT_EQ(s.background, glm::vec3(0.1f, 0.2f, 0.3f));
    EXPECT_TRUE(s.camera_given);
    expect_vec_eq(s.camera.eye, {1, 2, 5});
    expect_vec_eq(s.camera.target, {0, 0.5, 0});
    expect_vec_eq(s.camera.up, {0, 1, 0});
    EXPECT_EQ(s.camera.fov_deg, 60.0);
    EXPECT_EQ(s.camera.near, 0.5);
    EXPECT_EQ(s.camera.far, 50.0);
    ASSERT_EQ(d.models.size(), 1u);
    EXPECT_EQ(d.models[0].path, "a.obj");
    EXPECT_FALSE(d.models[0].placement.fit);
    EXPECT_EQ(d.models[0].placement.transform, glm::dmat4(1.0));
    EXPECT_EQ(d.models[0].source_file, "file.scn");
    EXPECT_EQ(d.models[0].source_line, 4);
    EXPECT_EQ(s.ambient, glm::vec3(0.05f, 0.06f, 0.07f));
    ASSERT_EQ(s.point_lights.size(), 1u);
    EXPECT_EQ(s.point_lights[0].position, glm::vec3(1, 2, 3));
    EXPECT_EQ(s.point_lights[0].intensity, glm::vec3(4, 5, 6));
    ASSERT_EQ(s.directional_lights.size(), 1u);
    EXPECT_EQ(s.directional_lights[0].direction, glm::vec3(0, 0, -1));  // stored unit length
    EXPECT_EQ(s.directional_lights[0].radiance, glm::vec3(0.5f, 0.25f, 1.0f));
    EXPECT_TRUE(s.lights_given);
    EXPECT_EQ(s.shading, Shading::gouraud);
    EXPECT_EQ(s.reflection, Reflection::phong);
    EXPECT_TRUE(s.cull);
    EXPECT_TRUE(s.two_sided);
    EXPECT_TRUE(s.srgb);
    EXPECT_EQ(s.threads, 3);
}

TEST(SceneFile, OffSwitchesAndLaterStatementsWin) {
    const SceneDescription d = parse(
        "cull on\ncull off\ntwo-sided off\nsrgb off\nshading flat\nthreads 0\nsize 1 1\n"
        "size 16384 2\nreflection blinn\n");
    EXPECT_FALSE(d.settings.cull);
    EXPECT_FALSE(d.settings.two_sided);
    EXPECT_FALSE(d.settings.srgb);
    EXPECT_EQ(d.settings.shading, Shading::flat);
    EXPECT_EQ(d.settings.reflection, Reflection::blinn);
    EXPECT_EQ(d.settings.threads, 0);
    EXPECT_EQ(d.settings.width, 16384);
    EXPECT_EQ(d.settings.height, 2);
}

TEST(SceneFile, NumberForms) {
    const SceneDescription d = parse("background .5 +0.25 1e-1\nambient 0 -0 2E0\n");
    EXPECT_EQ(d.settings.background, glm::vec3(0.5f, 0.25f, 0.1f));
    EXPECT_EQ(d.settings.ambient, glm::vec3(0.0f, 0.0f, 2.0f));
}

TEST(SceneFile, CommentsBlankLinesAndCrlf) {
    const SceneDescription d = parse_scene_text(
        "\xEF\xBB\xBF# leading comment\r\n"
        "\r\n"
        "   \t  \r\n"
        "size 10 20 # trailing comment\r\n"
        "background 1 1 1#no space before the comment\r\n"
        "\t shading   flat\t\r\n"
        "# cull on\r\n"
        "srgb on",  // no final newline
        "x/file.scn");
    EXPECT_EQ(d.settings.width, 10);
    EXPECT_EQ(d.settings.height, 20);
    EXPECT_EQ(d.settings.background, glm::vec3(1.0f));
    EXPECT_EQ(d.settings.shading, Shading::flat);
    EXPECT_FALSE(d.settings.cull);
    EXPECT_TRUE(d.settings.srgb);
}

TEST(SceneFile, LineNumbersCountBlankAndCommentLinesAndCrlf) {
    try {
        parse_scene_text("# one\r\n\r\nsize 1 1\r\n\r\nbogus\r\n", "dir/s.scn");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), "dir/s.scn:5: unknown statement 'bogus' (expected one of: size "
                                         "background camera model ambient light shading reflection "
                                         "cull two-sided srgb threads shadows max-depth fresnel normalized "
                                         "light-samples interp aa filter anisotropy up-axis subsurface "
                                         "subsurface-samples)");
    }
}

// ---------------------------------------------------------------------------
// Models: paths and placement

TEST(SceneFile, ModelPathsResolveAgainstTheSceneFolder) {
    const SceneDescription d = parse_scene_text(
        "model a.obj\nmodel sub/b.obj\nmodel ../c.obj\nmodel /abs/d.obj\nmodel \"with space/e f.obj\" fit\n",
        "scenes/demo/s.scn");
    ASSERT_EQ(d.models.size(), 5u);
    EXPECT_EQ(d.models[0].path, "scenes/demo/a.obj");
    EXPECT_EQ(d.models[1].path, "scenes/demo/sub/b.obj");
    EXPECT_EQ(d.models[2].path, "scenes/demo/../c.obj");
    EXPECT_EQ(d.models[3].path, "/abs/d.obj");
    EXPECT_EQ(d.models[4].path, "scenes/demo/with space/e f.obj");
    EXPECT_TRUE(d.models[4].placement.fit);
    EXPECT_EQ(d.models[4].source_line, 5);
    // A scene file in the working folder: paths stay relative to it.
    EXPECT_EQ(parse_scene_text("model a.obj", "s.scn").models[0].path, "a.obj");
}

TEST(SceneFile, ModelTransformsApplyInWrittenOrder) {
    const SceneDescription d = parse(
        "model a.obj translate 1 0 0 scale 2\n"
        "model a.obj scale 2 translate 1 0 0\n"
        "model a.obj fit rotate 90 0 0 1 translate 0 0 -1\n"
        "model a.obj scale 2 scale 3 fit fit\n");
    ASSERT_EQ(d.models.size(), 4u);
    const glm::dvec4 p(1.0, 0.0, 0.0, 1.0);
    // translate then scale: (1+1)*2 = 4; scale then translate: 1*2+1 = 3.
    const glm::dvec4 a = d.models[0].placement.transform * p;
    const glm::dvec4 b = d.models[1].placement.transform * p;
    EXPECT_DOUBLE_EQ(a.x, 4.0);
    EXPECT_DOUBLE_EQ(b.x, 3.0);
    EXPECT_NE(d.models[0].placement.transform, d.models[1].placement.transform);
    // Rotation by +90 degrees about +Z (right hand) takes +X to +Y, then the translation.
    EXPECT_TRUE(d.models[2].placement.fit);
    const glm::dvec4 c = d.models[2].placement.transform * p;
    EXPECT_NEAR(c.x, 0.0, 1e-12);
    EXPECT_NEAR(c.y, 1.0, 1e-12);
    EXPECT_NEAR(c.z, -1.0, 1e-12);
    // Repeated options compose; fit is a flag (and happens first, in load_obj).
    EXPECT_TRUE(d.models[3].placement.fit);
    EXPECT_DOUBLE_EQ((d.models[3].placement.transform * p).x, 6.0);
    EXPECT_FALSE(d.models[0].placement.fit);
}

TEST(SceneFile, RotateAxisIsNormalised) {
    // 1e-150: tiny, but its squared length 1e-300 is still a normal double.
    const SceneDescription d = parse("model a.obj rotate 90 0 0 5\nmodel a.obj rotate 90 0 0 1e-150\n");
    for (const ModelRef& m : d.models) {
        const glm::dvec4 c = m.placement.transform * glm::dvec4(1, 0, 0, 1);
        EXPECT_NEAR(c.x, 0.0, 1e-12);
        EXPECT_NEAR(c.y, 1.0, 1e-12);
    }
}

// ---------------------------------------------------------------------------
// Errors: each with file:line and the offending token

TEST(SceneFileErrors, UnknownStatement) {
    expect_bad("lihgt point position 0 0 0 intensity 1 1 1", "unknown statement 'lihgt' (did you mean 'light'?)");
    expect_bad("Size 1 1", "unknown statement 'Size'");
    expect_bad("frobnicate", "unknown statement 'frobnicate'");
}

TEST(SceneFileErrors, Size) {
    expect_bad("size 0 10", "size: expected an integer in 1..16384 (max_image_side) after 'size', got '0'");
    expect_bad("size 10 20000", "got '20000'");
    expect_bad("size 10 20000", "16384");
    expect_bad("size -5 10", "got '-5'");
    expect_bad("size 10.5 10", "got '10.5'");
    expect_bad("size 10", "after '10', got end of line");
    expect_bad("size 10 10 10", "size: unexpected extra token '10'");
    expect_bad("size 99999999999999999999999 1", "got '99999999999999999999999'");
}

TEST(SceneFileErrors, NumbersMustBeFiniteAndWhole) {
    expect_bad("background nan 0 0", "background: expected a finite number after 'background', got 'nan'");
    expect_bad("background 0 inf 0", "expected a finite number after '0', got 'inf'");
    expect_bad("background 0 0 -inf", "got '-inf'");
    expect_bad("ambient 1e39 0 0", "got '1e39' (out of range");  // beyond float range
    expect_bad("background 1.0abc 0 0", "expected a number after 'background', got '1.0abc'");
    expect_bad("background 0x10 0 0", "got '0x10'");
    expect_bad("background 1 2", "expected a number >= 0 after '2', got end of line");
    expect_bad("background 1 2 3 4", "unexpected extra token '4'");
    expect_bad("camera eye 0 0 nan target 0 0 0 up 0 1 0 fov 45 near 0.1 far 100", "got 'nan'");
}

TEST(SceneFileErrors, NumbersOutOfRangeSayOutOfRange) {
    // Well-formed numbers beyond double range (from_chars: out of range) or
    // beyond float range are "out of range", not "not a number".
    for (const char* n : {"1e-400", "-1e-400", "1e400", "1e39", "-3.5e38"}) {
        expect_bad("background 0 " + std::string(n) + " 0",
                   "background: expected a number after '0', got '" + std::string(n) + "' (out of range");
    }
    expect_bad("model a.obj scale 1e-400", "after 'scale', got '1e-400' (out of range");
    // Malformed tokens keep their message.
    expect_bad("background 0 1e-400x 0", "expected a number after '0', got '1e-400x'");
    expect_bad("background 0 1e 0", "expected a number after '0', got '1e'");
    // Subnormal and float-range numbers are accepted.
    EXPECT_EQ(parse("ambient 1e-310 3.4e38 0\n").settings.ambient.y, 3.4e38f);
}

TEST(SceneFileErrors, VectorsTooSmallToNormalise) {
    // Nonzero, but |v|^2 underflows: not "overflows", not "nonzero vector".
    expect_bad("model a.obj rotate 90 0 0 1e-320", "model: rotate axis is too small to normalise");
    expect_bad("model a.obj rotate 90 1e-160 0 0", "rotate axis is too small to normalise");
    expect_bad("light directional direction 0 1e-200 0 radiance 1 1 1", "light: direction is too small to normalise");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1e-300 0 fov 45 near 0.1 far 100",
               "camera: up is too small to normalise");
    expect_bad("camera eye 0 0 1e-200 target 0 0 0 up 0 1 0 fov 45 near 0.1 far 100",
               "camera: the view direction (target - eye) is too small to normalise");
    const InputError e = parse_error("model a.obj rotate 90 0 0 1e-320\n");
    EXPECT_EQ(std::string(e.what()).find("overflow"), std::string::npos) << e.what();
}

TEST(SceneFileErrors, ColoursMustNotBeNegative) {
    expect_bad("background -0.1 0 0", "background: expected a number >= 0 after 'background', got '-0.1'");
    expect_bad("ambient 0 -1 0", "ambient: expected a number >= 0");
    expect_bad("light point position 0 0 0 intensity 1 1 -1", "light: expected a number >= 0 after '1', got '-1'");
    expect_bad("light directional direction 0 0 -1 radiance -1 1 1", "got '-1'");
}

TEST(SceneFileErrors, Camera) {
    const std::string tail = " up 0 1 0 fov 45 near 0.1 far 100";
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov abc near 0.1 far 100",
               "camera: expected a number after 'fov', got 'abc'");
    expect_bad("camera eye 0 0 3 at 0 0 0" + tail, "camera: expected 'target' after '3', got 'at'");
    expect_bad("camera 0 0 3", "camera: expected 'eye' after 'camera', got '0'");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 far 100 near 0.1", "expected 'near' after '45', got 'far'");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 near 0.1", "expected 'far' after '0.1', got end of line");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 0 near 0.1 far 100", "(0, 180) after 'fov', got '0'");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 180 near 0.1 far 100", "got '180'");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov -5 near 0.1 far 100", "got '-5'");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 near 0 far 100", "after 'near', got '0'");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 near 10 far 1", "far must be greater than near");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 1 0 fov 45 near 1 far 1", "far must be greater than near");
    expect_bad("camera eye 1 2 3 target 1 2 3" + tail, "eye and target must differ");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 0 0 fov 45 near 0.1 far 100", "up must be a nonzero vector");
    expect_bad("camera eye 0 0 3 target 0 0 0 up 0 0 -2 fov 45 near 0.1 far 100", "up must not be parallel");
    expect_bad("camera eye 0 0 3 target 0 0 0" + tail + " extra", "unexpected extra token 'extra'");
}

TEST(SceneFileErrors, Model) {
    expect_bad("model", "model: expected a model path after 'model', got end of line");
    expect_bad("model a.obj spin 3", "model: unknown option 'spin'");
    expect_bad("model a.obj scale 0", "model: expected a nonzero number after 'scale', got '0'");
    expect_bad("model a.obj scale abc", "expected a number after 'scale', got 'abc'");
    expect_bad("model a.obj scale inf", "expected a finite number after 'scale', got 'inf'");
    expect_bad("model a.obj translate 1 2", "expected a number after '2', got end of line");
    expect_bad("model a.obj translate 1 2 fit", "got 'fit'");
    expect_bad("model a.obj rotate 30 0 0 0", "rotate axis must be a nonzero vector");
    expect_bad("model a.obj rotate nan 0 0 1", "got 'nan'");
    expect_bad("model \"a b.obj", "unterminated quote in '\"a b.obj'");
    expect_bad("model \"\" fit", "the model path is empty");
    expect_bad("model a.obj scale 1e38 scale 1e38 scale 1e38 scale 1e38 scale 1e38 scale 1e38 scale 1e38 scale 1e38 "
               "scale 1e38",
               "the transform overflows");
}

TEST(SceneFileErrors, Lights) {
    expect_bad("light spot position 0 0 0",
               "light: expected 'point', 'directional', 'rect' or 'disk' after 'light', got 'spot'");
    expect_bad("light", "expected 'point', 'directional', 'rect' or 'disk' after 'light', got end of line");
    expect_bad("light point 0 0 0 intensity 1 1 1", "expected 'position' after 'point', got '0'");
    expect_bad("light point position 0 0 0 1 1 1", "expected 'intensity' after '0', got '1'");
    expect_bad("light point position 0 0 0 intensity 1 1 1 2", "unknown option '2' (expected 'shadows')");
    expect_bad("light directional direction 0 0 0 radiance 1 1 1", "direction must be a nonzero vector");
    expect_bad("light directional position 0 0 1 radiance 1 1 1", "expected 'direction' after 'directional'");
    expect_bad("light directional direction 0 0 1 intensity 1 1 1", "expected 'radiance' after '1', got 'intensity'");
}

TEST(SceneFileErrors, ModesSwitchesAndThreads) {
    expect_bad("shading toon", "shading: unknown mode 'toon' (expected 'flat', 'gouraud' or 'phong')");
    expect_bad("shading", "got end of line");
    expect_bad("shading flat phong", "unexpected extra token 'phong'");
    expect_bad("reflection cook", "reflection: unknown model 'cook' (expected 'phong' or 'blinn')");
    expect_bad("cull yes", "cull: expected 'on' or 'off' after 'cull', got 'yes'");
    expect_bad("two-sided 1", "two-sided: expected 'on' or 'off'");
    expect_bad("srgb", "srgb: expected 'on' or 'off' after 'srgb', got end of line");
    expect_bad("srgb on off", "unexpected extra token 'off'");
    expect_bad("threads -1", "threads: expected an integer in 0..1024 (0 = every core) after 'threads', got '-1'");
    expect_bad("threads 1.5", "got '1.5'");
    expect_bad("threads +-5", "got '+-5'");
    expect_bad("threads 0x10", "got '0x10'");
    expect_bad("threads 99999", "got '99999'");
    expect_bad("threads", "got end of line");
}

TEST(SceneFileErrors, ControlBytesAreEscapedInMessages) {
    expect_bad(std::string("size \x01 2"), "control byte '\\x01' at column 6");
    const std::string long_token(200, 'z');
    const InputError e = parse_error("size " + long_token + " 1");
    EXPECT_LT(std::string(e.what()).size(), 150u);
}

TEST(SceneFileErrors, ControlBytesAreRejected) {
    // A NUL inside a model path would open the path cut at the NUL.
    static const char raw[] = "size 8 8\nmodel s.obj\0junk\n";
    const std::string nul(raw, sizeof raw - 1);
    try {
        parse_scene_text(nul, "nul.scn");
        ADD_FAILURE() << "no error for a NUL byte";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), "nul.scn:2: control byte '\\x00' at column 12 (only tab and CR are allowed)");
    }
    for (const char c : {'\x01', '\x0b', '\x0c', '\x1b', '\x7f'}) {
        expect_bad("model a" + std::string(1, c) + "b.obj", "control byte");
        expect_bad("# a comment" + std::string(1, c), "control byte");  // in a comment too
    }
    // Tab separates tokens; CR is tolerated (CRLF, or before a comment).
    const SceneDescription d = parse("size\t8\t4\r\nshading\tflat \r# note\r\n");
    EXPECT_EQ(d.settings.width, 8);
    EXPECT_EQ(d.settings.shading, Shading::flat);
    // Bytes >= 0x80 (UTF-8 in paths) are not control bytes.
    EXPECT_EQ(parse("model \xc3\xa9.obj\n").models.at(0).path, "\xc3\xa9.obj");
}

TEST(SceneFileErrors, NotARegularFile) {
    const fs::path dir = fs::temp_directory_path() / ("shadelab_scene_special_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    const auto expect_not_regular = [](const std::string& path) {
        try {
            parse_scene_file(path);
            ADD_FAILURE() << "no error for " << path;
        } catch (const InputError& e) {
            EXPECT_EQ(e.file, path);
            EXPECT_EQ(e.line, 0);
            EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
        }
    };
    // A symlink to a device is followed and the device rejected (the
    // review's /dev/zero took the same path; /dev/null is used here so
    // that a regression fails at once instead of filling the memory).
    fs::create_symlink("/dev/null", dir / "null.scn");
    expect_not_regular((dir / "null.scn").string());
    expect_not_regular("/dev/null");
    expect_not_regular(dir.string());  // a folder
    // A FIFO with no writer: rejected, not waited on. In a child process
    // with an alarm, so that a regression fails instead of hanging.
    const fs::path fifo = dir / "fifo.scn";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_EXIT(
        {
            ::alarm(5);
            try {
                parse_scene_file(fifo.string());
            } catch (const InputError& e) {
                std::_Exit(e.line == 0 && std::string(e.what()).find("not a regular file") != std::string::npos ? 0 : 3);
            }
            std::_Exit(4);
        },
        ::testing::ExitedWithCode(0), "");
    // A symlink to a regular scene file is followed.
    {
        std::ofstream out(dir / "real.scn", std::ios::binary);
        out << "size 8 4\n";
    }
    fs::create_symlink("real.scn", dir / "link.scn");
    EXPECT_EQ(parse_scene_file((dir / "link.scn").string()).settings.width, 8);
    fs::remove_all(dir);
}

TEST(SceneFileErrors, MissingFile) {
    try {
        parse_scene_file("no/such/scene.scn");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()), "no/such/scene.scn: cannot open scene file");
        EXPECT_EQ(e.line, 0);
    }
    EXPECT_THROW(parse_scene_file("tests"), InputError);  // a folder
}

TEST(SceneFile, ReadsAFileAndResolvesAgainstItsFolder) {
    const fs::path dir = fs::temp_directory_path() / ("shadelab_scene_test_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / "s.scn";
    {
        std::ofstream out(file, std::ios::binary);
        out << "size 8 4\r\nmodel m.obj fit\r\nbogus\r\n";
    }
    try {
        parse_scene_file(file.string());
        ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.file, file.string());
        EXPECT_EQ(e.line, 3);
    }
    {
        std::ofstream out(file, std::ios::binary | std::ios::trunc);
        out << "size 8 4\r\nmodel m.obj fit\r\n";
    }
    const SceneDescription d = parse_scene_file(file.string());
    EXPECT_EQ(d.settings.width, 8);
    ASSERT_EQ(d.models.size(), 1u);
    EXPECT_EQ(d.models[0].path, (dir / "m.obj").string());
    EXPECT_EQ(d.source_file, file.string());
    fs::remove_all(dir);
}

// ---------------------------------------------------------------------------
// The CLI's entry points

TEST(SceneFile, ApplyStatementAndClearLights) {
    SceneDescription d = parse("light point position 0 0 0 intensity 1 1 1\n"
                               "light directional direction 0 -1 0 radiance 1 1 1\n");
    ASSERT_EQ(d.settings.point_lights.size(), 1u);
    clear_lights(d.settings);
    EXPECT_TRUE(d.settings.point_lights.empty());
    EXPECT_TRUE(d.settings.directional_lights.empty());
    EXPECT_TRUE(d.settings.lights_given);  // left for the caller
    apply_statement(d, "light point position 5 5 5 intensity 2 2 2", "--light", 0, "");
    ASSERT_EQ(d.settings.point_lights.size(), 1u);
    EXPECT_EQ(d.settings.point_lights[0].position, glm::vec3(5.0f));
    apply_statement(d, "model x.obj", "--model", 0, "base");
    EXPECT_EQ(d.models.back().path, (fs::path("base") / "x.obj").string());
    apply_statement(d, "   # only a comment", "--x", 0, "");  // a no-op
    try {
        apply_statement(d, "shading wobbly", "--shading", 0, "");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "--shading: shading: unknown mode 'wobbly' (expected 'flat', 'gouraud' or 'phong')");
    }
}

TEST(SceneFile, DescribeLoneObj) {
    const SceneDescription d = describe_lone_obj("models/x.obj");
    ASSERT_EQ(d.models.size(), 1u);
    EXPECT_EQ(d.models[0].path, "models/x.obj");
    EXPECT_TRUE(d.models[0].placement.fit);
    EXPECT_EQ(d.models[0].placement.transform, glm::dmat4(1.0));
    EXPECT_FALSE(d.settings.camera_given);
    EXPECT_FALSE(d.settings.lights_given);
    EXPECT_TRUE(d.settings.point_lights.empty());
    EXPECT_TRUE(d.settings.directional_lights.empty());
}

// ---------------------------------------------------------------------------
// scene.cpp

TEST(Scene, LabelsRoundTrip) {
    for (Shading s : {Shading::flat, Shading::gouraud, Shading::phong}) EXPECT_EQ(parse_shading(label(s)), s);
    for (Reflection r : {Reflection::phong, Reflection::blinn}) EXPECT_EQ(parse_reflection(label(r)), r);
    EXPECT_EQ(label(Shading::gouraud), "gouraud");
    EXPECT_EQ(label(Reflection::blinn), "blinn");
    EXPECT_FALSE(parse_shading("Phong").has_value());
    EXPECT_FALSE(parse_shading("").has_value());
    EXPECT_FALSE(parse_reflection("blinn ").has_value());
}

Bounds box(glm::dvec3 lo, glm::dvec3 hi) {
    Bounds b;
    b.min = lo;
    b.max = hi;
    return b;
}

TEST(Scene, AutoCameraForUnitBoundsIsTheBenchmarkCamera) {
    Camera bench;
    bench.eye = {0, 0, 3};
    bench.target = {0, 0, 0};
    bench.up = {0, 1, 0};
    bench.fov_deg = 45;
    bench.near = 0.1;
    bench.far = 100;
    expect_camera_eq(auto_camera(box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5})), bench);  // unit cube
    expect_camera_eq(auto_camera(box({-0.1, 0.2, -0.3}, {0.4, 0.5, 0.1})), bench);   // inside the unit sphere
    expect_camera_eq(auto_camera(Bounds{}), bench);                                 // empty
    // A tiny model near the origin is not zoomed in on: the unit sphere is the frame.
    expect_camera_eq(auto_camera(box({-0.001, -0.002, 0}, {0.003, 0.001, 0.0005})), bench);
    // Just outside the unit sphere: framed by the general rule, close to the benchmark.
    const Camera c = auto_camera(box({-0.6, -0.6, -0.6}, {0.6, 0.6, 0.6}));
    EXPECT_NEAR(c.eye.z, 3 * 0.6 * std::sqrt(3.0), 1e-12);
    EXPECT_NEAR(c.near, 0.1 * 0.6 * std::sqrt(3.0), 1e-12);
}

// Every corner of `b` must be inside the camera's vertical half-angle and
// between near and far.
void expect_frames(const Camera& c, const Bounds& b) {
    const glm::dvec3 fwd = glm::normalize(c.target - c.eye);
    const double half = glm::radians(c.fov_deg / 2.0);
    for (int i = 0; i < 8; ++i) {
        const glm::dvec3 p{(i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z};
        const glm::dvec3 v = p - c.eye;
        const double depth = glm::dot(v, fwd);
        EXPECT_GT(depth, c.near);
        EXPECT_LT(depth, c.far);
        EXPECT_LT(std::acos(std::clamp(depth / glm::length(v), -1.0, 1.0)), half);
    }
}

TEST(Scene, AutoCameraFramesOtherBounds) {
    for (const Bounds& b : {box({-1, -1, -1}, {1, 1, 1}), box({100, 200, -50}, {130, 260, -10}),
                            box({1.999, -0.002, 0}, {2.003, 0.001, 0.0005}) /* tiny, off-centre */,
                            box({5, 5, 5}, {5, 5, 5}) /* a single point */, box({-1e6, -1, -1}, {1e6, 1, 1})}) {
        const Camera c = auto_camera(b);
        EXPECT_EQ(c.fov_deg, 45.0);
        EXPECT_EQ(c.up, glm::dvec3(0, 1, 0));
        const glm::dvec3 centre = 0.5 * (b.min + b.max);
        EXPECT_EQ(c.eye.x, centre.x);
        EXPECT_EQ(c.eye.y, centre.y);
        EXPECT_GT(c.eye.z, b.max.z);  // seen from +Z
        EXPECT_GT(c.near, 0.0);
        EXPECT_LE(c.far / c.near, 1000.0 * (1 + 1e-12));
        if (b.min != b.max) expect_frames(c, b);
    }
}

TEST(Scene, DefaultLightsForTheBenchmarkCamera) {
    RenderSettings s;
    s.point_lights.push_back({});  // replaced, not appended to
    s.directional_lights.push_back({});
    add_default_lights(s);
    ASSERT_EQ(s.point_lights.size(), 3u);
    EXPECT_TRUE(s.directional_lights.empty());
    EXPECT_FALSE(s.lights_given);
    EXPECT_EQ(s.point_lights[0].position, glm::vec3(3, 3, 3));
    EXPECT_EQ(s.point_lights[0].intensity, glm::vec3(14, 13, 12));
    EXPECT_EQ(s.point_lights[1].position, glm::vec3(-4, 1, 2));
    EXPECT_EQ(s.point_lights[1].intensity, glm::vec3(3, 4, 6));
    EXPECT_LT(s.point_lights[2].position.z, 0.0f);  // the rim is behind the model
    EXPECT_GT(s.point_lights[2].position.y, 0.0f);  // and above it
    add_default_lights(s);
    EXPECT_EQ(s.point_lights.size(), 3u);
}

TEST(Scene, DefaultLightsFollowTheCamera) {
    RenderSettings bench, moved;
    add_default_lights(bench);
    // Seen from +X at ten times the distance, around (1, 2, 3).
    moved.camera.eye = {31, 2, 3};
    moved.camera.target = {1, 2, 3};
    add_default_lights(moved);
    ASSERT_EQ(moved.point_lights.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
        const glm::dvec3 pb = glm::dvec3(bench.point_lights[i].position);
        const glm::dvec3 pm = glm::dvec3(moved.point_lights[i].position) - moved.camera.target;
        // Camera frame: right = -Z, up = +Y, back = +X; ten times the offsets.
        EXPECT_NEAR(pm.x, 10 * pb.z, 1e-4);
        EXPECT_NEAR(pm.y, 10 * pb.y, 1e-4);
        EXPECT_NEAR(pm.z, -10 * pb.x, 1e-4);
        // Same irradiance at the target (inverse square).
        const double eb = bench.point_lights[i].intensity.x / glm::dot(pb, pb);
        const double em = moved.point_lights[i].intensity.x / glm::dot(pm, pm);
        EXPECT_NEAR(em, eb, 1e-6 * eb);
    }
}

TEST(Scene, LoadSceneWithoutModelsNamesTheSceneFile) {
    const SceneDescription d = parse_scene_text("size 10 10\n", "empty.scn");
    try {
        load_scene(d, nullptr);
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_EQ(e.file, "empty.scn");
        EXPECT_NE(std::string(e.what()).find("no models"), std::string::npos);
    }
}

TEST(Scene, LoadSceneMissingModelNamesTheSceneLine) {
    const SceneDescription d = parse_scene_text("size 10 10\n\nmodel missing.obj fit\n", "dir/s.scn");
    try {
        load_scene(d, nullptr);
        FAIL() << "no error";
    } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_EQ(what.rfind("dir/s.scn:3: model: ", 0), 0u) << what;
        EXPECT_NE(what.find("missing.obj"), std::string::npos) << what;
    }
}

TEST(Scene, LoadSceneFittedSuzanneGetsTheBenchmarkCameraAndRig) {
    const SceneDescription d = parse_scene_text("size 64 48\nmodel " + suzanne + " fit\n", "suzanne.scn");
    ASSERT_EQ(d.models[0].path, suzanne);  // "suzanne.scn" is in the working folder
    std::vector<std::string> warnings;
    const Scene s = load_scene(d, &warnings);
    EXPECT_EQ(s.mesh.triangles.size(), 968u);
    EXPECT_EQ(s.settings.width, 64);
    expect_camera_eq(s.settings.camera, Camera{});
    EXPECT_FALSE(s.settings.camera_given);
    ASSERT_EQ(s.settings.point_lights.size(), 3u);
    EXPECT_EQ(s.settings.point_lights[0].position, glm::vec3(3, 3, 3));
    // Fit: every vertex within the unit sphere, one on it.
    double r = 0;
    for (const glm::vec3& p : s.mesh.positions) r = std::max(r, glm::length(glm::dvec3(p)));
    EXPECT_NEAR(r, 1.0, 1e-5);

    // The lone-OBJ path gives the same.
    const Scene lone = load_scene(describe_lone_obj(suzanne), nullptr);
    expect_camera_eq(lone.settings.camera, Camera{});
    EXPECT_EQ(lone.mesh.triangles.size(), 968u);
}

TEST(Scene, LoadSceneMergesModelsAndKeepsGivenCameraAndLights) {
    const SceneDescription d = parse_scene_text(
        "model " + suzanne + " fit translate -1.5 0 0\n"
        "model " + suzanne + " fit scale 0.5 translate 1.5 0 0\n"
        "light directional direction 0 0 -1 radiance 1 1 1\n",
        "two.scn");
    const Scene s = load_scene(d, nullptr);
    EXPECT_EQ(s.mesh.triangles.size(), 2 * 968u);
    EXPECT_TRUE(s.settings.point_lights.empty());  // the scene's own light only
    EXPECT_EQ(s.settings.directional_lights.size(), 1u);
    // The automatic camera frames both: every vertex inside the vertical fov.
    const Camera& c = s.settings.camera;
    const Bounds b = mesh_bounds(s.mesh);
    EXPECT_NEAR(c.target.x, 0.5 * (b.min.x + b.max.x), 1e-9);
    EXPECT_LT(c.target.x, 0.0);  // the larger model is on the left
    EXPECT_GT(c.eye.z, 3.0);
    const glm::dvec3 fwd = glm::normalize(c.target - c.eye);
    for (const glm::vec3& p : s.mesh.positions) {
        const glm::dvec3 v = glm::dvec3(p) - c.eye;
        EXPECT_LT(std::acos(glm::dot(v, fwd) / glm::length(v)), glm::radians(22.5));
        EXPECT_GT(glm::dot(v, fwd), c.near);
    }

    const SceneDescription given = parse_scene_text(
        "model " + suzanne + " fit\ncamera eye 0 0 10 target 0 0 0 up 0 1 0 fov 30 near 1 far 20\n", "g.scn");
    const Scene g = load_scene(given, nullptr);
    EXPECT_EQ(g.settings.camera.eye, glm::dvec3(0, 0, 10));
    EXPECT_EQ(g.settings.camera.fov_deg, 30.0);
    ASSERT_EQ(g.settings.point_lights.size(), 3u);  // the rig, around the given camera
    EXPECT_NEAR(g.settings.point_lights[0].position.z, 10.0f, 1e-4);
}

}  // namespace

// ---- statements of the traced path -----------------------------------------

TEST(SceneFileTraced, AreaLightsAndTheirOptions) {
    const SceneDescription d = parse(
        "light rect corner 0 2 0 edge1 1 0 0 edge2 0 0 1 radiance 5 4 3 samples 9 two-sided shadows off\n"
        "light disk center 0 1 0 normal 0 -2 0 radius 0.5 radiance 1 1 1\n"
        "light point position 1 2 3 intensity 1 1 1 shadows off\n");
    ASSERT_EQ(d.settings.area_lights.size(), 2u);
    const AreaLight& r = d.settings.area_lights[0];
    EXPECT_EQ(r.shape, AreaShape::rect);
    EXPECT_EQ(r.samples, 9);
    EXPECT_TRUE(r.two_sided);
    EXPECT_FALSE(r.shadows);
    EXPECT_EQ(r.radiance, glm::vec3(5, 4, 3));
    // e1 x e2 = (1,0,0) x (0,0,1) = (0,-1,0): it emits downwards.
    EXPECT_NEAR(light_normal(r).y, -1.0f, 1e-6f);
    const AreaLight& k = d.settings.area_lights[1];
    EXPECT_EQ(k.shape, AreaShape::disk);
    EXPECT_EQ(k.samples, 16);
    EXPECT_FALSE(k.two_sided);
    EXPECT_TRUE(k.shadows);
    EXPECT_FLOAT_EQ(k.radius, 0.5f);
    EXPECT_NEAR(k.normal.y, -1.0f, 1e-6f);  // stored normalised
    ASSERT_EQ(d.settings.point_lights.size(), 1u);
    EXPECT_FALSE(d.settings.point_lights[0].shadows);
    EXPECT_TRUE(d.settings.lights_given);
}

TEST(SceneFileTraced, SettingsStatements) {
    const SceneDescription d = parse("shadows on\nmax-depth 7\nfresnel schlick\nnormalized on\nlight-samples 33\n");
    EXPECT_TRUE(d.settings.shadows);
    EXPECT_EQ(d.settings.max_depth, 7);
    EXPECT_EQ(d.settings.fresnel, FresnelModel::schlick);
    EXPECT_TRUE(d.settings.normalized);
    EXPECT_EQ(d.settings.light_samples, 33);
    const SceneDescription def = parse("size 4 4\n");
    EXPECT_FALSE(def.settings.shadows);
    EXPECT_EQ(def.settings.max_depth, 4);
    EXPECT_EQ(def.settings.fresnel, FresnelModel::exact);
    EXPECT_FALSE(def.settings.normalized);
    EXPECT_EQ(def.settings.light_samples, 0);
}

TEST(SceneFileTracedErrors, EachNamesWhatIsWrong) {
    expect_bad("light rect corner 0 0 0 edge1 1 0 0 edge2 2 0 0 radiance 1 1 1", "not parallel");
    expect_bad("light rect corner 0 0 0 edge1 0 0 0 edge2 0 1 0 radiance 1 1 1", "nonzero");
    expect_bad("light rect corner 0 0 0 edge1 1 0 0 radiance 1 1 1", "expected 'edge2'");
    expect_bad("light disk center 0 0 0 normal 0 0 0 radius 1 radiance 1 1 1", "normal must be a nonzero vector");
    expect_bad("light disk center 0 0 0 normal 0 1 0 radius 0 radiance 1 1 1", "a number > 0");
    expect_bad("light disk center 0 0 0 normal 0 1 0 radius 1 radiance 1 -1 1", "a number >= 0");
    expect_bad("light rect corner 0 0 0 edge1 1 0 0 edge2 0 1 0 radiance 1 1 1 samples 0", "an integer in 1..4096");
    expect_bad("light rect corner 0 0 0 edge1 1 0 0 edge2 0 1 0 radiance 1 1 1 glow", "unknown option 'glow'");
    expect_bad("light point position 0 0 0 intensity 1 1 1 samples 4", "unknown option 'samples' (expected 'shadows')");
    expect_bad("light point position 0 0 0 intensity 1 1 1 shadows maybe", "expected 'on' or 'off'");
    expect_bad("shadows", "expected 'on' or 'off'");
    expect_bad("max-depth 17", "an integer in 0..16");
    expect_bad("fresnel fast", "unknown model 'fast' (expected 'none', 'schlick' or 'exact')");
    expect_bad("light-samples -1", "an integer in 0..4096");
    expect_bad("normalized yes", "expected 'on' or 'off'");
}

TEST(SceneFileTraced, RectAndDiskLightsGetGeometryAndKeTrianglesBecomeLights) {
    const fs::path dir = fs::path(::testing::TempDir()) / ("shadelab-traced-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    {
        std::ofstream(dir / "e.mtl") << "newmtl glow\nKd 0 0 0\nKe 2 2 2\nnewmtl dull\nKd 0.5 0.5 0.5\n";
        std::ofstream(dir / "e.obj") << "mtllib e.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                        "usemtl glow\nf 1 2 3\nusemtl dull\nf 1 3 4\n";
        std::ofstream(dir / "s.scn") << "model e.obj\n"
                                        "light rect corner 0 2 0 edge1 1 0 0 edge2 0 0 1 radiance 1 1 1\n"
                                        "light disk center 0 3 0 normal 0 -1 0 radius 1 radiance 1 1 1\n";
    }
    std::vector<std::string> warnings;
    const Scene scene = load_scene(parse_scene_file((dir / "s.scn").string()), &warnings);
    // rect + disk from the file, then the one Ke triangle as a mesh light.
    ASSERT_EQ(scene.settings.area_lights.size(), 3u);
    EXPECT_EQ(scene.settings.area_lights[2].shape, AreaShape::triangle);
    EXPECT_EQ(scene.settings.area_lights[2].radiance, glm::vec3(2.0f));
    // 2 model triangles + 2 for the rect + a 64-triangle fan for the disk.
    EXPECT_EQ(scene.mesh.triangles.size(), 2u + 2u + 64u);
    EXPECT_TRUE(scene.settings.point_lights.empty());  // area lights replace the default rig
    fs::remove_all(dir);
}
