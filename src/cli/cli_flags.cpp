// cli_flags.cpp — the flag table of cli_flags.hpp, the checks on flag
// values, and --help (printed from the same table, so it lists every flag).
#include "cli/cli_flags.hpp"

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli.hpp"
#include "shadelab/error.hpp"
#include "shadelab/scene_file.hpp"

namespace shadelab::cli {

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
    std::vector<std::string> parts(1);
    for (const char c : s) {
        if (c == sep) parts.emplace_back();
        else parts.back() += c;
    }
    return parts;
}

std::string plural(size_t n, const char* what) { return std::to_string(n) + " " + what + (n == 1 ? "" : "s"); }

[[noreturn]] void bad_value(const Flag& f, const std::string& value, const std::string& why) {
    throw UsageError(std::string(f.name) + ": bad value '" + value + "': " + why + " (expected " + f.value + ")");
}

constexpr std::string_view sweep_flags[] = {"--fresnel", "--light-samples", "--max-depth", "--subsurface",
                                             "--subsurface-samples"};

// What `all` stands for: every value of a flag that names models (a number
// knob has no "all").
std::vector<std::string> all_values(std::string_view flag) {
    std::vector<std::string> values;
    if (flag == "--fresnel")
        for (std::string_view v : fresnel_labels) values.emplace_back(v);
    if (flag == "--subsurface")
        for (std::string_view v : subsurface_labels) values.emplace_back(v);
    return values;
}

}  // namespace

const std::vector<Flag>& cli_flags() {
    static const std::vector<Flag> flags = {
        {"-o", "FILE", FlagKind::output, nullptr, {}, {}, ',', "output PNG (default out/<input name>.png); its folder is created"},
        {"--size", "WxH", FlagKind::scene, "size", {}, {2}, 'x', "image size in pixels (each side 1..16384)"},
        {"--shading", "MODE", FlagKind::scene, "shading", {}, {1}, ',', "flat | gouraud | phong"},
        {"--reflection", "MODEL", FlagKind::scene, "reflection", {}, {1}, ',', "phong | blinn (Blinn-Phong)"},
        {"--background", "R,G,B", FlagKind::scene, "background", {}, {3}, ',', "background colour (linear)"},
        {"--ambient", "R,G,B", FlagKind::scene, "ambient", {}, {3}, ',', "ambient light La"},
        {"--camera", "EX,EY,EZ:TX,TY,TZ:UX,UY,UZ:FOV:NEAR:FAR", FlagKind::scene, "camera",
         {"eye", "target", "up", "fov", "near", "far"}, {3, 3, 3, 1, 1, 1}, ',',
         "camera: eye, target, up, vertical fov (deg), near, far"},
        // The keywords are the point light's; a directional light's are
        // swapped in by flag_to_statement.
        {"--light", "point:X,Y,Z:R,G,B | directional:DX,DY,DZ:R,G,B", FlagKind::scene, "light",
         {"", "position", "intensity"}, {1, 3, 3}, ',', "a light (repeatable); CLI lights replace the scene file's lights"},
        {"--cull", nullptr, FlagKind::scene, "cull on", {}, {}, ',', "cull back faces (off by default)"},
        {"--no-cull", nullptr, FlagKind::scene, "cull off", {}, {}, ',', "draw back faces even if the scene culls them"},
        {"--two-sided", nullptr, FlagKind::scene, "two-sided on", {}, {}, ',', "light back faces with the flipped normal"},
        {"--one-sided", nullptr, FlagKind::scene, "two-sided off", {}, {}, ',', "one-sided lighting (the default, as OpenGL)"},
        {"--srgb", nullptr, FlagKind::scene, "srgb on", {}, {}, ',', "encode output with the sRGB curve (default: linear)"},
        {"--linear", nullptr, FlagKind::scene, "srgb off", {}, {}, ',', "encode output linearly (x*255 rounded; the default)"},
        {"--shadows", nullptr, FlagKind::scene, "shadows on", {}, {}, ',', "trace shadow rays (hard for point lights, soft for area lights)"},
        {"--no-shadows", nullptr, FlagKind::scene, "shadows off", {}, {}, ',', "no shadow rays (the default)"},
        {"--max-depth", "N", FlagKind::scene, "max-depth", {}, {1}, ',',
         "mirror/glass bounces, 0..16 (default 4); compare: a list sweeps it"},
        {"--fresnel", "MODEL", FlagKind::scene, "fresnel", {}, {1}, ',',
         "none | schlick | exact (default): mirror/glass reflectance; compare: a list or 'all' sweeps it"},
        {"--normalized", nullptr, FlagKind::scene, "normalized on", {}, {}, ',', "energy-normalised specular lobes"},
        {"--light-samples", "N", FlagKind::scene, "light-samples", {}, {1}, ',',
         "samples per area light and point (0 = each light's own); compare: a list (1,4,16,64) sweeps it"},
        {"--interp", "MODE", FlagKind::scene, "interp", {}, {1}, ',', "perspective (default) | affine: attribute interpolation (affine is for teaching)"},
        {"--aa", "N", FlagKind::scene, "aa", {}, {1}, ',', "N x N supersampling per pixel, box filter, N = 1..16 (default 1)"},
        {"--filter", "MODE", FlagKind::scene, "filter", {}, {1}, ',',
         "texture filter: nearest | bilinear | trilinear (default) | anisotropic"},
        {"--anisotropy", "N", FlagKind::scene, "anisotropy", {}, {1}, ',', "probes of the anisotropic filter at most, 1..16 (default 16)"},
        {"--subsurface", "MODEL", FlagKind::scene, "subsurface", {}, {1}, ',',
         "diffuse | dipole (default) | burley | walk: materials with a medium (MTL subsurface keys); compare: a list or 'all' sweeps it"},
        {"--subsurface-samples", "N", FlagKind::scene, "subsurface-samples", {}, {1}, ',',
         "probe rays (dipole, burley) or walks (walk) per point, 1..1024 (default 8); compare: a list sweeps it"},
        {"--material", "FILE.mtl[:NAME]", FlagKind::material, nullptr, {}, {}, ',',
         "bind an MTL material (the file's first, or NAME) to every model, replacing its own"},
        {"--threads", "N", FlagKind::scene, "threads", {}, {1}, ',', "worker threads (0 = every core; the image is the same)"},
        {"--up-axis", "AXIS", FlagKind::scene, "up-axis", {}, {1}, ',',
         "x | y (default) | z: the model's up; turns the automatic camera and lights (z: CAD, 3ds Max)"},
        {"--explain", nullptr, FlagKind::explain, nullptr, {}, {}, ',', "print the effect plan and the time of each stage"},
        {"--frames", "N", FlagKind::frames, nullptr, {}, {1}, ',',
         "render N more frames after a warm-up and print median/min/max ms (load and write excluded)"},
        {"--no-timing", nullptr, FlagKind::no_timing, nullptr, {}, {}, ',', "compare: leave render times out of the labels"},
        {"--diff", nullptr, FlagKind::diff, nullptr, {}, {}, ',', "compare: add a row of difference heat maps"},
        {"--quiet", nullptr, FlagKind::quiet, nullptr, {}, {}, ',', "no warnings and no 'wrote' line; errors, --explain and --frames still print"},
        {"--help", nullptr, FlagKind::help, nullptr, {}, {}, ',', "this text"},
    };
    return flags;
}

const Flag* find_flag(std::string_view name) {
    for (const Flag& f : cli_flags())
        if (name == f.name || (name == "-h" && f.kind == FlagKind::help)) return &f;
    return nullptr;
}

std::vector<std::vector<std::string>> checked_fields(const Flag& f, const std::string& value) {
    for (const char ch : value) {
        const unsigned char c = static_cast<unsigned char>(ch);
        if (c == ' ' || c == '\t') bad_value(f, value, "it contains a blank");
        if (c < 0x20 || c == 0x7f) bad_value(f, value, "it contains a control byte");
        if (c == '#') bad_value(f, value, "it contains '#'");
        if (c == '"' || c == '\'') bad_value(f, value, "it contains a quote");
    }
    const std::vector<std::string> groups = split(value, ':');
    if (groups.size() != f.fields.size())
        bad_value(f, value, plural(groups.size(), "':'-separated group") + ", not " + std::to_string(f.fields.size()));
    std::vector<std::vector<std::string>> out;
    for (size_t g = 0; g < groups.size(); ++g) {
        std::vector<std::string> fields = split(groups[g], f.sep);
        const std::string where = groups.size() > 1 ? " in group " + std::to_string(g + 1) : "";
        if (fields.size() != static_cast<size_t>(f.fields[g]))
            bad_value(f, value, plural(fields.size(), "field") + where + ", not " + std::to_string(f.fields[g]));
        for (const std::string& field : fields)
            if (field.empty()) bad_value(f, value, "an empty field" + where);
        out.push_back(std::move(fields));
    }
    return out;
}

std::string flag_to_statement(const Flag& f, const std::string& value) {
    if (!f.value) return f.statement;
    const std::vector<std::vector<std::string>> groups = checked_fields(f, value);
    std::vector<const char*> keywords = f.keywords;
    if (std::string_view(f.name) == "--light") {
        const std::string& type = groups[0][0];
        if (type == "directional") keywords = {"", "direction", "radiance"};
        else if (type != "point")
            throw UsageError("--light: expected point:X,Y,Z:R,G,B or directional:DX,DY,DZ:R,G,B, got '" + value + "'");
    }
    std::string stmt = f.statement;
    for (size_t g = 0; g < groups.size(); ++g) {
        if (g < keywords.size() && *keywords[g]) stmt += std::string(" ") + keywords[g];
        for (const std::string& field : groups[g]) stmt += " " + field;
    }
    return stmt;
}

bool is_sweep(const Flag& f, const std::string& value) {
    const bool knob = std::find(std::begin(sweep_flags), std::end(sweep_flags), f.name) != std::end(sweep_flags);
    return knob && (value.find(',') != std::string::npos || (value == "all" && !all_values(f.name).empty()));
}
std::vector<std::string> sweep_values(const Flag& f, const std::string& value) {
    if (value == "all" && !all_values(f.name).empty()) return all_values(f.name);
    std::vector<std::string> values = split(value, ',');
    for (const std::string& v : values)
        if (v.empty()) bad_value(f, value, "an empty value in the list");
    if (values.size() > 8) bad_value(f, value, "more than 8 values to compare");
    return values;
}

void apply_flag_statement(SceneDescription& desc, const std::string& flag, const std::string& stmt) {
    try {
        apply_statement(desc, stmt, flag, 0, ".");
    } catch (const InputError& e) {
        throw UsageError(flag + ": " + e.message);
    }
}

std::string sweep_label(const std::string& flag, const std::string& value) {
    if (flag == "--light-samples" || flag == "--subsurface-samples") return value + (value == "1" ? " sample" : " samples");
    if (flag == "--max-depth") return "depth " + value;
    return value;
}

std::string help_text() {
    std::ostringstream o;
    o << "shadelab — a software scanline rasterizer for learning and testing shading\n\n"
         "usage:\n"
         "  shadelab render INPUT [options]    render an OBJ or a .scn scene to PNG\n"
         "  shadelab compare INPUT [options]   a labelled sheet: flat/Gouraud/Phong shading x Phong/Blinn-Phong\n"
         "                                     (or one knob swept: --fresnel all, --light-samples 1,4,16, --max-depth 0,2,4,\n"
         "                                     --subsurface all)\n"
         "  shadelab bench [--quick] [--load]  the benchmark table (make bench); --load: only its loading table\n"
         "  shadelab report [--quick] [--quiet] [-o DIR]\n"
         "                                     the accuracy/cost report: DIR/accuracy.md, accuracy.png\n"
         "                                     and accuracy.svg (the plot as vector graphics)\n"
         "                                     (default DIR out/report; make report)\n\n"
         "INPUT is a Wavefront .obj (fitted to the unit sphere, automatic camera, three-light rig)\n"
         "or a .scn scene file (see README). Scene flags override the scene file.\n\noptions:\n";
    for (const Flag& f : cli_flags()) {
        std::string lhs = std::string("  ") + f.name + (f.value ? std::string(" ") + f.value : "");
        o << lhs;
        if (lhs.size() < 26) o << std::string(26 - lhs.size(), ' ');
        else o << "\n" << std::string(26, ' ');
        o << f.help << "\n";
    }
    o << "\nexit codes: 0 success, 1 bad input (file:line: what is wrong), 2 bad usage\n";
    return o.str();
}

}  // namespace shadelab::cli
