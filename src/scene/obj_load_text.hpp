// obj_load_text.hpp — the text layer under the OBJ/MTL loader: lines
// split the way tinyobjloader splits them, blank-separated tokens, numbers in
// strtod syntax, and file bytes opened only when they are a regular file.
// Internal to src/scene/obj_load*.cpp.
#pragma once
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace shadelab::obj_text {

inline bool is_blank(char c) { return c == ' ' || c == '\t'; }  // inline: called per byte
std::string_view trim(std::string_view s);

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

std::vector<std::string_view> split_blanks(std::string_view s);

// The blank-separated token at or after s[i] (empty at the line's end); i
// moves past it. Inline: the pre-scan calls it per token of every line.
inline std::string_view next_token(std::string_view s, size_t& i) {
    while (i < s.size() && is_blank(s[i])) ++i;
    const size_t from = i;
    while (i < s.size() && !is_blank(s[i])) ++i;
    return s.substr(from, i - from);
}

// Parses a whole token as a number (strtod syntax, also `nan`/`inf`).
// Returns false when the token is not a number at all.
bool parse_number(std::string_view tok, double& out);

// Opens a file for reading (binary). Throws InputError when it is missing,
// unreadable or not a regular file: a device (a symlink to /dev/zero) would
// be read until memory runs out and a FIFO would block, so only regular
// files (after following symlinks) are opened at all.
std::FILE* open_regular_file(const std::string& path);

// The whole file (open_regular_file's checks; "cannot read file" on a read error).
std::string read_bytes(const std::string& path);

// Empty when the bytes look like ASCII/UTF-8 text, else why they do not
// (*line: where, or 0). A UTF-16 file parses as garbage in tinyobjloader,
// so it is caught up front. `bytes` may be the file's start only: the
// UTF-16 test looks at the first two bytes, the NUL test at all of them.
std::string encoding_problem(std::string_view bytes, int* line);

// Warnings quote the file's own text (values, material names, tinyobjloader's
// messages): printable() keeps each one printable line (error.hpp).
void add_warning(std::vector<std::string>* warnings, const std::string& file, int line, const std::string& msg);

// Drops a UTF-8 byte-order mark, which tinyobjloader would glue onto the first keyword.
void strip_utf8_bom(std::string& s);

}  // namespace shadelab::obj_text
