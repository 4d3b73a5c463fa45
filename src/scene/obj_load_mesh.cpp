// obj_load_mesh.cpp — build_mesh of obj_load_mesh.hpp.
//
// The passes, each over flat arrays: (1) the file normals placed in
// world space, in place; (2) the faces, shape by shape: indices checked,
// polygons triangulated, corners deduplicated into output vertices (a
// chain per file vertex: no hashing, no per-face allocation), each
// shape's arrays freed once read; (3) the positions placed, in place;
// (4) the computed normals and (5) the float vertex arrays, together on
// two workers.
#include "scene/obj_load_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <thread>
#include <unordered_map>

#include "shadelab/error.hpp"
#include "shadelab/geometry.hpp"
#include "base/basics.hpp"
#include "scene/obj_load_scan.hpp"
#include "scene/obj_load_text.hpp"

namespace shadelab::obj_mesh {

namespace {

constexpr uint32_t none = UINT32_MAX;

// The normal a corner takes: its file `vn` (>= 0), or a computed one
// (-1 - tag) shared by the corners at one position with the same smoothing
// tag: a real group id, one flat face (flat_face_bit | face) under `s off`,
// or the implicit group of a file without any `s` statement (smooth throughout).
using NormalKey = int64_t;
constexpr uint64_t flat_face_bit = uint64_t(1) << 32, implicit_group_bit = uint64_t(1) << 33;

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
    // h * 2^-e is ldexp(h, -e) bit for bit (both round the exact product
    // once) wherever 2^-e is a double, and costs a multiplication, not a call.
    const bool exact_scale = e >= -1022;
    const double scale = exact_scale ? std::ldexp(1.0, -e) : 0.0;
    const auto scaled = [&](double x) { return exact_scale ? x * scale : std::ldexp(x, -e); };
    double r2 = 0.0;  // (largest |p - centre| / 2^(e+1))^2
    for (size_t i = 0; i < used.size(); ++i)
        if (used[i]) {
            const glm::dvec3 h = half_offset(i);
            const glm::dvec3 d(scaled(h.x), scaled(h.y), scaled(h.z));
            r2 = std::max(r2, glm::dot(d, d));
        }
    // Uniform scale s = 1 / max|p - centre| = 2^-(e+1) / sqrt(r2).
    const double s = std::ldexp(1.0 / std::sqrt(r2), -(e + 1));
    glm::dmat4 m(s);  // uniform scale ...
    m[3] = glm::dvec4(-s * centre, 1.0);  // ... after moving the centre to the origin
    return m;
}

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

// ---------------------------------------------------------------- output vertices

// The output vertices: one per distinct (file vertex, normal key, texcoord),
// numbered in the order triangle corners first ask for them; and the
// computed-normal slots: one per distinct (file vertex, computed key).
// Found through a chain per file vertex, newest first (a few entries on
// any real mesh); a vertex whose chain reaches chain_limit moves to hash
// maps, so a fan of a million faces with distinct texcoords at one vertex
// stays linear. The numbering does not depend on which is used.
class VertexIndex {
public:
    explicit VertexIndex(size_t file_vertices) : head_(file_vertices, none), chain_(file_vertices, 0) {}

    // Room for `corners` output vertices, the most there can be (one per
    // triangle corner: a flat mesh has that many). Growing instead would
    // copy every array a few times over; the room a smooth mesh leaves
    // unused is never touched, so it is never resident either.
    void reserve(size_t corners) {
        for (auto* v : {&v_of, &slot_of, &next_}) v->reserve(corners);
        key_of.reserve(corners), vt_of.reserve(corners);
    }
    // Asks for the chain of file vertex v (< the file's count) ahead of its use.
    void prefetch(uint32_t v) const {
        __builtin_prefetch(head_.data() + v);
        __builtin_prefetch(chain_.data() + v);
    }

    // The output vertex of (v, key, vt). `face_first` is the first output
    // vertex made for the current face: a flat face's key matches no older one.
    uint32_t find_or_add(uint32_t v, NormalKey key, int vt, uint32_t face_first, bool flat) {
        if (chain_[v] == heavy) return find_or_add_heavy(v, key, vt);
        uint32_t slot = none;
        for (uint32_t o = head_[v]; o != none && (!flat || o >= face_first); o = next_[o]) {
            if (key_of[o] != key) continue;
            if (vt_of[o] == vt) return o;
            slot = slot_of[o];  // same position and normal key, another texcoord: the same normal
        }
        const uint32_t o = add(v, key, vt, key >= 0 ? none : slot != none ? slot : slots_++);
        next_.back() = head_[v];
        head_[v] = o;
        if (++chain_[v] == chain_limit) make_heavy(v);
        return o;
    }
    uint32_t size() const { return static_cast<uint32_t>(v_of.size()); }
    uint32_t slots() const { return slots_; }
    // The chains are only for finding: freed once every corner has its vertex.
    void release_index() {
        std::vector<uint32_t>().swap(head_), std::vector<uint32_t>().swap(next_);
        std::vector<uint8_t>().swap(chain_);
        heavy_vertex_.clear(), heavy_slot_.clear();
    }

    // Per output vertex.
    std::vector<uint32_t> v_of;     // its file vertex
    std::vector<NormalKey> key_of;  // its normal key
    std::vector<int> vt_of;         // its texcoord (-1: none)
    std::vector<uint32_t> slot_of;  // its computed-normal slot, or none (a file normal)

private:
    static constexpr uint8_t chain_limit = 32, heavy = 255;
    struct Key {
        uint32_t v;
        NormalKey key;
        int vt;
        bool operator==(const Key&) const = default;
    };
    struct KeyHash {
        size_t operator()(const Key& k) const {  // hash_combine (as in Boost) of the fields
            uint64_t h = 1469598103934665603ull;
            for (uint64_t x : {uint64_t(k.v), uint64_t(k.key), uint64_t(uint32_t(k.vt))})
                h ^= x + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
            return static_cast<size_t>(h);
        }
    };

    uint32_t add(uint32_t v, NormalKey key, int vt, uint32_t slot) {
        v_of.push_back(v), key_of.push_back(key), vt_of.push_back(vt), slot_of.push_back(slot), next_.push_back(none);
        return size() - 1;
    }
    void make_heavy(uint32_t v) {
        for (uint32_t o = head_[v]; o != none; o = next_[o]) {
            heavy_vertex_.emplace(Key{v, key_of[o], vt_of[o]}, o);
            if (key_of[o] < 0) heavy_slot_.emplace(Key{v, key_of[o], 0}, slot_of[o]);
        }
        chain_[v] = heavy;
    }
    uint32_t find_or_add_heavy(uint32_t v, NormalKey key, int vt) {
        const auto found = heavy_vertex_.find(Key{v, key, vt});
        if (found != heavy_vertex_.end()) return found->second;
        uint32_t slot = none;
        if (key < 0) {
            const auto [s, fresh] = heavy_slot_.try_emplace(Key{v, key, 0}, slots_);
            if (fresh) ++slots_;
            slot = s->second;
        }
        const uint32_t o = add(v, key, vt, slot);
        heavy_vertex_.emplace(Key{v, key, vt}, o);
        return o;
    }

    std::vector<uint32_t> head_;  // per file vertex: its newest output vertex
    std::vector<uint32_t> next_;  // per output vertex: the next older one of its file vertex
    std::vector<uint8_t> chain_;  // per file vertex: its chain's length, or heavy
    std::unordered_map<Key, uint32_t, KeyHash> heavy_vertex_, heavy_slot_;
    uint32_t slots_ = 0;
};

// ---------------------------------------------------------------- the passes

// Everything the passes share.
struct Build {
    const std::string& path;
    Parsed& p;
    Mesh& out;
    Repairs& repairs;
    int nv, nn, nt;
    bool mirror = false;        // the transform mirrors: triangles are wound back
    bool default_used = false;  // some triangle has no (known) material
    uint32_t faces = 0;         // faces seen so far, across shapes: the face ordinal
    std::vector<char> used;     // per file vertex: some face uses it
    VertexIndex vertices;
    // One face's working arrays, reused: no allocation per face.
    TriangulationScratch scratch;
    std::vector<glm::dvec3> corners;
    std::vector<glm::uvec3> local;
    std::vector<NormalKey> keys;
};

// Pass 1, the file normals in world space, in place: unit, or 0 where they
// cannot be normalised. Normals transform with the inverse transpose (the
// fit is a uniform scale: no effect on directions). True when the transform mirrors.
bool place_file_normals(std::vector<double>& vn, const glm::dmat4& transform) {
    const glm::dmat3 linear(transform);
    const double det = glm::determinant(linear);
    const bool normals_usable = std::isfinite(det) && det != 0.0;
    const glm::dmat3 normal_matrix = normals_usable ? glm::transpose(glm::inverse(linear)) : glm::dmat3(1.0);
    for (size_t i = 0; i + 2 < vn.size(); i += 3) {
        const glm::dvec3 n = normal_matrix * glm::dvec3(vn[i], vn[i + 1], vn[i + 2]);
        const double len = glm::length(n);
        const glm::dvec3 unit = normals_usable && std::isfinite(len) && len > 0.0 ? n / len : glm::dvec3(0.0);
        vn[i] = unit.x, vn[i + 1] = unit.y, vn[i + 2] = unit.z;
    }
    return det < 0.0;
}

// Pass 2, one face: its corners bounds-checked and made usable in place
// (tinyobjloader resolves relative indices against whatever it has read,
// even an empty array; unusable vn/vt indices become -1 and are counted).
// True when every corner has a file normal index.
bool check_corners(Build& b, tinyobj::index_t* ix, uint32_t count) {
    bool any_vn = false, file_normals = true;
    for (uint32_t k = 0; k < count; ++k) {
        tinyobj::index_t& c = ix[k];
        if (c.vertex_index < 0 || c.vertex_index >= b.nv)
            throw InputError(b.path, obj_scan::face_line(b.path, b.faces),
                             "face vertex index out of range (the file has " + std::to_string(b.nv) + " vertices)");
        any_vn = any_vn || c.normal_index != -1;
        if (c.normal_index < 0 || c.normal_index >= b.nn) c.normal_index = -1;
        if (c.texcoord_index != -1 && (c.texcoord_index < 0 || c.texcoord_index >= b.nt)) {
            ++b.repairs.bad_vt;
            c.texcoord_index = -1;
        }
        file_normals = file_normals && c.normal_index >= 0;
        b.used[static_cast<size_t>(c.vertex_index)] = 1;
    }
    if (!file_normals && (b.nn > 0 || any_vn)) ++b.repairs.missing_vn_faces;
    return file_normals;
}

// Each corner's normal key: its file vn when the face has one at every
// corner and it could be normalised (else counted), or the face's tag.
void normal_keys(Build& b, const tinyobj::index_t* ix, uint32_t count, bool file_normals, uint64_t tag) {
    const std::vector<double>& vn = b.p.attrib.normals;
    b.keys.resize(count);
    for (uint32_t k = 0; k < count; ++k) {
        if (file_normals) {
            const auto n = static_cast<size_t>(ix[k].normal_index);
            if (vn[3 * n] != 0.0 || vn[3 * n + 1] != 0.0 || vn[3 * n + 2] != 0.0) {
                b.keys[k] = ix[k].normal_index;
                continue;
            }
            ++b.repairs.zero_vn;
        }
        b.keys[k] = -1 - static_cast<NormalKey>(tag);
    }
}

// The face triangulated in its own plane, in file coordinates (so the
// placement cannot change which triangles a polygon becomes), each corner
// given its output vertex. A degenerate face is dropped and counted.
void triangulate_face(Build& b, const tinyobj::index_t* ix, uint32_t count, uint32_t material, bool flat) {
    const std::vector<double>& xyz = b.p.attrib.vertices;
    b.corners.clear();
    for (uint32_t k = 0; k < count; ++k) {
        const auto v = static_cast<size_t>(ix[k].vertex_index);
        b.corners.emplace_back(xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]);
    }
    triangulate_polygon(b.corners, b.scratch, b.local);
    if (b.local.empty()) ++b.repairs.degenerate;
    const uint32_t face_first = b.vertices.size();
    for (const glm::uvec3& t : b.local) {
        uint32_t c[3] = {t.x, t.y, t.z};
        if (b.mirror) std::swap(c[1], c[2]);
        glm::uvec3 tri;
        for (int k = 0; k < 3; ++k)
            tri[k] = b.vertices.find_or_add(static_cast<uint32_t>(ix[c[k]].vertex_index), b.keys[c[k]],
                                            ix[c[k]].texcoord_index, face_first, flat);
        b.out.triangles.push_back(tri);
        b.out.material_of.push_back(material);
    }
}

void add_face(Build& b, tinyobj::mesh_t& mesh, size_t f, tinyobj::index_t* ix) {
    const uint32_t count = mesh.num_face_vertices[f];
    const bool file_normals = check_corners(b, ix, count);
    const uint32_t group = f < mesh.smoothing_group_ids.size() ? mesh.smoothing_group_ids[f] : 0u;
    const bool flat = b.p.has_s && group == 0;
    const uint64_t tag = !b.p.has_s ? implicit_group_bit : group != 0 ? group : (flat_face_bit | b.faces);
    normal_keys(b, ix, count, file_normals, tag);
    const int mat = f < mesh.material_ids.size() ? mesh.material_ids[f] : -1;
    const bool known = mat >= 0 && mat < static_cast<int>(b.p.materials);
    const uint32_t material = known ? static_cast<uint32_t>(mat) : static_cast<uint32_t>(b.p.materials);
    const size_t before = b.out.triangles.size();
    triangulate_face(b, ix, count, material, flat);
    b.default_used = b.default_used || (!known && b.out.triangles.size() > before);
    ++b.faces;
}

// The corners [from, from + count) of `mesh`, asked for ahead of their face:
// a file's faces name their vertices in no particular order, and the face
// pass would otherwise wait on each corner's position and chain in turn.
constexpr size_t prefetch_distance = 24;  // corners: about 8 triangles ahead
void prefetch_corners(const Build& b, const tinyobj::mesh_t& mesh, size_t from, size_t count) {
    const double* xyz = b.p.attrib.vertices.data();
    for (size_t k = from; k < from + count && k < mesh.indices.size(); ++k) {
        const int v = mesh.indices[k].vertex_index;
        if (v < 0 || v >= b.nv) continue;  // checked (and reported) when its face comes
        __builtin_prefetch(xyz + 3 * size_t(v));
        b.vertices.prefetch(static_cast<uint32_t>(v));
    }
}

// Pass 2, every face of every shape, in file order; each shape's arrays
// are freed once read.
void add_faces(Build& b, std::vector<std::string>* warnings) {
    size_t line_elements = 0, point_vertices = 0, triangles = 0;
    for (const tinyobj::shape_t& shape : b.p.shapes)
        for (unsigned char c : shape.mesh.num_face_vertices) triangles += c > 2 ? c - 2u : 0u;
    b.out.triangles.reserve(triangles), b.out.material_of.reserve(triangles);
    b.vertices.reserve(3 * triangles);
    for (tinyobj::shape_t& shape : b.p.shapes) {
        tinyobj::mesh_t& mesh = shape.mesh;
        line_elements += shape.lines.num_line_vertices.size();
        point_vertices += shape.points.indices.size();
        size_t total = 0;
        for (unsigned char c : mesh.num_face_vertices) total += c;
        if (total != mesh.indices.size())
            throw InputError(b.path, 0, "a face has more than 255 corners (tinyobjloader's limit)");
        for (size_t f = 0, at = 0; f < mesh.num_face_vertices.size(); at += mesh.num_face_vertices[f++]) {
            prefetch_corners(b, mesh, at + prefetch_distance, mesh.num_face_vertices[f]);
            add_face(b, mesh, f, mesh.indices.data() + at);
        }
        shape = tinyobj::shape_t{};
    }
    b.vertices.release_index();
    const bool only_lines_points = line_elements + point_vertices > 0;
    if (b.faces == 0)
        throw InputError(b.path, 0, only_lines_points
                                        ? "no faces (only lines/points, which are not drawn): nothing to render"
                                        : "no faces: nothing to render");
    if (only_lines_points)
        obj_text::add_warning(warnings, b.path, 0, "ignored " + std::to_string(line_elements) + " line (l) and " +
                                                       std::to_string(point_vertices) +
                                                       " point (p) element(s): only faces are drawn");
}

// Pass 3, the used vertices through `model` (fit, then transform), minus
// the world origin, in place, in double before any float rounding (see
// WorldOrigin); a vertex that leaves the float range is an error (with its
// `v` line). Only vertices some face uses are placed (and fitted): stray
// ones must not move the fit.
void place_positions(Build& b, const ModelPlacement& placement, WorldOrigin* origin) {
    std::vector<double>& xyz = b.p.attrib.vertices;
    const glm::dmat4 model = placement.fit ? placement.transform * fit_matrix(xyz, b.used) : placement.transform;
    glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (size_t i = 0; i < b.used.size(); ++i)
        if (b.used[i]) {
            const glm::dvec4 p = model * glm::dvec4(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], 1.0);
            const glm::dvec3 w(p);
            xyz[3 * i] = w.x, xyz[3 * i + 1] = w.y, xyz[3 * i + 2] = w.z;
            lo = glm::min(lo, w), hi = glm::max(hi, w);
        }
    choose_world_origin(origin, lo, hi);
    const glm::dvec3 shift = origin ? origin->at : glm::dvec3(0.0);
    for (size_t i = 0; i < b.used.size(); ++i)
        if (b.used[i]) {
            const glm::dvec3 w = glm::dvec3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]) - shift;
            xyz[3 * i] = w.x, xyz[3 * i + 1] = w.y, xyz[3 * i + 2] = w.z;
            if (!all_finite(glm::vec3(w)))
                throw InputError(b.path, obj_scan::vertex_line(b.path, i),
                                 "the placement makes this vertex non-finite in float");
        }
}

glm::dvec3 world(const Build& b, uint32_t o) {
    const size_t v = b.vertices.v_of[o];
    const std::vector<double>& xyz = b.p.attrib.vertices;
    return {xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]};
}

// Pass 4, the computed normals: area-weighted per slot, in world space, in
// triangle order (rules: NormalAccumulator); file normals take no part.
// A slot named by one triangle corner only (every corner of a flat face
// under `s off`) is that triangle's normal: lone_triangle_normal, the same
// bits, with no accumulator. The shared slots, numbered densely, are split
// into 4 ranges, 2 per worker (w and w + 2), each with its own accumulator
// over every triangle in order: a slot's sum is the same whatever the
// split, and only half of the accumulators live at a time.
struct SlotUse {
    std::vector<uint8_t> corners;  // per slot: the triangle corners naming it, 0, 1 or 2 (= more)
    std::vector<uint32_t> shared;  // the slots named more than once, in slot order
    std::vector<uint32_t> dense;   // per slot: its index in `shared`, or none; empty when
                                   // there are no shared slots or all are (then it is the slot itself)
    uint32_t dense_of(uint32_t s) const { return s == none || dense.empty() ? s : dense[s]; }
};

SlotUse slot_use(const Build& b) {
    SlotUse u;
    const std::vector<uint32_t>& slot = b.vertices.slot_of;
    u.corners.assign(b.vertices.slots(), 0);
    for (const glm::uvec3& t : b.out.triangles)
        for (uint32_t o : {t.x, t.y, t.z})
            if (const uint32_t s = slot[o]; s != none && u.corners[s] < 2) ++u.corners[s];
    for (uint32_t s = 0; s < u.corners.size(); ++s)
        if (u.corners[s] > 1) u.shared.push_back(s);
    if (u.shared.empty() || u.shared.size() == u.corners.size()) return u;  // a smooth mesh: all shared
    u.dense.assign(u.corners.size(), none);
    for (uint32_t i = 0; i < u.shared.size(); ++i) u.dense[u.shared[i]] = i;
    return u;
}

// The lone slots of triangles [from, to), written straight to their output
// vertex: a slot named by one corner belongs to that corner's vertex alone.
void lone_normals(const Build& b, const SlotUse& u, size_t from, size_t to, std::vector<glm::vec3>& normals) {
    const std::vector<uint32_t>& slot = b.vertices.slot_of;
    const auto lone = [&](uint32_t o) { return slot[o] != none && u.corners[slot[o]] == 1; };
    for (size_t i = from; i < to; ++i) {
        const glm::uvec3& t = b.out.triangles[i];
        if (!lone(t.x) && !lone(t.y) && !lone(t.z)) continue;
        const glm::vec3 n = NormalAccumulator::lone_triangle_normal(world(b, t.x), world(b, t.y), world(b, t.z));
        for (uint32_t o : {t.x, t.y, t.z})
            if (lone(o)) normals[o] = n;
    }
}

// The shared slots of range r of `ranges` (dense numbering).
void shared_normals(const Build& b, const SlotUse& u, int r, int ranges, std::vector<glm::vec3>& out) {
    const std::vector<uint32_t>& slot = b.vertices.slot_of;
    const uint64_t count = u.shared.size();
    const auto lo = static_cast<uint32_t>(count * r / ranges), hi = static_cast<uint32_t>(count * (r + 1) / ranges);
    if (lo == hi) return;
    const auto local = [&](uint32_t o) {
        const uint32_t d = u.dense_of(slot[o]);
        return d >= lo && d < hi ? d - lo : NormalAccumulator::no_slot;  // none is never below hi
    };
    NormalAccumulator normals(hi - lo);
    for (const glm::uvec3& t : b.out.triangles) {
        const glm::uvec3 mine(local(t.x), local(t.y), local(t.z));
        if (mine == glm::uvec3(NormalAccumulator::no_slot)) continue;
        normals.add(mine, world(b, t.x), world(b, t.y), world(b, t.z));
    }
    for (uint32_t d = lo; d < hi; ++d) out[d] = normals.resolve(d - lo);
}

// Pass 5, the float vertex arrays of output vertices [from, to), but for
// the computed normals (pass 4 writes those). A texcoord that does not fit
// a float is (0, 0) (counted: the count is returned), as is a corner without one.
int write_vertices(Build& b, size_t from, size_t to) {
    const VertexIndex& vx = b.vertices;
    const std::vector<double>& vn = b.p.attrib.normals;
    const std::vector<double>& uv = b.p.attrib.texcoords;
    int nonfinite = 0;
    for (size_t o = from; o < to; ++o) {
        b.out.positions[o] = glm::vec3(world(b, static_cast<uint32_t>(o)));
        if (const NormalKey key = vx.key_of[o]; key >= 0)
            b.out.normals[o] = glm::vec3(glm::dvec3(vn[3 * size_t(key)], vn[3 * size_t(key) + 1], vn[3 * size_t(key) + 2]));
        if (b.nt == 0) continue;
        const int vt = vx.vt_of[o];
        glm::vec2 t(0.0f);
        if (vt >= 0) t = glm::vec2(glm::dvec2(uv[2 * size_t(vt)], uv[2 * size_t(vt) + 1]));
        if (!std::isfinite(t.x) || !std::isfinite(t.y)) ++nonfinite, t = glm::vec2(0.0f);
        b.out.texcoords[o] = t;
    }
    return nonfinite;
}

// Passes 4 and 5 on 2 workers (one for a small mesh): worker w writes its
// half of the vertex arrays and of the lone slots' triangles, and the
// shared ranges w and w + 2; the shared normals are copied to their
// vertices once all are resolved. No element is written by two workers.
void write_mesh_arrays(Build& b) {
    const size_t n = b.vertices.size(), tris = b.out.triangles.size();
    b.out.positions.resize(n), b.out.normals.resize(n);
    if (b.nt > 0) b.out.texcoords.resize(n);
    const SlotUse u = b.vertices.slots() > 0 ? slot_use(b) : SlotUse{};
    std::vector<glm::vec3> shared(u.shared.size());
    const int workers = n >= 16384 ? 2 : 1, ranges = 2 * workers;
    int nonfinite[2] = {0, 0};
    const auto work = [&](int w) {
        nonfinite[w] = write_vertices(b, n * w / workers, n * (w + 1) / workers);
        if (u.shared.size() < u.corners.size()) lone_normals(b, u, tris * w / workers, tris * (w + 1) / workers, b.out.normals);
        for (int r = w; r < ranges && !u.shared.empty(); r += workers) shared_normals(b, u, r, ranges, shared);
    };
    std::exception_ptr failed;
    std::thread second;
    if (workers > 1)
        second = std::thread([&] {
            try {
                work(1);
            } catch (...) {
                failed = std::current_exception();
            }
        });
    try {
        work(0);
    } catch (...) {
        if (second.joinable()) second.join();
        throw;
    }
    if (second.joinable()) second.join();
    if (failed) std::rethrow_exception(failed);
    b.repairs.nonfinite_vt += nonfinite[0] + nonfinite[1];
    if (u.shared.empty()) return;
    const std::vector<uint32_t>& slot = b.vertices.slot_of;
    for (size_t o = 0; o < n; ++o)
        if (slot[o] != none && u.corners[slot[o]] > 1) b.out.normals[o] = shared[u.dense_of(slot[o])];
}

}  // namespace

void build_mesh(const std::string& path, Parsed& p, const ModelPlacement& placement, WorldOrigin* origin,
                std::vector<std::string>* warnings, Mesh& out, Repairs& repairs, bool& default_used) {
    repairs = Repairs{};
    repairs.degenerate = p.short_faces;
    const int nv = static_cast<int>(p.attrib.vertices.size() / 3);
    Build b{path, p, out, repairs, nv, static_cast<int>(p.attrib.normals.size() / 3),
            static_cast<int>(p.attrib.texcoords.size() / 2), false, false, 0,
            std::vector<char>(static_cast<size_t>(nv), 0), VertexIndex(static_cast<size_t>(nv)), {}, {}, {}, {}};
    b.mirror = place_file_normals(p.attrib.normals, placement.transform);
    add_faces(b, warnings);
    place_positions(b, placement, origin);
    if (out.triangles.empty())
        throw InputError(path, 0, "no faces left: all " + std::to_string(repairs.degenerate) + " faces are degenerate");
    write_mesh_arrays(b);
    default_used = b.default_used;
}

}  // namespace shadelab::obj_mesh
