// obj_load.cpp — Wavefront OBJ + MTL in, through tinyobjloader's double build.
//
// tinyobjloader parses the text (with triangulate=false); everything it
// leaves unchecked is checked here: every face index is bounds-checked,
// polygons are triangulated in their own plane (its own triangulation drops
// triangles of concave polygons), and a cheap text pre-scan catches what
// its number parser silently turns into 0 (`nan`, garbage) so that bad
// coordinates and material values are reported with their line.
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
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <unordered_map>

#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "shadelab/limits.hpp"
#include "base/basics.hpp"
#include "scene/mtl_maps.hpp"
#include "scene/subsurface_media.hpp"

namespace shadelab {

namespace {

// ---------------------------------------------------------------- text helpers

bool is_blank(char c) { return c == ' ' || c == '\t'; }

std::string_view trim(std::string_view s) {
    while (!s.empty() && (is_blank(s.front()) || s.front() == '\r' || s.front() == '\n')) s.remove_prefix(1);
    while (!s.empty() && (is_blank(s.back()) || s.back() == '\r' || s.back() == '\n')) s.remove_suffix(1);
    return s;
}

// Splits text into lines the way tinyobjloader does ("\n", "\r\n" or a lone "\r").
template <typename F>
void for_each_line(std::string_view text, F&& f) {
    int line = 0;
    size_t i = 0;
    while (i < text.size()) {
        size_t j = i;
        while (j < text.size() && text[j] != '\n' && text[j] != '\r') ++j;
        f(++line, text.substr(i, j - i));
        if (j < text.size() && text[j] == '\r' && j + 1 < text.size() && text[j + 1] == '\n') ++j;
        i = j + 1;
    }
}

std::vector<std::string_view> split_blanks(std::string_view s) {
    std::vector<std::string_view> out;
    size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && is_blank(s[i])) ++i;
        size_t j = i;
        while (j < s.size() && !is_blank(s[j])) ++j;
        if (j > i) out.push_back(s.substr(i, j - i));
        i = j;
    }
    return out;
}

// Parses a whole token as a number (strtod syntax, also `nan`/`inf`).
// Returns false when the token is not a number at all.
bool parse_number(std::string_view tok, double& out) {
    if (tok.size() > 1 && tok[0] == '+') tok.remove_prefix(1);  // from_chars rejects a leading '+'
    const char* end = tok.data() + tok.size();
    auto [ptr, ec] = std::from_chars(tok.data(), end, out);
    if (ptr != end) return false;
    if (ec == std::errc::result_out_of_range) {
        // Overflow gives +-HUGE_VAL (not finite), underflow a tiny number: as strtod.
        out = std::strtod(std::string(tok).c_str(), nullptr);
        return true;
    }
    return ec == std::errc();
}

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


// Warnings quote the file's own text (values, material names, tinyobjloader's
// messages): printable() keeps each one printable line (error.hpp).
void add_warning(std::vector<std::string>* warnings, const std::string& file, int line, const std::string& msg) {
    if (warnings) warnings->push_back(printable(InputError::format(file, line, msg)));
}

// ---------------------------------------------------------------- file bytes

// Reads a whole file. Throws InputError when it is missing, unreadable or not
// a regular file: a device (a symlink to /dev/zero) would be read until memory
// runs out and a FIFO would block, so only regular files (after following
// symlinks) are opened at all.
std::string read_bytes(const std::string& path) {
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (std::filesystem::is_directory(st)) throw InputError(path, 0, "is a directory, not an OBJ file");
    // A missing file (or one whose status cannot be read) falls through to the open, which says why.
    if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
        throw InputError(path, 0, "not a regular file");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, 0, std::string("cannot open file: ") + std::strerror(errno));
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw InputError(path, 0, "cannot read file");
    return ss.str();
}

// Empty when the bytes look like ASCII/UTF-8 text, else why they do not.
// A UTF-16 file parses as garbage in tinyobjloader, so it is caught up front.
std::string encoding_problem(std::string_view bytes, int* line) {
    *line = 0;
    if (bytes.size() >= 2 && ((bytes[0] == '\xFF' && bytes[1] == '\xFE') || (bytes[0] == '\xFE' && bytes[1] == '\xFF')))
        return "file is UTF-16 (byte-order mark found); save it as UTF-8 or ASCII";
    const size_t nul = bytes.find('\0');
    if (nul != std::string_view::npos) {
        *line = 1 + static_cast<int>(std::count(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(nul), '\n'));
        return "file contains NUL bytes (UTF-16 or binary?); save it as UTF-8 or ASCII text";
    }
    return {};
}

// Drops a UTF-8 byte-order mark, which tinyobjloader would glue onto the first keyword.
void strip_utf8_bom(std::string& s) {
    if (s.size() >= 3 && s.compare(0, 3, "\xEF\xBB\xBF") == 0) s.erase(0, 3);
}

// ---------------------------------------------------------------- OBJ pre-scan

// Line numbers of the `v` lines and of the `f` lines with 3+ corners, in
// file order, so a vertex or face tinyobjloader hands back by position can
// be traced to its line.
struct ObjLines {
    std::vector<int> v;
    std::vector<int> f;
    bool has_s = false;  // some `s` statement: smoothing groups are explicit
};

// Why one face index (the text between slashes) is unusable, or empty when it
// is a whole, nonzero number within int range.
std::string face_index_problem(std::string_view s) {
    if (s.size() > 1 && s[0] == '+' && s[1] >= '0' && s[1] <= '9') s.remove_prefix(1);  // from_chars rejects '+'
    int x = 0;
    const char* end = s.data() + s.size();
    auto [ptr, ec] = std::from_chars(s.data(), end, x);
    if (ec == std::errc::result_out_of_range && ptr == end) return "index " + printable(s) + " is out of range";
    if (ec != std::errc() || ptr != end) return "index '" + printable(s) + "' is not a whole number";
    if (x == 0) return "zero value for face index (OBJ indices start at 1)";
    return {};
}

// Why one `f` corner token is not v, v/vt, v//vn or v/vt/vn with usable
// indices, or empty when it is. tinyobjloader reads each index with atoi,
// which stops at the first non-digit (`1x` = 1, `3.7e5` = 3) and wraps
// values beyond int (`4294967299` = 3), so the token is checked whole here.
std::string face_corner_problem(std::string_view tok) {
    std::vector<std::string_view> part;
    for (size_t i = 0;;) {
        const size_t slash = tok.find('/', i);
        part.push_back(tok.substr(i, slash == std::string_view::npos ? std::string_view::npos : slash - i));
        if (slash == std::string_view::npos) break;
        i = slash + 1;
    }
    const bool shape_ok = part.size() <= 3 && !part.front().empty() && !part.back().empty() &&
                          (part.size() != 2 || !part[1].empty());
    if (!shape_ok) return "expected v, v/vt, v//vn or v/vt/vn";
    for (size_t k = 0; k < part.size(); ++k) {
        if (part[k].empty()) continue;  // the vt of v//vn
        if (std::string why = face_index_problem(part[k]); !why.empty()) return why;
    }
    return {};
}

// Also rejects a `v` line whose coordinates are not three finite numbers:
// tinyobjloader would turn `nan` or garbage into 0 without a word; and an
// `f` line with a corner that is not a valid index triple (see above).
// `l` and `p` lines are left to tinyobjloader: only faces are drawn.
ObjLines prescan_obj(const std::string& path, std::string_view text) {
    ObjLines lines;
    for_each_line(text, [&](int line, std::string_view s) {
        size_t i = 0;
        while (i < s.size() && is_blank(s[i])) ++i;
        if (i + 1 >= s.size() || !is_blank(s[i + 1])) return;
        if (s[i] == 's') lines.has_s = true;
        if (s[i] == 'f') {
            const auto tok = split_blanks(s.substr(i + 1));
            for (std::string_view t : tok)
                if (const std::string why = face_corner_problem(t); !why.empty())
                    throw InputError(path, line, "face corner '" + printable(t) + "': " + why);
            if (tok.size() >= 3) lines.f.push_back(line);
            return;
        }
        if (s[i] != 'v') return;
        lines.v.push_back(line);
        const auto tok = split_blanks(s.substr(i + 1));
        if (tok.size() < 3) throw InputError(path, line, "vertex needs 3 coordinates (v x y z)");
        for (size_t k = 0; k < 3; ++k) {
            double x = 0.0;
            if (!parse_number(tok[k], x))
                throw InputError(path, line, "vertex coordinate '" + printable(tok[k]) + "' is not a number");
            if (!std::isfinite(x))
                throw InputError(path, line, "vertex coordinate '" + printable(tok[k]) + "' is not finite (NaN/Inf)");
        }
    });
    return lines;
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

// ---------------------------------------------------------------- faces and vertices

struct Corner {
    int v, vn, vt;  // vn, vt: -1 when absent (or unusable)
};

struct Polygon {
    uint32_t first, count;  // into the corner array
    int material;           // -1: the default material
    uint32_t group;         // smoothing group, 0 = off
    bool file_normals;      // every corner has a valid vn index
};

// The normal a corner takes: a file `vn` (>= 0) or computed slot s (-1 - s).
using NormalSource = int64_t;

struct VertexKey {
    int v;
    NormalSource normal;
    int vt;
    bool operator==(const VertexKey&) const = default;
};
struct VertexKeyHash {
    size_t operator()(const VertexKey& k) const {
        // hash_combine (as in Boost) of the three fields.
        uint64_t h = 1469598103934665603ull;
        for (uint64_t x : {uint64_t(uint32_t(k.v)), uint64_t(k.normal), uint64_t(uint32_t(k.vt))}) {
            h ^= x + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
        }
        return static_cast<size_t>(h);
    }
};

// A computed-normal slot: one position within one smoothing group (a real
// group id), one flat face (flat_face_bit | face), or the implicit group.
constexpr uint64_t flat_face_bit = uint64_t(1) << 32, implicit_group_bit = uint64_t(1) << 33;
struct SlotKey {
    int v;
    uint64_t tag;
    bool operator==(const SlotKey&) const = default;
};
struct SlotKeyHash {
    size_t operator()(const SlotKey& k) const {
        return std::hash<uint64_t>()(k.tag * 0x9e3779b97f4a7c15ull ^ uint64_t(uint32_t(k.v)));
    }
};

// The fit of ModelPlacement: bbox centre to the origin, then a uniform scale
// that puts the farthest vertex on the unit sphere. Any finite coordinates
// work (1e-170 or 1e300): the offsets from the centre are halved (so that
// p - centre cannot overflow) and divided by a power of two near the largest
// of them (exact) before they are squared, so |d|^2 neither overflows nor underflows.
glm::dmat4 fit_matrix(const std::vector<double>& xyz, const std::vector<char>& used) {
    constexpr double infinity = std::numeric_limits<double>::infinity();
    auto at = [&](size_t i) { return glm::dvec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]); };
    glm::dvec3 lo(infinity), hi(-infinity);
    for (size_t i = 0; i < used.size(); ++i)
        if (used[i]) {
            lo = glm::min(lo, at(i));
            hi = glm::max(hi, at(i));
        }
    if (!(lo.x <= hi.x)) return glm::dmat4(1.0);  // no vertex used
    const glm::dvec3 centre = 0.5 * lo + 0.5 * hi;  // midpoint; lo + hi could overflow
    auto half_offset = [&](size_t i) { return 0.5 * at(i) - 0.5 * centre; };  // (p - centre) / 2
    double big = 0.0;
    for (size_t i = 0; i < used.size(); ++i)
        if (used[i]) {
            const glm::dvec3 h = glm::abs(half_offset(i));
            big = std::max({big, h.x, h.y, h.z});
        }
    if (!(big > 0.0)) {  // a single point: move it to the origin, no scale
        glm::dmat4 m(1.0);
        m[3] = glm::dvec4(-centre, 1.0);
        return m;
    }
    const int e = std::ilogb(big);  // h / 2^e has its largest coordinate in [1, 2)
    double r2 = 0.0;  // (largest |p - centre| / 2^(e+1))^2
    for (size_t i = 0; i < used.size(); ++i)
        if (used[i]) {
            const glm::dvec3 h = half_offset(i);
            const glm::dvec3 d(std::ldexp(h.x, -e), std::ldexp(h.y, -e), std::ldexp(h.z, -e));
            r2 = std::max(r2, glm::dot(d, d));
        }
    // Uniform scale s = 1 / max|p - centre| = 2^-(e+1) / sqrt(r2).
    const double s = std::ldexp(1.0 / std::sqrt(r2), -(e + 1));
    glm::dmat4 m(s);  // uniform scale ...
    m[3] = glm::dvec4(-s * centre, 1.0);  // ... after moving the centre to the origin
    return m;
}

// ---------------------------------------------------------------- load_obj, phase by phase
//
// load_obj runs the phases below in order; each takes what the ones before
// it produced as plain data. The order is part of the behaviour: a file
// with several problems reports the first phase's, and warnings come out
// in phase order.

// Phase 1, the text: bytes read, encoding checked, the pre-scan done (which
// throws on a bad `v` or `f` line), the size limit enforced.
struct ObjText {
    std::string text;
    ObjLines lines;
};

ObjText read_obj_text(const std::string& path) {
    ObjText obj{read_bytes(path), {}};
    int bad_line = 0;
    if (const std::string why = encoding_problem(obj.text, &bad_line); !why.empty())
        throw InputError(path, bad_line, why);
    strip_utf8_bom(obj.text);
    obj.lines = prescan_obj(path, obj.text);
    // Each face is at least one triangle: refuse a too-large model before tinyobjloader allocates for it.
    if (obj.lines.f.size() > max_scene_triangles)
        throw InputError(path, 0, "has " + std::to_string(obj.lines.f.size()) + " faces; a scene may have at most " +
                                      std::to_string(max_scene_triangles) + " triangles (max_scene_triangles)");
    return obj;
}

// Phase 2, tinyobjloader's parse (the MTL files are read through `reader`
// on the way), its messages turned into ours, and the coordinates checked
// once more as numbers (the pre-scan saw text).
struct ParsedObj {
    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    int degenerate = 0;  // faces dropped so far (tinyobjloader's short faces); triangulation adds to it
    int nv = 0, nn = 0, nt = 0;  // vertex, normal and texcoord counts
};

ParsedObj parse_obj(const std::string& path, const ObjText& obj, MtlReader& reader,
                    std::vector<std::string>* warnings) {
    ParsedObj p;
    std::string warn, err;
    std::istringstream in(obj.text);
    const bool ok = tinyobj::LoadObj(&p.attrib, &p.shapes, &p.materials, &warn, &err, &in, &reader,
                                     /*triangulate=*/false, /*default_vcols_fallback=*/false);
    if (!ok) {
        const std::string msg = one_line(err);
        throw InputError(path, line_number_in(msg), "cannot parse: " + (msg.empty() ? "tinyobjloader failed" : printable(msg)));
    }
    for (const auto& [mtl, why] : reader.failed())
        add_warning(warnings, path, 0, "MTL file '" + mtl + "' " + why + "; using the default material");
    translate_warnings(path, warn, warnings, &p.degenerate);
    if (!err.empty()) add_warning(warnings, path, line_number_in(err), "tinyobjloader: " + one_line(err));

    p.nv = static_cast<int>(p.attrib.vertices.size() / 3);
    p.nn = static_cast<int>(p.attrib.normals.size() / 3);
    p.nt = static_cast<int>(p.attrib.texcoords.size() / 2);
    for (size_t i = 0; i < p.attrib.vertices.size(); ++i)
        if (!std::isfinite(p.attrib.vertices[i])) {
            const size_t k = i / 3;
            throw InputError(path, k < obj.lines.v.size() ? obj.lines.v[k] : 0, "vertex coordinate is not finite (NaN/Inf)");
        }
    return p;
}

// Phase 3, the faces: every polygon with its corners, every index
// bounds-checked (tinyobjloader resolves relative indices against whatever
// it has read, even an empty array), unusable vn/vt indices dropped and counted.
struct Faces {
    std::vector<Corner> corners;
    std::vector<Polygon> polys;
    size_t line_elements = 0, point_vertices = 0;  // `l` and `p`: read by tinyobjloader, never drawn
    int missing_vn_faces = 0, bad_vt = 0;
};

// One face of a shape: its corners appended from mesh.indices[at...].
void gather_face(const std::string& path, const ParsedObj& p, const tinyobj::mesh_t& mesh, size_t f, int line,
                 size_t& at, Faces& out) {
    Polygon poly{static_cast<uint32_t>(out.corners.size()), mesh.num_face_vertices[f], -1,
                 f < mesh.smoothing_group_ids.size() ? mesh.smoothing_group_ids[f] : 0u, true};
    const int mat = f < mesh.material_ids.size() ? mesh.material_ids[f] : -1;
    poly.material = mat >= 0 && mat < static_cast<int>(p.materials.size()) ? mat : -1;
    bool any_vn = false;
    for (uint32_t k = 0; k < poly.count; ++k, ++at) {
        const tinyobj::index_t& ix = mesh.indices[at];
        if (ix.vertex_index < 0 || ix.vertex_index >= p.nv)
            throw InputError(path, line, "face vertex index out of range (the file has " + std::to_string(p.nv) +
                                             " vertices)");
        Corner c{ix.vertex_index, ix.normal_index, ix.texcoord_index};
        any_vn = any_vn || c.vn != -1;
        if (c.vn < 0 || c.vn >= p.nn) c.vn = -1;
        if (c.vt != -1 && (c.vt < 0 || c.vt >= p.nt)) { ++out.bad_vt; c.vt = -1; }
        poly.file_normals = poly.file_normals && c.vn >= 0;
        out.corners.push_back(c);
    }
    if (!poly.file_normals && (p.nn > 0 || any_vn)) ++out.missing_vn_faces;
    out.polys.push_back(poly);
}

Faces gather_faces(const std::string& path, const ParsedObj& p, const ObjLines& lines,
                   std::vector<std::string>* warnings) {
    Faces out;
    size_t face_ordinal = 0;  // across shapes, in file order: indexes lines.f
    for (const auto& shape : p.shapes) {
        const auto& mesh = shape.mesh;
        out.line_elements += shape.lines.num_line_vertices.size();
        out.point_vertices += shape.points.indices.size();
        size_t total = 0;
        for (unsigned char c : mesh.num_face_vertices) total += c;
        if (total != mesh.indices.size())
            throw InputError(path, 0, "a face has more than 255 corners (tinyobjloader's limit)");
        size_t at = 0;
        for (size_t f = 0; f < mesh.num_face_vertices.size(); ++f, ++face_ordinal)
            gather_face(path, p, mesh, f, face_ordinal < lines.f.size() ? lines.f[face_ordinal] : 0, at, out);
    }
    const bool only_lines_points = out.line_elements + out.point_vertices > 0;
    if (out.polys.empty())
        throw InputError(path, 0, only_lines_points
                                      ? "no faces (only lines/points, which are not drawn): nothing to render"
                                      : "no faces: nothing to render");
    if (only_lines_points)
        add_warning(warnings, path, 0, "ignored " + std::to_string(out.line_elements) + " line (l) and " +
                                           std::to_string(out.point_vertices) +
                                           " point (p) element(s): only faces are drawn");
    return out;
}

// Phase 4, the placement: used vertices in world space (double, then
// relative to the world origin), file normals in world space.
struct Placed {
    std::vector<glm::dvec3> world;        // per file vertex (0 for unused ones)
    std::vector<glm::dvec3> file_normal;  // per file vn, unit; 0 where it cannot be normalised
    bool mirror = false;                  // the transform mirrors: triangles are wound back
};

// The first model chooses the world origin (WorldOrigin): its placed bbox
// centre, when the model is far from the origin compared with its size.
void choose_world_origin(WorldOrigin* origin, const glm::dvec3& lo, const glm::dvec3& hi) {
    if (!origin || origin->chosen) return;
    origin->chosen = true;
    const glm::dvec3 centre = 0.5 * (lo + hi);
    const glm::dvec3 size = hi - lo;
    const double extent = std::max(size.x, std::max(size.y, size.z));
    const double distance = std::max(std::fabs(centre.x), std::max(std::fabs(centre.y), std::fabs(centre.z)));
    if (std::isfinite(distance) && std::isfinite(extent) && distance > 1024.0 * extent) origin->at = centre;
}

// Positions of the used vertices through `model`, minus the world origin;
// a vertex that leaves the float range is an error (with its `v` line).
std::vector<glm::dvec3> place_positions(const std::string& path, const std::vector<double>& xyz,
                                        const std::vector<char>& used, const glm::dmat4& model,
                                        const ObjLines& lines, WorldOrigin* origin) {
    std::vector<glm::dvec3> world(used.size(), glm::dvec3(0.0));
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < used.size(); ++i)
        if (used[i]) {
            const glm::dvec4 p = model * glm::dvec4(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], 1.0);
            world[i] = glm::dvec3(p);
            lo = glm::min(lo, world[i]), hi = glm::max(hi, world[i]);
        }
    choose_world_origin(origin, lo, hi);
    const glm::dvec3 shift = origin ? origin->at : glm::dvec3(0.0);
    for (size_t i = 0; i < used.size(); ++i)
        if (used[i]) {
            world[i] -= shift;  // in double, before any float rounding (see WorldOrigin)
            if (!all_finite(glm::vec3(world[i])))
                throw InputError(path, i < lines.v.size() ? lines.v[i] : 0,
                                 "the placement makes this vertex non-finite in float");
        }
    return world;
}

Placed place_model(const std::string& path, const ParsedObj& p, const Faces& faces, const ObjLines& lines,
                   const ModelPlacement& placement, WorldOrigin* origin) {
    // Only vertices some face uses are placed (and fitted): stray ones must not move the fit.
    std::vector<char> used(static_cast<size_t>(p.nv), 0);
    for (const Corner& c : faces.corners) used[static_cast<size_t>(c.v)] = 1;
    const glm::dmat4 model =
        placement.fit ? placement.transform * fit_matrix(p.attrib.vertices, used) : placement.transform;
    const glm::dmat3 linear(placement.transform);
    const double det = glm::determinant(linear);
    const bool normals_usable = std::isfinite(det) && det != 0.0;
    // Normals transform with the inverse transpose (the fit is a uniform scale: no effect on directions).
    const glm::dmat3 normal_matrix = normals_usable ? glm::transpose(glm::inverse(linear)) : glm::dmat3(1.0);
    Placed out;
    out.mirror = det < 0.0;  // a mirroring transform flips the winding: swap it back
    out.world = place_positions(path, p.attrib.vertices, used, model, lines, origin);
    // File normals in world space; zero (unusable) when they cannot be normalised.
    const std::vector<double>& vn = p.attrib.normals;
    out.file_normal.assign(static_cast<size_t>(p.nn), glm::dvec3(0.0));
    for (size_t i = 0; i < out.file_normal.size(); ++i) {
        const glm::dvec3 n = normal_matrix * glm::dvec3(vn[3 * i], vn[3 * i + 1], vn[3 * i + 2]);
        const double len = glm::length(n);
        if (normals_usable && std::isfinite(len) && len > 0.0) out.file_normal[i] = n / len;
    }
    return out;
}

// Phase 5, triangulation: each polygon in its own plane, in file
// coordinates (double), so the placement cannot change which triangles a
// polygon becomes. Degenerate polygons are dropped and counted.
struct Tri {
    uint32_t c[3];  // corner ids
    uint32_t poly;
};

std::vector<Tri> triangulate_faces(const std::string& path, const std::vector<double>& xyz, const Faces& faces,
                                   bool mirror, int& degenerate) {
    std::vector<Tri> tris;
    tris.reserve(faces.polys.size() * 2);
    std::vector<glm::dvec3> pc;
    for (uint32_t pi = 0; pi < faces.polys.size(); ++pi) {
        const Polygon& p = faces.polys[pi];
        pc.clear();
        for (uint32_t k = 0; k < p.count; ++k) {
            const auto v = static_cast<size_t>(faces.corners[p.first + k].v);
            pc.emplace_back(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
        }
        const auto local = triangulate_polygon(pc);
        if (local.empty()) { ++degenerate; continue; }
        for (const glm::uvec3& t : local) {
            Tri tri{{p.first + t.x, p.first + t.y, p.first + t.z}, pi};
            if (mirror) std::swap(tri.c[1], tri.c[2]);
            tris.push_back(tri);
        }
    }
    if (tris.empty())
        throw InputError(path, 0, "no faces left: all " + std::to_string(degenerate) + " faces are degenerate");
    return tris;
}

// Phase 6, where each corner's normal comes from: its file vn, or a
// computed slot shared by the corners at one position within one smoothing
// group (`s off`: one face). A file without any `s` statement is smooth
// throughout: one implicit group.
struct NormalSources {
    std::vector<NormalSource> source;  // per corner
    size_t slots = 0;                  // computed-normal slots
    int zero_vn = 0;                   // corners whose vn cannot be normalised (they get a slot)
};

NormalSources assign_normal_sources(const Faces& faces, const Placed& placed, bool has_s) {
    NormalSources out;
    out.source.assign(faces.corners.size(), 0);
    std::unordered_map<SlotKey, uint32_t, SlotKeyHash> slot_of;
    for (uint32_t pi = 0; pi < faces.polys.size(); ++pi) {
        const Polygon& p = faces.polys[pi];
        for (uint32_t k = 0; k < p.count; ++k) {
            const Corner& c = faces.corners[p.first + k];
            if (p.file_normals) {
                if (placed.file_normal[static_cast<size_t>(c.vn)] != glm::dvec3(0.0)) {
                    out.source[p.first + k] = c.vn;
                    continue;
                }
                ++out.zero_vn;
            }
            const uint64_t tag = !has_s ? implicit_group_bit : p.group != 0 ? p.group : (flat_face_bit | pi);
            const auto [it, fresh] = slot_of.try_emplace(SlotKey{c.v, tag}, static_cast<uint32_t>(slot_of.size()));
            (void)fresh;
            out.source[p.first + k] = -1 - static_cast<NormalSource>(it->second);
        }
    }
    out.slots = slot_of.size();
    return out;
}

// Phase 7, the computed normals: area-weighted per slot, in world space
// (rules: NormalAccumulator); corners with a file vn take no part.
std::vector<glm::vec3> slot_normals(const std::vector<Tri>& tris, const NormalSources& ns,
                                    const std::vector<Corner>& corners, const std::vector<glm::dvec3>& world) {
    NormalAccumulator normals(ns.slots);
    for (const Tri& t : tris) {
        glm::uvec3 slots(NormalAccumulator::no_slot);
        for (int k = 0; k < 3; ++k)
            if (ns.source[t.c[k]] < 0) slots[k] = static_cast<uint32_t>(-1 - ns.source[t.c[k]]);
        normals.add(slots, world[size_t(corners[t.c[0]].v)], world[size_t(corners[t.c[1]].v)],
                    world[size_t(corners[t.c[2]].v)]);
    }
    std::vector<glm::vec3> out(normals.size());
    for (size_t s = 0; s < out.size(); ++s) out[s] = normals.resolve(s);
    return out;
}

// Phase 8, the output vertices: one per distinct (position, normal source,
// texcoord), made the first time a triangle corner asks for it, so the
// vertex order follows the triangle order.
class VertexMaker {
public:
    VertexMaker(const ParsedObj& p, const Faces& faces, const Placed& placed, const NormalSources& ns,
                const std::vector<glm::vec3>& slot_normal, Mesh& out)
        : p_(p), faces_(faces), placed_(placed), ns_(ns), slot_normal_(slot_normal), out_(out) {
        vertex_of_.reserve(faces.corners.size());
    }

    // The output vertex of corner `ci`.
    uint32_t operator()(uint32_t ci) {
        const Corner& c = faces_.corners[ci];
        const NormalSource src = ns_.source[ci];
        const auto [it, fresh] = vertex_of_.try_emplace(VertexKey{c.v, src, c.vt}, static_cast<uint32_t>(out_.positions.size()));
        if (!fresh) return it->second;
        out_.positions.push_back(glm::vec3(placed_.world[static_cast<size_t>(c.v)]));
        out_.normals.push_back(src >= 0 ? glm::vec3(placed_.file_normal[static_cast<size_t>(src)])
                                        : slot_normal_[static_cast<size_t>(-1 - src)]);
        if (p_.nt > 0) out_.texcoords.push_back(texcoord(c.vt));
        return it->second;
    }
    int nonfinite_vt() const { return nonfinite_vt_; }

private:
    // (0, 0) for a corner without vt and for a vt that does not fit a float (counted).
    glm::vec2 texcoord(int vt) {
        const std::vector<double>& uv = p_.attrib.texcoords;
        glm::vec2 t(0.0f);
        if (vt >= 0) t = glm::vec2(glm::dvec2(uv[2 * size_t(vt)], uv[2 * size_t(vt) + 1]));
        if (!std::isfinite(t.x) || !std::isfinite(t.y)) { ++nonfinite_vt_; t = glm::vec2(0.0f); }
        return t;
    }

    const ParsedObj& p_;
    const Faces& faces_;
    const Placed& placed_;
    const NormalSources& ns_;
    const std::vector<glm::vec3>& slot_normal_;
    Mesh& out_;
    std::unordered_map<VertexKey, uint32_t, VertexKeyHash> vertex_of_;
    int nonfinite_vt_ = 0;
};

// The triangles with their materials: the file's (converted in file order,
// so their warnings come in that order), then the default material,
// appended once, the first time a face without one is met.
void emit_triangles(const std::vector<Tri>& tris, const Faces& faces, VertexMaker& vertex, Mesh& out) {
    uint32_t default_index = UINT32_MAX;
    out.triangles.reserve(tris.size());
    out.material_of.reserve(tris.size());
    for (const Tri& t : tris) {
        out.triangles.push_back({vertex(t.c[0]), vertex(t.c[1]), vertex(t.c[2])});
        const int m = faces.polys[t.poly].material;
        if (m < 0 && default_index == UINT32_MAX) {
            default_index = static_cast<uint32_t>(out.materials.size());
            out.materials.push_back(default_material());
        }
        out.material_of.push_back(m >= 0 ? static_cast<uint32_t>(m) : default_index);
    }
}

// Phase 9, what was repaired on the way, one warning per kind, after the
// mesh is complete (so the counts are final).
struct Repairs {
    int degenerate, missing_vn_faces, zero_vn, bad_vt, nonfinite_vt;
};

void warn_repairs(const std::string& path, const Repairs& r, std::vector<std::string>* warnings) {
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
    const ObjText obj = read_obj_text(path);
    MtlReader reader(std::filesystem::path(path).parent_path().string(), warnings);
    ParsedObj parsed = parse_obj(path, obj, reader, warnings);
    const Faces faces = gather_faces(path, parsed, obj.lines, warnings);
    const Placed placed = place_model(path, parsed, faces, obj.lines, placement, origin);
    const std::vector<Tri> tris = triangulate_faces(path, parsed.attrib.vertices, faces, placed.mirror, parsed.degenerate);
    const NormalSources sources = assign_normal_sources(faces, placed, obj.lines.has_s);
    const std::vector<glm::vec3> slot_normal = slot_normals(tris, sources, faces.corners, placed.world);

    Mesh out;
    TextureCache textures;
    for (size_t i = 0; i < parsed.materials.size(); ++i) {
        Material m = to_material(parsed.materials[i], reader.notes(i), path, warnings);
        for (const MapStatement& st : map_statements(parsed.materials[i], reader.notes(i)))
            attach_map(m, st, textures, out.textures, warnings);
        out.materials.push_back(std::move(m));
    }
    VertexMaker vertex(parsed, faces, placed, sources, slot_normal, out);
    emit_triangles(tris, faces, vertex, out);
    warn_repairs(path, {parsed.degenerate, faces.missing_vn_faces, sources.zero_vn, faces.bad_vt, vertex.nonfinite_vt()},
                 warnings);
    return out;
}

}  // namespace shadelab
