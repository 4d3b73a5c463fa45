// obj_load_plain.hpp — the parse of a plain OBJ without tinyobjloader, to
// the same arrays and bits.
//
// Most OBJ files on disk (scanned meshes, exports of one object) hold only
// `v`, `vn`, `vt`, `f`, `s`, `g`, `o` lines and comments, in the forms
// every exporter writes. tinyobjloader reads such a file a character at a
// time through std::istream, copies each line into a std::string and each
// face into a vector of its own, then flattens them; that alone is more
// work than everything shadelab does with the mesh afterwards. This parser
// reads the pre-scan's blocks in place and writes the flat arrays directly.
// It stops at the first line it does not take as plain (a `usemtl`, an
// `l`, a number or corner in an unusual form, ...): the caller then starts
// over with tinyobjloader, so what either one accepts is read alike.
// Internal to src/scene/obj_load*.cpp.
#pragma once
#include <string_view>

#include "scene/obj_load_mesh.hpp"
#include "scene/obj_load_scan.hpp"

namespace shadelab::obj_plain {

// tinyobjloader's tryParseDouble (tiny_obj_loader.h), step for step and
// rounding for rounding, on the token [s, end): the same double for every
// token it reads whole. False when it fails or would stop before `end`
// (tinyobjloader then reads a prefix or a default: not plain).
bool read_real(const char* s, const char* end, double& out);

// Parses the text `scanned` hands over into p.attrib (vertices, normals,
// texcoords) and one shape (indices, num_face_vertices, smoothing group
// ids; no material ids: every face has none), as tinyobjloader's LoadObj
// (triangulate=false) would for the faces. False as soon as a line is not
// plain: `p` is then partly filled and `scanned` partly read.
bool parse_plain_obj(obj_scan::ScannedObj& scanned, obj_mesh::Parsed& p);

// The same on text in memory (whole lines), for the tests.
bool parse_plain_text(std::string_view text, obj_mesh::Parsed& p);

}  // namespace shadelab::obj_plain
