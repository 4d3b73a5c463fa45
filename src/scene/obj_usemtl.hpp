// obj_usemtl.hpp — `usemtl` statements that select a material for no face.
//
// A face takes the material of the last `usemtl` above it (the OBJ format;
// tinyobjloader does the same). A `usemtl` followed by another one (or the
// end) before any vertex, face, line or point labels nothing; when no face anywhere uses
// its material either, the author most likely meant it for the faces just
// above it. (One followed by vertices but no face is left alone: the
// classic cornell_box.obj comments out its front wall's face that way.) The McGuire
// archive's CornellBox-Original.obj has this slip: the short box's faces
// come before `usemtl shortBox`, so they keep the red `leftWall`. The file
// is rendered as written; the loader says so, with the lines, so the user
// sees why. Internal to src/scene/obj_load*.cpp.
#pragma once
#include <cstddef>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace shadelab::obj_scan {

// One `usemtl NAME` at `line` that no `v`, `f`, `l` or `p` line follows before `next_line`'s
// `usemtl` (0: the end of the file), and the material the faces above it
// keep: `kept`, selected at `kept_line` (empty and 0: none was, the
// default material), used by `kept_faces` faces since.
struct IdleUsemtl {
    int line = 0;
    std::string name;
    int next_line = 0;
    std::string kept;
    int kept_line = 0;
    size_t kept_faces = 0;
};

// Follows the `usemtl` lines and the faces in file order.
class UsemtlTracker {
public:
    void on_usemtl(int line, std::string_view name);
    void on_face();
    void on_geometry() { ++geometry_; }  // a `v`, `l` or `p` line
    // The idle statements whose material no face of the file uses, in file
    // order (unknown materials among them too: the caller keeps the known).
    std::vector<IdleUsemtl> finish() const;

private:
    // The last `usemtl` labels nothing so far: no face, vertex, line or point since it.
    bool idle() const { return line_ != 0 && faces_ == 0 && geometry_ == 0; }
    // The last `usemtl` as an idle statement that `next_line`'s ends (0: the file's end).
    IdleUsemtl current(int next_line) const;
    // At most this many idle statements are kept (a hostile file can have
    // millions); the warning is about the first ones.
    static constexpr size_t max_idle = 64;
    int line_ = 0;             // the last `usemtl`, 0 before the first
    std::string name_;
    size_t faces_ = 0;         // faces since it
    size_t geometry_ = 0;      // `v`, `l` and `p` lines since it
    int kept_line_ = 0;        // the last `usemtl` that faces followed
    std::string kept_;
    size_t kept_faces_ = 0;
    std::set<std::string> used_;  // every material at least one face takes
    std::vector<IdleUsemtl> idle_;
};

// True for an `l` or `p` line (a polyline or points: labelled by usemtl,
// never drawn).
bool lines_or_points(std::string_view line);

// The statement `usemtl` of one line and its name as tinyobjloader reads
// it (the first blank-separated token after the keyword); false for any
// other line.
bool usemtl_name(std::string_view line, std::string_view& name);

// The one-line warning for an idle `usemtl` (without the file name).
std::string idle_usemtl_message(const IdleUsemtl& u);

}  // namespace shadelab::obj_scan
