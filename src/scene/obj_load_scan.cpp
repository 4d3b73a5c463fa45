// obj_load_scan.cpp — ScannedObj of obj_load_scan.hpp: the line checks,
// and the hand-over of checked blocks from the scan's thread to the parser.
#include "scene/obj_load_scan.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string_view>

#include "shadelab/error.hpp"
#include "shadelab/limits.hpp"
#include "scene/obj_load_text.hpp"

namespace shadelab::obj_scan {

namespace {

using obj_text::is_blank;
using obj_text::next_token;

// 256 KiB blocks, at most 3 ahead of the parser: about 1 MB in flight at
// any time (it adds to the parse's own peak memory).
constexpr size_t block_size = size_t(1) << 18;
constexpr size_t blocks_ahead = 3;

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

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// True for the corners nearly every file has: v, v/vt, v//vn or v/vt/vn
// where each index is an optional '-' and 1 to 9 digits, not all zero
// (so within int range and nonzero). face_corner_problem accepts every
// one of them; anything else (and every bad corner) takes that full check,
// which says what is wrong.
bool plainly_good_corner(std::string_view tok) {
    size_t i = 0, parts = 0;
    while (true) {
        const bool may_be_empty = parts == 1;  // the vt of v//vn
        if (i < tok.size() && tok[i] == '-') ++i;
        const size_t from = i;
        bool nonzero = false;
        for (; i < tok.size() && is_digit(tok[i]); ++i) nonzero = nonzero || tok[i] != '0';
        const size_t digits = i - from;
        ++parts;
        const bool empty_vt = may_be_empty && digits == 0 && from > 0 && tok[from - 1] == '/';
        if (!empty_vt && (digits == 0 || digits > 9 || !nonzero)) return false;
        if (i == tok.size()) return !(empty_vt && parts == 2);  // "1/" is not a corner
        if (tok[i] != '/' || parts == 3) return false;
        ++i;
    }
}

// True for a coordinate written as [+-]digits[.digits] with fewer than
// 300 digits before the point: always a finite number, as parse_number
// would read it (it needs no reading here: only whether it is one).
bool plainly_finite_number(std::string_view tok) {
    size_t i = tok.size() > 1 && (tok[0] == '-' || tok[0] == '+') ? 1 : 0;
    const size_t from = i;
    while (i < tok.size() && is_digit(tok[i])) ++i;
    if (i == from || i - from >= 300) return false;
    if (i == tok.size()) return true;
    if (tok[i] != '.') return false;
    const size_t point = ++i;
    while (i < tok.size() && is_digit(tok[i])) ++i;
    return i > point && i == tok.size();
}

// Why one `f` corner token is not v, v/vt, v//vn or v/vt/vn with usable
// indices, or empty when it is. tinyobjloader reads each index with atoi,
// which stops at the first non-digit (`1x` = 1, `3.7e5` = 3) and wraps
// values beyond int (`4294967299` = 3), so the token is checked whole here.
std::string face_corner_problem(std::string_view tok) {
    constexpr const char* shape = "expected v, v/vt, v//vn or v/vt/vn";  // a std::string only when returned
    std::string_view part[3];
    size_t parts = 0;
    for (size_t i = 0;;) {
        if (parts == 3) return shape;  // a fourth part
        const size_t slash = tok.find('/', i);
        part[parts++] = tok.substr(i, slash == std::string_view::npos ? std::string_view::npos : slash - i);
        if (slash == std::string_view::npos) break;
        i = slash + 1;
    }
    if (part[0].empty() || part[parts - 1].empty() || (parts == 2 && part[1].empty())) return shape;
    for (size_t k = 0; k < parts; ++k) {
        if (part[k].empty()) continue;  // the vt of v//vn
        if (std::string why = face_index_problem(part[k]); !why.empty()) return why;
    }
    return {};
}

// The next blank-separated token of s from i (empty at the end of s).
enum class LineKind { other, vertex, face };  // face: an `f` line with 3+ corners

// Checks one line; `why` is set when it is bad. Rejects a `v` line whose
// coordinates are not three finite numbers (tinyobjloader would turn `nan`
// or garbage into 0 without a word) and an `f` line with a corner that is
// not a valid index triple (see above). `l` and `p` lines are left to
// tinyobjloader: only faces are drawn.
LineKind check_line(std::string_view s, std::string& why, bool& has_s) {
    size_t i = 0;
    while (i < s.size() && is_blank(s[i])) ++i;
    if (i + 1 >= s.size() || !is_blank(s[i + 1])) return LineKind::other;
    const char keyword = s[i];
    s.remove_prefix(i + 1);
    size_t at = 0;
    if (keyword == 's') has_s = true;
    if (keyword == 'f') {
        size_t corners = 0;
        for (std::string_view t = next_token(s, at); !t.empty(); t = next_token(s, at), ++corners) {
            if (plainly_good_corner(t)) continue;  // the common case, checked without the full parse
            if (const std::string problem = face_corner_problem(t); !problem.empty()) {
                why = "face corner '" + printable(t) + "': " + problem;
                return LineKind::face;
            }
        }
        return corners >= 3 ? LineKind::face : LineKind::other;
    }
    if (keyword != 'v') return LineKind::other;
    std::string_view tok[3];
    for (std::string_view& t : tok) t = next_token(s, at);
    if (tok[2].empty()) {
        why = "vertex needs 3 coordinates (v x y z)";
        return LineKind::vertex;
    }
    for (std::string_view t : tok) {
        if (plainly_finite_number(t)) continue;
        double x = 0.0;
        if (!obj_text::parse_number(t, x)) why = "vertex coordinate '" + printable(t) + "' is not a number";
        else if (!std::isfinite(x)) why = "vertex coordinate '" + printable(t) + "' is not finite (NaN/Inf)";
        if (!why.empty()) break;
    }
    return LineKind::vertex;
}

// Calls f(line) for each line of text[begin, end) as for_each_line splits
// them ("\n", "\r\n" or a lone "\r"); the range ends at a line's end.
template <class F>
void for_each_line_in(const char* text, size_t begin, size_t end, F&& f) {
    // The next '\n' and '\r' at or after i, found by memchr and kept until
    // passed (each byte is searched once, whichever line ends the file uses).
    const auto next = [&](char c, size_t from) {
        const void* p = std::memchr(text + from, c, end - from);
        return p ? static_cast<size_t>(static_cast<const char*>(p) - text) : end;
    };
    size_t nl = begin, cr = begin;
    bool nl_known = false, cr_known = false;
    for (size_t i = begin; i < end;) {
        if (!nl_known || nl < i) nl = next('\n', i), nl_known = true;
        if (!cr_known || cr < i) cr = next('\r', i), cr_known = true;
        size_t j = std::min(nl, cr);
        f(std::string_view(text + i, j - i));
        if (j < end && text[j] == '\r' && j + 1 < end && text[j + 1] == '\n') ++j;
        i = j + 1;
    }
}

// Where the whole lines of text[begin, have) end: after the last '\n', or
// after the last '\r' that is not the last byte (a "\r\n" is never split);
// `begin` when there is no line end yet.
size_t last_line_end(const char* text, size_t begin, size_t have) {
    for (size_t k = have; k > begin; --k)
        if (text[k - 1] == '\n') return k;
    for (size_t k = have - 1; k > begin; --k)
        if (text[k - 1] == '\r') return k;
    return begin;
}

// The k-th line of `kind` in a file the scan passed (0 when there is none).
int nth_line(const std::string& path, LineKind kind, size_t k) {
    std::string text = obj_text::read_bytes(path);
    obj_text::strip_utf8_bom(text);
    int found = 0;
    size_t seen = 0;
    bool has_s = false;
    obj_text::for_each_line(text, [&](int n, std::string_view s) {
        std::string why;
        if (found == 0 && check_line(s, why, has_s) == kind && seen++ == k) found = n;
    });
    return found;
}

}  // namespace

int vertex_line(const std::string& path, size_t k) { return nth_line(path, LineKind::vertex, k); }
int face_line(const std::string& path, size_t k) { return nth_line(path, LineKind::face, k); }

ScannedObj::ScannedObj(const std::string& path) : path_(path), file_(obj_text::open_regular_file(path)) {
    try {
        thread_ = std::thread([this] { scan(); });
    } catch (...) {
        std::fclose(file_);
        throw;
    }
}

ScannedObj::~ScannedObj() {
    if (thread_.joinable()) {
        {
            std::lock_guard<std::mutex> lock(mutex_);
            parser_done_ = true;
            abandoned_ = true;
        }
        changed_.notify_all();
        thread_.join();
    }
    std::fclose(file_);
}

void ScannedObj::scan() {
    try {
        scan_blocks();
        counts_.idle_usemtl = usemtl_.finish();
    } catch (...) {
        failure_ = std::current_exception();
    }
    {
        std::lock_guard<std::mutex> lock(mutex_);
        scan_done_ = fed_all_ = true;
    }
    changed_.notify_all();
}

ScannedObj::Block ScannedObj::fresh_block(size_t at_least) {
    Block b;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!spare_.empty()) {
            b = std::move(spare_.front());
            spare_.pop_front();
        }
    }
    if (b.bytes.size() < at_least) b.bytes.resize(at_least);
    b.begin = 0, b.size = 0;
    return b;
}

// Reads on into b after its `have` bytes (doubling it when full: a line
// longer than a block), with the encoding checks of obj_text (a UTF-16
// byte-order mark at the start, a NUL byte anywhere, with its line).
// False on a read error or a bad encoding.
bool ScannedObj::read_more(Block& b, size_t& have, bool& eof) {
    if (have == b.bytes.size()) b.bytes.resize(2 * b.bytes.size());
    const size_t want = b.bytes.size() - have;
    const size_t n = std::fread(b.bytes.data() + have, 1, want, file_);
    if (n < want) {
        if (std::ferror(file_)) {
            read_error_ = "cannot read file";
            return false;
        }
        eof = true;
    }
    const char* bytes = b.bytes.data();
    const bool at_start = newlines_ == 0 && have == 0 && bytes_before_ == 0;
    int line = 0;
    // The byte-order-mark test only at the start of the file, the NUL test on the new bytes.
    const std::string why = obj_text::encoding_problem(
        at_start ? std::string_view(bytes, n) : std::string_view(bytes + have, n), &line);
    if (!why.empty()) {
        encoding_error_ = why;
        if (line > 0)  // 1 + the '\n' before the NUL: in earlier blocks, in this block's carried part, in the new bytes
            encoding_line_ = line + static_cast<int>(newlines_ + static_cast<unsigned long long>(std::count(bytes, bytes + have, '\n')));
        return false;
    }
    have += n;
    return true;
}

void ScannedObj::scan_blocks() {
    Block b = fresh_block(block_size);
    size_t have = 0;
    bool eof = false;
    while (!eof && !abandoned_) {
        if (!read_more(b, have, eof)) return;
        if (bytes_before_ == 0 && have >= 3 && std::memcmp(b.bytes.data(), "\xEF\xBB\xBF", 3) == 0)
            b.begin = 3;  // a UTF-8 byte-order mark, which tinyobjloader would glue onto the first keyword
        const size_t cut = eof ? have : last_line_end(b.bytes.data(), b.begin, have);
        if (cut == b.begin && !eof) continue;  // no whole line yet
        check_lines(b, cut);
        hand_over(b, cut, have);
    }
}

// Checks the lines of b[begin, cut): the first bad one is kept (with its
// line); after it only the encoding is checked.
void ScannedObj::check_lines(const Block& b, size_t cut) {
    if (!line_error_.empty()) return;
    for_each_line_in(b.bytes.data(), b.begin, cut, [&](std::string_view s) {
        ++line_;
        if (!line_error_.empty()) return;
        const LineKind kind = check_line(s, line_error_, counts_.has_s);
        if (!line_error_.empty()) line_error_line_ = line_;
        counts_.v += kind == LineKind::vertex;
        counts_.f += kind == LineKind::face;
        std::string_view material;
        if (kind == LineKind::face) usemtl_.on_face();
        else if (kind == LineKind::vertex || (kind == LineKind::other && lines_or_points(s))) usemtl_.on_geometry();
        else if (kind == LineKind::other && usemtl_name(s, material)) usemtl_.on_usemtl(line_, material);
    });
}

// Hands b[begin, cut) to the parser while the text is clean (else drops
// it) and carries the rest, b[cut, have), into a fresh block.
void ScannedObj::hand_over(Block& b, size_t cut, size_t& have) {
    newlines_ += static_cast<unsigned long long>(std::count(b.bytes.data(), b.bytes.data() + cut, '\n'));
    bytes_before_ += cut;
    Block next = fresh_block(std::max(block_size, 2 * (have - cut)));
    std::copy(b.bytes.data() + cut, b.bytes.data() + have, next.bytes.data());
    have -= cut;
    // Each face is at least one triangle: with too many, tinyobjloader must not allocate for them.
    const bool clean = line_error_.empty() && counts_.f <= max_scene_triangles;
    b.size = cut;
    std::unique_lock<std::mutex> lock(mutex_);
    if (!clean) fed_all_ = true;
    if (!fed_all_ && cut > b.begin && !parser_done_) {
        changed_.wait(lock, [&] { return ready_.size() < blocks_ahead || parser_done_; });
        if (!parser_done_) ready_.push_back(std::move(b));
    }
    if (!b.bytes.empty()) spare_.push_back(std::move(b));
    lock.unlock();
    changed_.notify_all();
    b = std::move(next);
}

ScannedObj::int_type ScannedObj::underflow() {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!reading_.bytes.empty()) spare_.push_back(std::move(reading_));
    reading_ = Block{};
    changed_.notify_all();
    changed_.wait(lock, [&] { return !ready_.empty() || fed_all_; });
    if (ready_.empty()) {
        setg(nullptr, nullptr, nullptr);
        return traits_type::eof();
    }
    reading_ = std::move(ready_.front());
    ready_.pop_front();
    lock.unlock();
    changed_.notify_all();
    char* base = reading_.bytes.data();
    setg(base + reading_.begin, base + reading_.begin, base + reading_.size);
    return traits_type::to_int_type(*gptr());
}

bool ScannedObj::next_block(std::string_view& text) {
    if (gptr() == egptr() && underflow() == traits_type::eof()) return false;
    text = std::string_view(gptr(), static_cast<size_t>(egptr() - gptr()));
    setg(eback(), egptr(), egptr());  // all of it is the caller's now
    return true;
}

ObjCounts ScannedObj::finish() {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        parser_done_ = true;
    }
    changed_.notify_all();
    thread_.join();
    if (failure_) std::rethrow_exception(failure_);
    if (!read_error_.empty()) throw InputError(path_, 0, read_error_);
    if (!encoding_error_.empty()) throw InputError(path_, encoding_line_, encoding_error_);
    if (!line_error_.empty()) throw InputError(path_, line_error_line_, line_error_);
    if (counts_.f > max_scene_triangles)
        throw InputError(path_, 0, "has " + std::to_string(counts_.f) + " faces; a scene may have at most " +
                                       std::to_string(max_scene_triangles) + " triangles (max_scene_triangles)");
    return counts_;
}

}  // namespace shadelab::obj_scan
