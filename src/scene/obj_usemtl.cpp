// obj_usemtl.cpp — UsemtlTracker of obj_usemtl.hpp.
#include "scene/obj_usemtl.hpp"

#include "shadelab/error.hpp"
#include "scene/obj_load_text.hpp"

namespace shadelab::obj_scan {

void UsemtlTracker::on_usemtl(int line, std::string_view name) {
    if (idle() && idle_.size() < max_idle) idle_.push_back(current(line));
    if (line_ != 0 && faces_ > 0) kept_line_ = line_, kept_ = name_, kept_faces_ = faces_;
    line_ = line;
    name_ = std::string(name);
    faces_ = 0, geometry_ = 0;
}

void UsemtlTracker::on_face() {
    if (faces_++ == 0 && line_ != 0) used_.insert(name_);
}

IdleUsemtl UsemtlTracker::current(int next_line) const {
    return {line_, name_, next_line, kept_, kept_line_, kept_faces_};
}

std::vector<IdleUsemtl> UsemtlTracker::finish() const {
    std::vector<IdleUsemtl> found = idle_;
    if (idle() && found.size() < max_idle) found.push_back(current(0));
    std::erase_if(found, [&](const IdleUsemtl& u) { return u.name.empty() || used_.contains(u.name); });
    return found;
}

bool lines_or_points(std::string_view line) {
    size_t i = 0;
    while (i < line.size() && obj_text::is_blank(line[i])) ++i;
    return i + 1 < line.size() && (line[i] == 'l' || line[i] == 'p') && obj_text::is_blank(line[i + 1]);
}

bool usemtl_name(std::string_view line, std::string_view& name) {
    size_t i = 0;
    while (i < line.size() && obj_text::is_blank(line[i])) ++i;
    if (line.substr(i, 6) != "usemtl") return false;
    i += 6;  // a prefix, as tinyobjloader's LoadObj reads it: "usemtlX" names X
    name = obj_text::next_token(line, i);
    return true;
}

std::string idle_usemtl_message(const IdleUsemtl& u) {
    const std::string next = u.next_line > 0 ? "line " + std::to_string(u.next_line) + "'s usemtl"
                                             : "the end of the file";
    const std::string kept = u.kept_line > 0 ? "the " + std::to_string(u.kept_faces) + " face(s) after line " +
                                                   std::to_string(u.kept_line) + "'s usemtl keep '" +
                                                   printable(u.kept) + "'"
                                             : "the faces above it keep the default material";
    return "usemtl '" + printable(u.name) + "' labels nothing (no vertex, face, line or point before " + next +
           ") and no face uses '" + printable(u.name) + "': " + kept + " (was it meant for them?)";
}

}  // namespace shadelab::obj_scan
