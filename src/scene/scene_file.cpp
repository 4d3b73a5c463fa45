// scene_file.cpp — the `.scn` scene format.
//
// One statement per line; `#` starts a comment anywhere on a line (outside
// a double-quoted token); blank lines are ignored; CRLF is tolerated.
//
//   size W H
//   background r g b
//   camera eye x y z target x y z up x y z fov deg near n far f
//   model path.obj [fit] [translate x y z] [scale s] [rotate deg ax ay az]
//                  [material FILE.mtl[:NAME]]
//   ambient r g b
//   light point position x y z intensity r g b
//   light directional direction x y z radiance r g b
//   light rect corner x y z edge1 x y z edge2 x y z radiance r g b
//   light disk center x y z normal x y z radius r radiance r g b
//     (point/directional: [shadows off]; rect/disk also [samples N] [two-sided])
//   shadows on|off   max-depth N   fresnel none|schlick|exact
//   normalized on|off   light-samples N
//   interp perspective|affine   aa N
//   up-axis x|y|z   (turns the automatic camera, not a `camera` statement)
//   shading flat|gouraud|phong
//   reflection phong|blinn
//   cull on|off     two-sided on|off     srgb on|off     threads N
//   filter nearest|bilinear|trilinear|anisotropic   anisotropy N
//   subsurface diffuse|dipole|burley|walk   subsurface-samples N
//
// Tokens are separated by blanks; a token in double quotes may hold blanks
// (a model path such as "my models/a.obj"). Every statement is one entry of
// the table `statements` below, and every handler is written with the few
// readers of `Reader` (keyword, number, vec3, colour, on/off), which also
// write every error message, so all statements report problems alike:
//   scene.scn:3: camera: expected a number after 'fov', got 'abc'
#include "shadelab/scene_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>

#include "shadelab/error.hpp"

namespace shadelab {

namespace {

namespace fs = std::filesystem;

// More threads than this is a typo, not a machine.
constexpr long long max_threads = 1024;

// A token as it appears in a message: quoted, control bytes escaped (so the
// message stays one printable line) and long tokens shortened.
std::string quote_token(std::string_view token) {
    constexpr size_t max_shown = 40;
    return "'" + printable(token.substr(0, max_shown)) + (token.size() > max_shown ? "...'" : "'");
}

bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Splits one line into tokens, dropping the comment. Throws on an
// unterminated quote.
std::vector<std::string> tokenize(std::string_view line, const std::string& file, int line_no) {
    std::vector<std::string> tokens;
    size_t i = 0;
    while (i < line.size()) {
        if (is_blank(line[i])) { ++i; continue; }
        if (line[i] == '#') break;
        std::string token;
        if (line[i] == '"') {
            const size_t close = line.find('"', i + 1);
            if (close == std::string_view::npos)
                throw InputError(file, line_no, "unterminated quote in " + quote_token(line.substr(i)));
            token = std::string(line.substr(i + 1, close - i - 1));
            i = close + 1;
        } else {
            while (i < line.size() && !is_blank(line[i]) && line[i] != '#') token += line[i++];
        }
        tokens.push_back(std::move(token));
    }
    return tokens;
}

// Edit distance (Levenshtein), for "did you mean" hints.
size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t up = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
            diag = up;
        }
    }
    return row[b.size()];
}

// Reads the tokens of one statement left to right. Every reader names what
// it expected, the token before it and the token it got.
class Reader {
public:
    Reader(std::vector<std::string> tokens, const std::string& file, int line)
        : tokens_(std::move(tokens)), file_(file), line_(line) {}

    const std::string& name() const { return tokens_[0]; }
    const std::string& file() const { return file_; }
    int line() const { return line_; }
    bool at_end() const { return pos_ >= tokens_.size(); }
    std::string_view peek() const { return at_end() ? std::string_view{} : tokens_[pos_]; }

    [[noreturn]] void fail(const std::string& message) const {
        throw InputError(file_, line_, name() + ": " + message);
    }
    [[noreturn]] void fail_expected(std::string_view what) const {
        fail("expected " + std::string(what) + " after " + quote_token(tokens_[pos_ - 1]) + ", got " +
             (at_end() ? std::string("end of line") : quote_token(tokens_[pos_])));
    }
    // As fail_expected, for a token that is present, with why it does not do.
    [[noreturn]] void fail_got(std::string_view what, std::string_view why) const {
        fail("expected " + std::string(what) + " after " + quote_token(tokens_[pos_ - 1]) + ", got " +
             quote_token(tokens_[pos_]) + " (" + std::string(why) + ")");
    }

    // Any next token (a path, a mode word).
    const std::string& word(std::string_view what) {
        if (at_end()) fail_expected(what);
        return tokens_[pos_++];
    }

    // The fixed keyword `kw` (statements with a fixed keyword order).
    void keyword(std::string_view kw) {
        if (at_end() || tokens_[pos_] != kw) fail_expected(quote_token(kw));
        ++pos_;
    }

    // A number, parsed fully, finite and within float range (every value
    // ends up in a float or must survive the conversion to one), for which
    // `ok` holds; `what` describes the accepted values.
    double number(std::string_view what = "a number", bool (*ok)(double) = nullptr) {
        if (at_end()) fail_expected(what);
        std::string_view t = tokens_[pos_];
        if (t.size() > 1 && t[0] == '+' && t[1] != '-' && t[1] != '+') t.remove_prefix(1);  // from_chars takes no '+'
        double v = 0.0;
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
        const bool whole = end == t.data() + t.size();
        // A well-formed number beyond double range (1e400, 1e-400) is out of
        // range, not "not a number"; so is one beyond float range (1e39).
        if (whole && (ec == std::errc::result_out_of_range || (ec == std::errc{} && std::isfinite(v) &&
                                                                std::fabs(v) > FLT_MAX)))
            fail_got("a number", "out of range: a nonzero magnitude must lie between about 5e-324 and 3.4e38");
        if (ec != std::errc{} || !whole) fail_expected("a number");
        if (!std::isfinite(v)) fail_expected("a finite number");
        if (ok && !ok(v)) fail_expected(what);
        ++pos_;
        return v;
    }

    // An integer in [lo, hi], written without fraction or exponent.
    long long integer(long long lo, long long hi, std::string_view what) {
        if (at_end()) fail_expected(what);
        const std::string& t = tokens_[pos_];
        const bool plus = t.size() > 1 && t[0] == '+' && t[1] >= '0' && t[1] <= '9';
        const char* first = t.data() + (plus ? 1 : 0);
        long long v = 0;
        const auto [end, ec] = std::from_chars(first, t.data() + t.size(), v);
        if (ec != std::errc{} || end != t.data() + t.size() || v < lo || v > hi) fail_expected(what);
        ++pos_;
        return v;
    }

    glm::dvec3 vec3() { return {number(), number(), number()}; }

    // Three components >= 0 (colours, intensities, radiance).
    glm::vec3 colour() {
        constexpr auto nonnegative = [](double v) { return v >= 0.0; };
        const double r = number("a number >= 0", nonnegative);
        const double g = number("a number >= 0", nonnegative);
        const double b = number("a number >= 0", nonnegative);
        return glm::vec3(static_cast<float>(r), static_cast<float>(g), static_cast<float>(b));
    }

    // "expect keyword then numbers": the common shape of every statement.
    glm::dvec3 vec3_after(std::string_view kw) { keyword(kw); return vec3(); }
    glm::vec3 colour_after(std::string_view kw) { keyword(kw); return colour(); }
    double number_after(std::string_view kw, std::string_view what, bool (*ok)(double)) {
        keyword(kw);
        return number(what, ok);
    }

    bool on_off() {
        const std::string& w = word("'on' or 'off'");
        if (w == "on") return true;
        if (w == "off") return false;
        --pos_;
        fail_expected("'on' or 'off'");
    }

    void finish() const {
        if (!at_end()) fail("unexpected extra token " + quote_token(tokens_[pos_]));
    }

private:
    std::vector<std::string> tokens_;
    size_t pos_ = 1;  // tokens_[0] is the statement name
    const std::string& file_;
    int line_;
};

bool nonzero(const glm::dvec3& v) { return v.x != 0.0 || v.y != 0.0 || v.z != 0.0; }

// v / |v|, or a message naming `what`: zero has no direction, and below
// |v| = sqrt(DBL_MIN) the squared length |v|^2 = v.v underflows (to a
// subnormal or to 0), so glm::normalize would lose precision or divide by 0.
glm::dvec3 unit_vector(const Reader& r, const glm::dvec3& v, std::string_view what) {
    if (!nonzero(v)) r.fail(std::string(what) + " must be a nonzero vector");
    if (!(glm::dot(v, v) >= DBL_MIN))
        r.fail(std::string(what) + " is too small to normalise (length below 1e-154)");
    return glm::normalize(v);
}

// "flat, gouraud or phong" from a label table.
template <size_t N>
std::string one_of(const std::array<std::string_view, N>& labels) {
    std::string s;
    for (size_t i = 0; i < N; ++i) {
        if (i > 0) s += i + 1 == N ? " or " : ", ";
        s += "'" + std::string(labels[i]) + "'";
    }
    return s;
}

// A word of a label table, as its enum value (parse: the table's parser);
// `noun` names what is unknown in the message ("unknown mode 'x' (expected
// 'flat', 'gouraud' or 'phong')").
template <class E, size_t N>
E read_label(Reader& r, const std::array<std::string_view, N>& labels, std::optional<E> (*parse)(std::string_view),
             std::string_view noun) {
    const std::string& w = r.word(one_of(labels));
    const std::optional<E> value = parse(w);
    if (!value) r.fail("unknown " + std::string(noun) + " " + quote_token(w) + " (expected " + one_of(labels) + ")");
    return *value;
}

// --- statement handlers -------------------------------------------------

// The supersampled image (size x aa) must fit max_image_side too; checked
// by whichever of `size` and `aa` comes second, so the message names it.
void check_supersampled_size(const Reader& r, const RenderSettings& s) {
    const long long w = static_cast<long long>(s.width) * s.aa, h = static_cast<long long>(s.height) * s.aa;
    if (w > max_image_side || h > max_image_side)
        r.fail("with aa " + std::to_string(s.aa) + " the supersampled image would be " + std::to_string(w) + "x" +
               std::to_string(h) + ", beyond max_image_side " + std::to_string(max_image_side) +
               " per side (lower the size or aa)");
}

void read_size(Reader& r, SceneDescription& d, const std::string&) {
    const std::string what = "an integer in 1.." + std::to_string(max_image_side) + " (max_image_side)";
    d.settings.width = static_cast<int>(r.integer(1, max_image_side, what));
    d.settings.height = static_cast<int>(r.integer(1, max_image_side, what));
    check_supersampled_size(r, d.settings);
}

void read_aa(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.aa = static_cast<int>(
        r.integer(1, max_aa, "an integer in 1.." + std::to_string(max_aa) + " (N x N samples per pixel)"));
    check_supersampled_size(r, d.settings);
}

void read_interp(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.interp = read_label(r, interpolation_labels, parse_interpolation, "interpolation");
}

void read_up_axis(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.up_axis = read_label(r, up_axis_labels, parse_up_axis, "axis");
}

void read_background(Reader& r, SceneDescription& d, const std::string&) { d.settings.background = r.colour(); }
void read_ambient(Reader& r, SceneDescription& d, const std::string&) { d.settings.ambient = r.colour(); }

void read_camera(Reader& r, SceneDescription& d, const std::string&) {
    Camera c;
    c.eye = r.vec3_after("eye");
    c.target = r.vec3_after("target");
    c.up = r.vec3_after("up");
    c.fov_deg = r.number_after("fov", "a number of degrees in (0, 180)",
                               [](double v) { return v > 0.0 && v < 180.0; });
    c.near = r.number_after("near", "a number > 0", [](double v) { return v > 0.0; });
    c.far = r.number_after("far", "a number > 0", [](double v) { return v > 0.0; });
    if (!(c.far > c.near)) r.fail("far must be greater than near");
    const glm::dvec3 view = c.target - c.eye;
    if (!nonzero(view)) r.fail("eye and target must differ");
    const glm::dvec3 view_dir = unit_vector(r, view, "the view direction (target - eye)");
    const glm::dvec3 up_dir = unit_vector(r, c.up, "up");
    // |u x v| = sin(angle) for unit vectors: parallel when it is (nearly) 0.
    if (!(glm::length(glm::cross(up_dir, view_dir)) >= 1e-9))
        r.fail("up must not be parallel to the view direction (target - eye)");
    d.settings.camera = c;
    d.settings.camera_given = true;
}

void read_model(Reader& r, SceneDescription& d, const std::string& base_dir) {
    ModelRef m;
    m.source_file = r.file();
    m.source_line = r.line();
    const std::string& written = r.word("a model path");
    if (written.empty()) r.fail("the model path is empty");
    fs::path path = fs::path(written);
    if (path.is_relative() && !base_dir.empty()) path = fs::path(base_dir) / path;
    m.path = path.string();
    // Each transform applies after those before it: M = T_new * M.
    glm::dmat4& M = m.placement.transform;
    while (!r.at_end()) {
        const std::string& option = r.word("a model option");
        if (option == "fit") {
            m.placement.fit = true;  // load_obj fits before any transform
        } else if (option == "translate") {
            M = glm::translate(glm::dmat4(1.0), r.vec3()) * M;
        } else if (option == "scale") {
            const double s = r.number("a nonzero number", [](double v) { return v != 0.0; });
            M = glm::scale(glm::dmat4(1.0), glm::dvec3(s)) * M;
        } else if (option == "rotate") {
            const double deg = r.number();
            const glm::dvec3 axis = unit_vector(r, r.vec3(), "rotate axis");
            // Right-hand rule about the axis (Rodrigues rotation, as glm::rotate).
            M = glm::rotate(glm::dmat4(1.0), glm::radians(deg), axis) * M;
        } else if (option == "material") {
            const std::string& binding = r.word("FILE.mtl[:NAME]");
            m.material = parse_material_binding(binding, base_dir);
            if (!m.material.given()) r.fail("material: the MTL path is empty");
        } else {
            r.fail("unknown option " + quote_token(option) +
                   " (expected 'fit', 'translate', 'scale', 'rotate' or 'material')");
        }
        for (int col = 0; col < 4; ++col)
            for (int row = 0; row < 4; ++row)
                if (!std::isfinite(M[col][row])) r.fail("the transform overflows (numbers too large)");
    }
    d.models.push_back(std::move(m));
}

// The options that may follow any light: "shadows off" and, for area
// lights, "samples N" and "two-sided".
struct LightOptions {
    bool shadows = true, two_sided = false;
    int samples = 16;
};
LightOptions read_light_options(Reader& r, bool area) {
    LightOptions o;
    while (!r.at_end()) {
        const std::string& option = r.word("a light option");
        if (option == "shadows") {
            o.shadows = r.on_off();
        } else if (area && option == "samples") {
            o.samples = static_cast<int>(r.integer(1, max_light_samples,
                                                   "an integer in 1.." + std::to_string(max_light_samples)));
        } else if (area && option == "two-sided") {
            o.two_sided = true;
        } else {
            r.fail("unknown option " + quote_token(option) +
                   (area ? " (expected 'samples', 'two-sided' or 'shadows')" : " (expected 'shadows')"));
        }
    }
    return o;
}

void read_light(Reader& r, SceneDescription& d, const std::string&) {
    const std::string& kind = r.word("'point', 'directional', 'rect' or 'disk'");
    if (kind == "point") {
        PointLight l;
        l.position = glm::vec3(r.vec3_after("position"));
        l.intensity = r.colour_after("intensity");
        l.shadows = read_light_options(r, false).shadows;
        d.settings.point_lights.push_back(l);
    } else if (kind == "directional") {
        DirectionalLight l;
        l.direction = glm::vec3(unit_vector(r, r.vec3_after("direction"), "direction"));  // stored as a unit vector
        l.radiance = r.colour_after("radiance");
        l.shadows = read_light_options(r, false).shadows;
        d.settings.directional_lights.push_back(l);
    } else if (kind == "rect" || kind == "disk") {
        AreaLight l;
        if (kind == "rect") {
            l.shape = AreaShape::rect;
            l.corner = glm::vec3(r.vec3_after("corner"));
            const glm::dvec3 e1 = r.vec3_after("edge1"), e2 = r.vec3_after("edge2");
            // |e1 x e2| is the area: zero means the edges are parallel (or zero).
            const glm::dvec3 n = glm::cross(e1, e2);
            if (!(glm::dot(n, n) > 0.0) || !std::isfinite(glm::dot(n, n)))
                r.fail("edge1 and edge2 must be nonzero, not parallel, and their area finite");
            l.edge1 = glm::vec3(e1), l.edge2 = glm::vec3(e2);
        } else {
            l.shape = AreaShape::disk;
            l.center = glm::vec3(r.vec3_after("center"));
            l.normal = glm::vec3(unit_vector(r, r.vec3_after("normal"), "normal"));
            l.radius = static_cast<float>(r.number_after("radius", "a number > 0", [](double v) { return v > 0.0; }));
        }
        l.radiance = r.colour_after("radiance");
        const LightOptions o = read_light_options(r, true);
        l.samples = o.samples, l.two_sided = o.two_sided, l.shadows = o.shadows;
        d.settings.area_lights.push_back(l);
    } else {
        r.fail("expected 'point', 'directional', 'rect' or 'disk' after 'light', got " + quote_token(kind));
    }
    d.settings.lights_given = true;
}

void read_shading(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.shading = read_label(r, shading_labels, parse_shading, "mode");
}

void read_reflection(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.reflection = read_label(r, reflection_labels, parse_reflection, "model");
}

void read_cull(Reader& r, SceneDescription& d, const std::string&) { d.settings.cull = r.on_off(); }
void read_two_sided(Reader& r, SceneDescription& d, const std::string&) { d.settings.two_sided = r.on_off(); }
void read_srgb(Reader& r, SceneDescription& d, const std::string&) { d.settings.srgb = r.on_off(); }

void read_shadows(Reader& r, SceneDescription& d, const std::string&) { d.settings.shadows = r.on_off(); }
void read_normalized(Reader& r, SceneDescription& d, const std::string&) { d.settings.normalized = r.on_off(); }

void read_max_depth(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.max_depth = static_cast<int>(
        r.integer(0, max_depth_limit, "an integer in 0.." + std::to_string(max_depth_limit) + " (bounces)"));
}

void read_light_samples(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.light_samples = static_cast<int>(r.integer(
        0, max_light_samples, "an integer in 0.." + std::to_string(max_light_samples) + " (0 = each light's own)"));
}

void read_fresnel(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.fresnel = read_label(r, fresnel_labels, parse_fresnel, "model");
}

void read_subsurface(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.subsurface = read_label(r, subsurface_labels, parse_subsurface, "model");
}

void read_subsurface_samples(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.subsurface_samples = static_cast<int>(r.integer(
        1, max_subsurface_samples, "an integer in 1.." + std::to_string(max_subsurface_samples) + " (probe rays)"));
}

void read_filter(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.filter = read_label(r, filter_labels, parse_filter, "filter");
}

void read_anisotropy(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.anisotropy = static_cast<int>(r.integer(
        1, max_anisotropy, "an integer in 1.." + std::to_string(max_anisotropy) + " (probes of the anisotropic filter)"));
}

void read_threads(Reader& r, SceneDescription& d, const std::string&) {
    d.settings.threads = static_cast<int>(
        r.integer(0, max_threads, "an integer in 0.." + std::to_string(max_threads) + " (0 = every core)"));
}

struct StatementKind {
    std::string_view name;
    void (*read)(Reader&, SceneDescription&, const std::string& base_dir);
};

constexpr StatementKind statements[] = {
    {"size", read_size},         {"background", read_background}, {"camera", read_camera},
    {"model", read_model},       {"ambient", read_ambient},       {"light", read_light},
    {"shading", read_shading},   {"reflection", read_reflection}, {"cull", read_cull},
    {"two-sided", read_two_sided}, {"srgb", read_srgb},           {"threads", read_threads},
    {"shadows", read_shadows},   {"max-depth", read_max_depth},   {"fresnel", read_fresnel},
    {"normalized", read_normalized}, {"light-samples", read_light_samples},
    {"interp", read_interp},     {"aa", read_aa},                 {"filter", read_filter},
    {"anisotropy", read_anisotropy}, {"up-axis", read_up_axis},
    {"subsurface", read_subsurface}, {"subsurface-samples", read_subsurface_samples},
};

std::string unknown_statement(std::string_view name) {
    std::string message = "unknown statement " + quote_token(name);
    const StatementKind* best = nullptr;
    size_t best_distance = 3;  // suggest only close misspellings
    for (const StatementKind& s : statements) {
        const size_t dist = edit_distance(name, s.name);
        if (dist < best_distance) { best_distance = dist; best = &s; }
    }
    if (best) return message + " (did you mean '" + std::string(best->name) + "'?)";
    message += " (expected one of:";
    for (const StatementKind& s : statements) message += " " + std::string(s.name);
    return message + ")";
}

}  // namespace

void apply_statement(SceneDescription& desc, std::string_view statement, const std::string& file,
                     int line, const std::string& base_dir) {
    // A NUL would end a model path early when it reaches open() (the file
    // opened would not be the one written), and other control bytes are
    // never meant; only tab (a blank) and CR (of CRLF) belong in the text.
    for (size_t i = 0; i < statement.size(); ++i) {
        const unsigned char c = static_cast<unsigned char>(statement[i]);
        if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f)
            throw InputError(file, line, "control byte " + quote_token(statement.substr(i, 1)) + " at column " +
                                             std::to_string(i + 1) + " (only tab and CR are allowed)");
    }
    std::vector<std::string> tokens = tokenize(statement, file, line);
    if (tokens.empty()) return;  // blank or comment
    for (const StatementKind& kind : statements) {
        if (tokens[0] != kind.name) continue;
        Reader reader(std::move(tokens), file, line);
        kind.read(reader, desc, base_dir);
        reader.finish();
        return;
    }
    throw InputError(file, line, unknown_statement(tokens[0]));
}

SceneDescription parse_scene_text(std::string_view text, const std::string& path) {
    SceneDescription desc;
    desc.source_file = path;
    const std::string base_dir = fs::path(path).parent_path().string();
    if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
    int line = 0;
    while (!text.empty()) {
        ++line;
        const size_t nl = text.find('\n');
        std::string_view one = text.substr(0, nl);
        if (!one.empty() && one.back() == '\r') one.remove_suffix(1);  // CRLF
        apply_statement(desc, one, path, line, base_dir);
        if (nl == std::string_view::npos) break;
        text.remove_prefix(nl + 1);
    }
    return desc;
}

SceneDescription parse_scene_file(const std::string& path) {
    // Only a regular file (a symlink is followed) has an end: /dev/zero
    // would be read until memory runs out, a FIFO would block forever.
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);
    if (ec || !fs::exists(st)) throw InputError(path, 0, "cannot open scene file");
    if (fs::is_directory(st)) throw InputError(path, 0, "not a regular file (it is a folder)");
    if (!fs::is_regular_file(st)) throw InputError(path, 0, "not a regular file");
    // The path may change between the check and open(): O_NONBLOCK keeps a
    // FIFO put there from blocking open(), and fstat checks what was opened.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) throw InputError(path, 0, std::string("cannot open scene file: ") + std::strerror(errno));
    struct stat fst {};
    if (::fstat(fd, &fst) != 0 || !S_ISREG(fst.st_mode)) {
        ::close(fd);
        throw InputError(path, 0, "not a regular file");
    }
    std::string text;
    char buf[1 << 16];
    for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            const int err = errno;
            ::close(fd);
            throw InputError(path, 0, std::string("cannot read scene file: ") + std::strerror(err));
        }
        if (n == 0) break;
        text.append(buf, static_cast<size_t>(n));
    }
    ::close(fd);
    return parse_scene_text(text, path);
}

void clear_lights(RenderSettings& settings) {
    settings.point_lights.clear();
    settings.directional_lights.clear();
    settings.area_lights.clear();
}

SceneDescription describe_lone_obj(const std::string& obj_path) {
    SceneDescription desc;
    desc.source_file = obj_path;
    ModelRef m;
    m.path = obj_path;
    m.placement.fit = true;
    m.source_file = obj_path;
    m.source_line = 0;
    desc.models.push_back(std::move(m));
    return desc;
}

}  // namespace shadelab
