// obj_load_text.cpp — the text layer of obj_load_text.hpp.
#include "scene/obj_load_text.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "shadelab/error.hpp"

namespace shadelab::obj_text {

std::string_view trim(std::string_view s) {
    while (!s.empty() && (is_blank(s.front()) || s.front() == '\r' || s.front() == '\n')) s.remove_prefix(1);
    while (!s.empty() && (is_blank(s.back()) || s.back() == '\r' || s.back() == '\n')) s.remove_suffix(1);
    return s;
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

std::FILE* open_regular_file(const std::string& path) {
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (std::filesystem::is_directory(st)) throw InputError(path, 0, "is a directory, not an OBJ file");
    // A missing file (or one whose status cannot be read) falls through to the open, which says why.
    if (std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
        throw InputError(path, 0, "not a regular file");
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw InputError(path, 0, std::string("cannot open file: ") + std::strerror(errno));
    return f;
}

std::string read_bytes(const std::string& path) {
    std::FILE* f = open_regular_file(path);
    std::string out;
    char block[1 << 16];
    for (size_t n; (n = std::fread(block, 1, sizeof block, f)) > 0;) out.append(block, n);
    const bool bad = std::ferror(f) != 0;
    std::fclose(f);
    if (bad) throw InputError(path, 0, "cannot read file");
    return out;
}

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

void add_warning(std::vector<std::string>* warnings, const std::string& file, int line, const std::string& msg) {
    if (warnings) warnings->push_back(printable(InputError::format(file, line, msg)));
}

void strip_utf8_bom(std::string& s) {
    if (s.size() >= 3 && s.compare(0, 3, "\xEF\xBB\xBF") == 0) s.erase(0, 3);
}

}  // namespace shadelab::obj_text
