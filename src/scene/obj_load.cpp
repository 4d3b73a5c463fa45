// obj_load.cpp — Wavefront OBJ + MTL in, through tinyobjloader's double build.
//
// tinyobjloader parses the text (with triangulate=false); everything it
// leaves unchecked is checked around it: a text pre-scan beside the parse
// (obj_load_scan.hpp) catches what its number parser silently turns into 0
// (`nan`, garbage) so that bad coordinates are reported with their line,
// the MTL scan here does the same for material values, and the mesh is
// built in one pass over its arrays (obj_load_mesh.hpp): every face index
// bounds-checked, polygons triangulated in their own plane (its own
// triangulation drops triangles of concave polygons). A plain file (only
// v/vn/vt/f/s/g/o lines in the usual forms: obj_load_plain.hpp) is parsed
// to tinyobjloader's arrays without it, about three times faster.
#define TINYOBJLOADER_USE_DOUBLE
#include <tiny_obj_loader.h>

#include "shadelab/obj_load.hpp"

#include <algorithm>
#include <array>
#include <bitset>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>

#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/limits.hpp"
#include "base/basics.hpp"
#include "scene/mtl_maps.hpp"
#include "scene/obj_load_mesh.hpp"
#include "scene/obj_load_plain.hpp"
#include "scene/obj_load_scan.hpp"
#include "scene/obj_load_text.hpp"
#include "scene/subsurface_media.hpp"

namespace shadelab {

namespace {

using obj_text::add_warning;
using obj_text::encoding_problem;
using obj_text::for_each_line;
using obj_text::is_blank;
using obj_text::parse_number;
using obj_text::read_bytes;
using obj_text::split_blanks;
using obj_text::strip_utf8_bom;
using obj_text::trim;

// ---------------------------------------------------------------- tinyobjloader messages


// The message tinyobjloader gives, on one line, and the line number it names.
std::string one_line(const std::string& s) {
    std::string out;
    for_each_line(s, [&](int, std::string_view piece) {
        piece = trim(piece);
        // tinyobjloader ends some messages with "\n." (so the next starts with '.').
        while (!piece.empty() && piece.front() == '.') piece = trim(piece.substr(1));
        if (piece.empty()) return;
        if (!out.empty()) out += "; ";
        out += piece;
    });
    return out;
}

int line_number_in(const std::string& msg) {
    for (size_t p = msg.find("line"); p != std::string::npos; p = msg.find("line", p + 4)) {
        size_t q = p + 4;
        while (q < msg.size() && (msg[q] == ' ' || msg[q] == ':')) ++q;
        int n = 0;
        auto [ptr, ec] = std::from_chars(msg.data() + q, msg.data() + msg.size(), n);
        if (ec == std::errc() && ptr != msg.data() + q && n > 0) return n;
    }
    return 0;
}



// ---------------------------------------------------------------- MTL

// `Tr` has its own field so that a bad `Tr` cannot spoil a good `d` (d wins).
// f_kt is `translucency`, shadelab's own key (other readers ignore it): Tf
// cannot say "translucent" since exporters write `Tf 1 1 1` on opaque
// materials. The subsurface_* keys are shadelab's too (the medium under
// the surface, README "Subsurface scattering"). The colours come first
// (is_colour): σa and σs are per-channel coefficients, checked like colours.
enum MtlField {
    f_ka, f_kd, f_ks, f_ke, f_tf, f_kt, f_ss_sigma_a, f_ss_sigma_s,
    f_ns, f_ni, f_d, f_tr, f_illum, f_aniso, f_anisor, f_ss_g, f_ss_scale, f_count
};

// What the MTL text says about one material beyond tinyobjloader's values.
struct MtlNotes {
    // `translucency` as read by the scan: tinyobjloader keeps unknown keys
    // only as text, split at the first space (so `translucency<TAB>0.5 ...`
    // would lose its name there).
    glm::dvec3 translucency{0.0};
    // The subsurface keys, which tinyobjloader does not know at all.
    glm::dvec3 ss_sigma_a{0.0}, ss_sigma_s{0.0};  // per scene unit
    double ss_g = 0.0, ss_scale = 1.0;
    std::string ss_medium;  // a known medium's name (an unknown one was warned about and dropped)
    std::bitset<f_count> present;  // the field was given
    std::bitset<f_count> bad;      // its value was unusable: use the default
    std::bitset<f_count> single;   // a colour given as one number: r = g = b (MTL spec)
    std::array<int, map_slot_count> map_line{};  // the line of each map statement (mtl_maps.hpp)
    std::string mtl_path;                        // the MTL file the record is in
};

struct MtlKey {
    std::string_view word;
    MtlField field;
};
constexpr MtlKey mtl_keys[] = {
    {"Ka", f_ka}, {"Kd", f_kd}, {"Ks", f_ks}, {"Ke", f_ke}, {"Tf", f_tf}, {"Kt", f_tf},
    {"translucency", f_kt}, {"Ns", f_ns}, {"Ni", f_ni}, {"d", f_d}, {"Tr", f_tr}, {"illum", f_illum},
    {"aniso", f_aniso}, {"anisor", f_anisor},
    {"subsurface_sigma_a", f_ss_sigma_a}, {"subsurface_sigma_s", f_ss_sigma_s},
    {"subsurface_g", f_ss_g}, {"subsurface_scale", f_ss_scale},
};

bool is_colour(MtlField f) { return f <= f_ss_sigma_s; }

// Where the scan keeps the value of a key tinyobjloader does not read
// (null for the keys it does).
glm::dvec3* scanned_colour(MtlNotes& n, MtlField f) {
    return f == f_kt ? &n.translucency : f == f_ss_sigma_a ? &n.ss_sigma_a : f == f_ss_sigma_s ? &n.ss_sigma_s : nullptr;
}
double* scanned_number(MtlNotes& n, MtlField f) {
    return f == f_ss_g ? &n.ss_g : f == f_ss_scale ? &n.ss_scale : nullptr;
}

// Why one number is not a usable value of `field`, or empty when it is: the
// one statement of each field's valid range, used by the text scan (with the
// line) and again on the values tinyobjloader hands back (to_material).
std::string mtl_range_problem(MtlField field, double x) {
    if (!std::isfinite(x)) return "is not finite";
    if (field == f_illum && (x != std::floor(x) || x < 0 || x > 10)) return "is not an integer 0..10";
    if ((is_colour(field) || field == f_ns) && x < 0) return "is negative";
    if (field == f_ni && x <= 0) return "is not positive";
    if ((field == f_d || field == f_tr || field == f_aniso) && (x < 0 || x > 1)) return "is outside [0, 1]";
    // g = ±1 is a delta phase function: σs' = σs(1 − g) has no meaning left at −1.
    if (field == f_ss_g && !(x > -1 && x < 1)) return "is outside (-1, 1)";
    if (field == f_ss_scale && x <= 0) return "is not positive";
    return {};
}

// Why the values of one MTL statement are unusable, or empty when they are fine.
std::string mtl_value_problem(MtlField field, std::string_view word, const std::vector<std::string_view>& vals) {
    const size_t want = is_colour(field) ? 3 : 1;
    if (vals.empty()) return "has no value";
    if (is_colour(field) && vals.size() == 2) return "needs 1 or 3 numbers";
    if (!is_colour(field) && vals.size() > 1 && word != "d") return "needs 1 number";
    for (size_t k = 0; k < std::min(want, vals.size()); ++k) {
        double x = 0.0;
        const std::string v(vals[k]);
        if (!parse_number(vals[k], x)) return "value '" + v + "' is not a number";
        if (const std::string why = mtl_range_problem(field, x); !why.empty()) return "value '" + v + "' " + why;
    }
    return {};
}

// One material record of an MTL file, as tinyobjloader will emit it.
struct MtlRecord {
    std::string name;
    int line = 0;  // of its `newmtl` (0 for the record before any)
    MtlNotes notes;
};

// `subsurface NAME`: one of the measured media (subsurface_media.hpp). An
// unknown name is warned about with the list of known ones, and dropped.
void scan_medium_name(const std::string& path, int line, const std::vector<std::string_view>& tok,
                      const std::string& material, MtlNotes& n, std::vector<std::string>* warnings) {
    const std::string head = "material '" + material + "': subsurface ";
    if (tok.size() != 2) {
        add_warning(warnings, path, line, head + "needs one medium name (" + medium_names() + "); no medium");
        n.ss_medium.clear();
        return;
    }
    if (const MeasuredMedium* m = find_medium(tok[1])) {
        n.ss_medium = std::string(m->name);
        return;
    }
    add_warning(warnings, path, line,
                head + "medium '" + printable(tok[1]) + "' is unknown (known: " + medium_names() + "); no medium");
    n.ss_medium.clear();
}

// Scans MTL text for the values tinyobjloader would take silently
// (NaN, garbage, negative exponents); each is reported with its line.
// Returns one entry per record tinyobjloader's LoadMtl appends, in its
// order: a `newmtl` line flushes the record before it when that has a
// name, and the end of the text always flushes the last one. So entry k
// belongs to the k-th material that LoadMtl adds, even when names repeat.
std::vector<MtlRecord> scan_mtl(const std::string& path, std::string_view text, std::vector<std::string>* warnings) {
    std::vector<MtlRecord> records;
    MtlRecord cur;
    for_each_line(text, [&](int line, std::string_view s) {
        s = trim(s);
        const auto tok = split_blanks(s);
        if (tok.empty() || tok[0].front() == '#') return;
        // tinyobjloader's test: "newmtl" then a blank; the name is the rest of the (trimmed) line.
        if (s.size() > 6 && s.starts_with("newmtl") && is_blank(s[6])) {
            if (!cur.name.empty()) records.push_back(std::move(cur));
            cur = MtlRecord{std::string(s.substr(7)), line, {}};
            return;
        }
        if (const auto slot = map_slot_of(tok[0])) cur.notes.map_line[static_cast<int>(*slot)] = line;
        if (tok[0] == "subsurface") return scan_medium_name(path, line, tok, cur.name, cur.notes, warnings);
        for (const MtlKey& key : mtl_keys) {
            if (tok[0] != key.word) continue;
            MtlNotes& n = cur.notes;
            n.present.set(key.field);
            const std::vector<std::string_view> vals(tok.begin() + 1, tok.end());
            const std::string why = mtl_value_problem(key.field, key.word, vals);
            if (!why.empty()) {
                n.bad.set(key.field);
                add_warning(warnings, path, line,
                            "material '" + cur.name + "': " + std::string(key.word) + " " + why + "; using the default");
            } else if (is_colour(key.field)) {
                n.single.set(key.field, vals.size() == 1);
                if (glm::dvec3* c = scanned_colour(n, key.field))  // valid numbers (checked above), last statement wins
                    for (int k = 0; k < 3; ++k) parse_number(vals[vals.size() == 1 ? 0 : k], (*c)[k]);
            } else if (double* x = scanned_number(n, key.field)) {
                parse_number(vals[0], *x);
            }
        }
    });
    records.push_back(std::move(cur));
    for (MtlRecord& r : records) r.notes.mtl_path = path;
    return records;
}

// Reads the MTL files an OBJ names: relative to the OBJ's folder, through
// tinyobjloader's MTL parser after the value scan above. Keeps the scan's
// notes per record, indexed like tinyobjloader's materials vector (which
// holds every record, across all MTL files, in the order read).
class MtlReader : public tinyobj::MaterialReader {
public:
    MtlReader(std::string dir, std::vector<std::string>* warnings) : dir_(std::move(dir)), warnings_(warnings) {}

    bool operator()(const std::string& name, std::vector<tinyobj::material_t>* materials,
                    std::map<std::string, int>* names, std::string* /*warn*/, std::string* /*err*/) override {
        const std::filesystem::path rel(name);
        const std::string path = rel.is_absolute() || dir_.empty() ? name : (std::filesystem::path(dir_) / rel).string();
        std::string text;
        try {
            text = read_bytes(path);
        } catch (const InputError&) {
            failed_.push_back({path, "not found or unreadable"});
            return false;
        }
        int line = 0;
        if (!encoding_problem(text, &line).empty()) {
            failed_.push_back({path, "not ASCII/UTF-8 text (UTF-16?)"});
            return false;
        }
        strip_utf8_bom(text);
        const std::vector<MtlRecord> records = scan_mtl(path, text, warnings_);
        const size_t before = materials->size();
        notes_.resize(before);  // records of earlier files (already aligned; a no-op)
        std::istringstream in(text);
        std::string warn, err;
        tinyobj::LoadMtl(names, materials, &in, &warn, &err);
        for (size_t k = before; k < materials->size(); ++k) {
            const tinyobj::material_t& m = (*materials)[k];
            const size_t r = k - before;
            // The scan mirrors LoadMtl's records; should they ever disagree, trust tinyobjloader's values.
            const bool aligned = r < records.size() && records[r].name == m.name;
            notes_.push_back(aligned ? std::optional<MtlNotes>(records[r].notes) : std::nullopt);
            if (m.name.empty()) continue;
            // tinyobjloader's name map keeps the first record of a name: `usemtl` gets that one.
            const Where here{path, aligned ? records[r].line : 0};
            const auto [first, fresh] = first_def_.try_emplace(m.name, here);
            if (!fresh && warned_.insert(m.name).second) {
                const Where& w = first->second;
                const std::string at = w.line > 0 ? w.path + ":" + std::to_string(w.line) : w.path;
                add_warning(warnings_, here.path, here.line,
                            "material '" + m.name + "' is defined again (first at " + at +
                                "); faces use the first definition");
            }
        }
        for (const std::string* msg : {&warn, &err})
            for_each_line(*msg, [&](int, std::string_view m) {
                m = trim(m);
                if (!m.empty()) add_warning(warnings_, path, line_number_in(std::string(m)), std::string(m));
            });
        return true;
    }

    // The scan's notes for material `index` of tinyobjloader's vector, or null when there are none.
    const MtlNotes* notes(size_t index) const {
        return index < notes_.size() && notes_[index] ? &*notes_[index] : nullptr;
    }
    const std::vector<std::pair<std::string, std::string>>& failed() const { return failed_; }

private:
    struct Where {
        std::string path;
        int line;
    };
    std::string dir_;
    std::vector<std::string>* warnings_;
    std::vector<std::optional<MtlNotes>> notes_;  // per material record, in tinyobjloader's order
    std::map<std::string, Where> first_def_;      // the record `usemtl` resolves each name to
    std::set<std::string> warned_;                // names already reported as defined twice
    std::vector<std::pair<std::string, std::string>> failed_;  // (path, why)
};

glm::vec3 colour(const double* c, bool single) {
    return single ? glm::vec3(static_cast<float>(c[0])) : glm::vec3(glm::dvec3(c[0], c[1], c[2]));
}


// The medium under the surface: a named one (its 1/mm coefficients over
// subsurface_scale scene units per mm), then the explicit coefficients
// (per scene unit), each overriding the named medium's; σs' = σs(1 − g)
// (the similarity relation; with a named medium, g sets σs = σs'/(1 − g)).
// η is Ni when given, else the named medium's,
// else 1. Bad values were warned about by the scan and are left out.
Subsurface subsurface_of(const MtlNotes& n, bool ni_given, float ni) {
    Subsurface s;
    const auto given = [&](MtlField f) { return n.present[f] && !n.bad[f]; };
    if (const MeasuredMedium* m = n.ss_medium.empty() ? nullptr : find_medium(n.ss_medium)) {
        const double per_unit = 1.0 / (given(f_ss_scale) ? n.ss_scale : 1.0);
        s.present = true, s.medium = std::string(m->name), s.eta = m->eta;
        s.sigma_a = glm::vec3(glm::dvec3(m->sigma_a) * per_unit);
        s.sigma_s_prime = glm::vec3(glm::dvec3(m->sigma_s_prime) * per_unit);
    }
    const auto coefficients = [&](MtlField f, const glm::dvec3& c) {
        return n.single[f] ? glm::dvec3(c.x) : c;
    };
    const double g = given(f_ss_g) ? n.ss_g : 0.0;
    s.g = static_cast<float>(g);
    s.sigma_s = glm::vec3(glm::dvec3(s.sigma_s_prime) / (1.0 - g));  // a named medium keeps its σs'
    if (given(f_ss_sigma_a)) s.present = true, s.sigma_a = glm::vec3(coefficients(f_ss_sigma_a, n.ss_sigma_a));
    if (given(f_ss_sigma_s)) {
        const glm::dvec3 sigma_s = coefficients(f_ss_sigma_s, n.ss_sigma_s);
        s.present = true, s.sigma_s = glm::vec3(sigma_s), s.sigma_s_prime = glm::vec3(sigma_s * (1.0 - g));
    }
    if (ni_given) s.eta = ni;
    // Coefficients that overflow float are no medium at all (never Inf in the profiles).
    bool finite = std::isfinite(s.eta);
    for (int k = 0; k < 3; ++k)
        finite = finite && std::isfinite(s.sigma_a[k]) && std::isfinite(s.sigma_s_prime[k]) && std::isfinite(s.sigma_s[k]);
    if (!finite) s = Subsurface{};
    return s;
}

// One MTL record as a Material. Fields the scan marked bad, and values that
// overflow float, take the default material's value for that field. Without
// notes (the scan did not see the record) tinyobjloader's values stand.
Material to_material(const tinyobj::material_t& m, const MtlNotes* notes, const std::string& obj_path,
                     std::vector<std::string>* warnings) {
    const Material def = default_material();
    const MtlNotes none;
    const MtlNotes& n = notes ? *notes : none;
    Material out;
    out.name = m.name;
    // The scan flags bad text with its line; values it did not see (a record
    // it could not align) or that overflow float are checked here again,
    // against the same ranges, so a bad value never reaches the shader.
    auto unusable = [&](MtlField f, double x) {
        std::string why = mtl_range_problem(f, x);
        if (why.empty() && !std::isfinite(static_cast<float>(x))) why = "overflows float";
        if (!why.empty())
            add_warning(warnings, obj_path, 0, "material '" + m.name + "': a value " + why + "; using the default");
        return !why.empty();
    };
    auto pick3 = [&](MtlField f, const double* c, glm::vec3 fallback) {
        if (n.bad[f]) return fallback;
        for (int k = 0; k < 3; ++k)
            if (unusable(f, c[n.single[f] ? 0 : k])) return fallback;
        return colour(c, n.single[f]);
    };
    auto pick1 = [&](MtlField f, double x, float fallback) {
        if (n.bad[f] || unusable(f, x)) return fallback;
        return static_cast<float>(x);
    };
    out.ka = pick3(f_ka, m.ambient, def.ka);
    // A record without Kd has Kd 0 (README). tinyobjloader makes it 0.6 when
    // the record has a map_Kd, but only if no earlier record had a Kd (its
    // flag is not reset at newmtl); texture maps are ignored here anyway.
    // With a map_Kd and no Kd, the texture shows as it is (Kd 1): what the
    // file's author sees in the tools that wrote it.
    const glm::vec3 no_kd(m.diffuse_texname.empty() ? 0.0f : 1.0f);
    out.kd = !notes || n.present[f_kd] ? pick3(f_kd, m.diffuse, def.kd) : no_kd;
    out.ks = pick3(f_ks, m.specular, def.ks);
    out.ke = pick3(f_ke, m.emission, def.ke);
    // tinyobjloader's transmittance is 0 when Tf is absent; the Material default (1) means "no filter".
    out.tf = n.present[f_tf] ? pick3(f_tf, m.transmittance, def.tf) : def.tf;
    out.ns = pick1(f_ns, m.shininess, def.ns);
    out.ni = pick1(f_ni, m.ior, def.ni);
    // tinyobjloader folds `Tr` in as 1 - Tr, and `d` wins when both are given
    // (in either order); so only the flags of the statement that counts apply.
    out.d = pick1(n.present[f_d] || !n.present[f_tr] ? f_d : f_tr, m.dissolve, def.d);
    out.illum = n.bad[f_illum] || unusable(f_illum, m.illum) ? def.illum : m.illum;
    out.aniso = pick1(f_aniso, m.anisotropy, def.aniso);
    out.anisor = pick1(f_anisor, m.anisotropy_rotation, def.anisor);
    // Tf is only the glass filter (exporters write `Tf 1 1 1` on opaque
    // materials): a thin translucent sheet says `translucency` instead.
    if (n.present[f_kt]) out.kt = pick3(f_kt, &n.translucency.x, def.kt);
    out.subsurface = subsurface_of(n, n.present[f_ni] && !n.bad[f_ni], out.ni);
    return out;
}

// The map statements of one MTL record, as tinyobjloader parsed them.
std::vector<MapStatement> map_statements(const tinyobj::material_t& m, const MtlNotes* notes) {
    const std::pair<MapSlot, std::pair<const std::string*, const tinyobj::texture_option_t*>> maps[] = {
        {MapSlot::ka, {&m.ambient_texname, &m.ambient_texopt}},
        {MapSlot::kd, {&m.diffuse_texname, &m.diffuse_texopt}},
        {MapSlot::ks, {&m.specular_texname, &m.specular_texopt}},
        {MapSlot::ns, {&m.specular_highlight_texname, &m.specular_highlight_texopt}},
        {MapSlot::d, {&m.alpha_texname, &m.alpha_texopt}},
        {MapSlot::ke, {&m.emissive_texname, &m.emissive_texopt}},
        {MapSlot::bump, {&m.bump_texname, &m.bump_texopt}},
        {MapSlot::norm, {&m.normal_texname, &m.normal_texopt}},
    };
    std::vector<MapStatement> out;
    for (const auto& [slot, named] : maps) {
        const auto& [name, opt] = named;
        const int line = notes ? notes->map_line[static_cast<int>(slot)] : 0;
        if (name->empty() && line == 0) continue;  // no such statement
        TextureMap options;
        options.offset = glm::vec2(glm::dvec2(opt->origin_offset[0], opt->origin_offset[1]));
        options.scale = glm::vec2(glm::dvec2(opt->scale[0], opt->scale[1]));
        options.clamp = opt->clamp;
        options.bump_multiplier = static_cast<float>(opt->bump_multiplier);
        if (!all_finite(options.offset) || !all_finite(options.scale) || !std::isfinite(options.bump_multiplier))
            options.offset = glm::vec2(0.0f), options.scale = glm::vec2(1.0f), options.bump_multiplier = 1.0f;
        out.push_back({slot, *name, options, notes ? notes->mtl_path : std::string(), line});
    }
    return out;
}

// ---------------------------------------------------------------- tinyobjloader warnings

// Turns tinyobjloader's warnings into one-line warnings naming the file.
// Index warnings are dropped (every index is checked below, more precisely),
// unknown materials are reported once each, dropped short faces are counted.
void translate_warnings(const std::string& path, const std::string& warn, std::vector<std::string>* warnings,
                        int* short_faces) {
    std::set<std::string> unknown;
    for_each_line(warn, [&](int, std::string_view m) {
        m = trim(m);
        while (!m.empty() && m.front() == '.') m = trim(m.substr(1));
        if (m.empty()) return;
        constexpr std::string_view mat_prefix = "material [ '", mat_suffix = "' ] not found in .mtl";
        if (m.starts_with(mat_prefix) && m.ends_with(mat_suffix)) {
            const std::string name(m.substr(mat_prefix.size(), m.size() - mat_prefix.size() - mat_suffix.size()));
            if (unknown.insert(name).second)
                add_warning(warnings, path, 0, "unknown material '" + name + "' (usemtl); its faces use the default material");
            return;
        }
        if (m.starts_with("Degenerated face found")) { ++*short_faces; return; }
        if (m.starts_with("Failed to load material file") || m.starts_with("Vertex indices out of bounds") ||
            m.starts_with("Vertex normal indices out of bounds") ||
            m.starts_with("Vertex texcoord indices out of bounds"))
            return;
        const std::string s(m);
        add_warning(warnings, path, line_number_in(s), "tinyobjloader: " + s);
    });
}

// ---------------------------------------------------------------- load_obj, phase by phase
//
// load_obj runs the phases below in order; each takes what the ones before
// it produced as plain data. The order is part of the behaviour: a file
// with several problems reports the first phase's, and warnings come out
// in phase order.

// Phases 1 and 2, the text and tinyobjloader's parse, side by side: the
// pre-scan (obj_load_scan.hpp: encoding, every `v` and `f` line, the size
// limit) runs on its own thread and hands the parser only the text it has
// passed; its error, if any, comes first, as when it ran before the parse.
// The MTL files are read through `reader` on the way (its warnings held
// back until the scan has passed), tinyobjloader's messages turned into
// ours, and the coordinates checked once more as numbers (the pre-scan saw text).
// The coordinates checked as numbers: the pre-scan saw text.
void check_vertices_finite(const std::string& path, const obj_mesh::Parsed& p) {
    const std::vector<double>& xyz = p.attrib.vertices;
    for (size_t i = 0; i < xyz.size(); ++i)
        if (!std::isfinite(xyz[i]))
            throw InputError(path, obj_scan::vertex_line(path, i / 3), "vertex coordinate is not finite (NaN/Inf)");
}

// Phases 1 and 2 for a plain file (obj_load_plain.hpp), without
// tinyobjloader: the same arrays, the same errors (the pre-scan's first),
// no MTL files and no tinyobjloader warnings (a plain file has no cause
// for any). False when the text is not plain: `p` is then to be dropped.
bool parse_plain(const std::string& path, obj_mesh::Parsed& p) {
    obj_scan::ScannedObj text(path);
    if (!obj_plain::parse_plain_obj(text, p)) return false;  // the scan is abandoned with `text`
    p.has_s = text.finish().has_s;
    check_vertices_finite(path, p);
    return true;
}

obj_mesh::Parsed parse_obj(const std::string& path, std::vector<tinyobj::material_t>& materials,
                           MtlReader& reader, std::vector<std::string>& parse_warnings,
                           std::vector<std::string>* warnings) {
    obj_mesh::Parsed p;
    if (parse_plain(path, p)) return p;
    p = obj_mesh::Parsed{};  // not plain: tinyobjloader reads it from the start
    std::string warn, err;
    obj_scan::ScannedObj text(path);
    std::istream in(&text);
    const bool ok = tinyobj::LoadObj(&p.attrib, &p.shapes, &materials, &warn, &err, &in, &reader,
                                     /*triangulate=*/false, /*default_vcols_fallback=*/false);
    const obj_scan::ObjCounts counts = text.finish();
    p.has_s = counts.has_s;
    p.materials = materials.size();
    if (warnings) warnings->insert(warnings->end(), parse_warnings.begin(), parse_warnings.end());
    if (!ok) {
        const std::string msg = one_line(err);
        throw InputError(path, line_number_in(msg), "cannot parse: " + (msg.empty() ? "tinyobjloader failed" : printable(msg)));
    }
    for (const auto& [mtl, why] : reader.failed())
        add_warning(warnings, path, 0, "MTL file '" + mtl + "' " + why + "; using the default material");
    translate_warnings(path, warn, warnings, &p.short_faces);
    for (const obj_scan::IdleUsemtl& u : counts.idle_usemtl)  // an unknown one has its own warning above
        if (std::any_of(materials.begin(), materials.end(), [&](const tinyobj::material_t& m) { return m.name == u.name; }))
            add_warning(warnings, path, u.line, obj_scan::idle_usemtl_message(u));
    if (!err.empty()) add_warning(warnings, path, line_number_in(err), "tinyobjloader: " + one_line(err));
    check_vertices_finite(path, p);
    return p;
}

// Phase 9, what was repaired on the way, one warning per kind, after the
// mesh is complete (so the counts are final).
void warn_repairs(const std::string& path, const obj_mesh::Repairs& r, std::vector<std::string>* warnings) {
    if (r.degenerate > 0)
        add_warning(warnings, path, 0, "dropped " + std::to_string(r.degenerate) +
                                           " degenerate face(s) (fewer than 3 distinct corners or zero area)");
    if (r.missing_vn_faces > 0)
        add_warning(warnings, path, 0, std::to_string(r.missing_vn_faces) +
                                           " face(s) have missing or out-of-range vn indices; using computed normals for them");
    if (r.zero_vn > 0)
        add_warning(warnings, path, 0, std::to_string(r.zero_vn) +
                                           " face corner(s) use a vn that cannot be normalised (zero length); using computed normals there");
    if (r.bad_vt > 0)
        add_warning(warnings, path, 0, std::to_string(r.bad_vt) + " texcoord index(es) out of range; using (0, 0)");
    if (r.nonfinite_vt > 0)
        add_warning(warnings, path, 0, std::to_string(r.nonfinite_vt) + " texcoord(s) not finite; using (0, 0)");
}

}  // namespace

Material load_material(const std::string& mtl_path, const std::string& name, std::vector<SharedTexture>& textures,
                       std::vector<std::string>* warnings) {
    MtlReader reader("", warnings);
    std::vector<tinyobj::material_t> materials;
    std::map<std::string, int> names;
    std::string warn, err;
    if (!reader(mtl_path, &materials, &names, &warn, &err))
        throw InputError(mtl_path, 0, reader.failed().empty() ? "unreadable" : reader.failed().front().second);
    for (size_t i = 0; i < materials.size(); ++i) {
        if (!name.empty() && materials[i].name != name) continue;
        Material m = to_material(materials[i], reader.notes(i), mtl_path, warnings);
        TextureCache cache;
        for (const MapStatement& st : map_statements(materials[i], reader.notes(i)))
            attach_map(m, st, cache, textures, warnings);
        return m;
    }
    throw InputError(mtl_path, 0, name.empty() ? std::string("defines no material")
                                               : "defines no material '" + name + "'");
}

Mesh load_obj(const std::string& path, const ModelPlacement& placement, std::vector<std::string>* warnings,
              WorldOrigin* origin) {
    std::vector<std::string> parse_warnings;  // the MTL files' (held back until the scan has passed)
    MtlReader reader(std::filesystem::path(path).parent_path().string(), &parse_warnings);
    std::vector<tinyobj::material_t> materials;
    obj_mesh::Parsed parsed = parse_obj(path, materials, reader, parse_warnings, warnings);
    Mesh out;
    obj_mesh::Repairs repairs;
    bool default_used = false;
    obj_mesh::build_mesh(path, parsed, placement, origin, warnings, out, repairs, default_used);

    TextureCache textures;
    for (size_t i = 0; i < materials.size(); ++i) {
        Material m = to_material(materials[i], reader.notes(i), path, warnings);
        for (const MapStatement& st : map_statements(materials[i], reader.notes(i)))
            attach_map(m, st, textures, out.textures, warnings);
        out.materials.push_back(std::move(m));
    }
    if (default_used) out.materials.push_back(default_material());
    warn_repairs(path, repairs, warnings);
    return out;
}

}  // namespace shadelab
