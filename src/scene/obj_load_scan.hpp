// obj_load_scan.hpp — the OBJ text on its way to the parser (tinyobjloader,
// or obj_load_plain.hpp for a plain file), pre-scanned.
//
// tinyobjloader's number parser turns `nan` or garbage into 0 and its
// index parser (atoi) reads `1x` as 1 and wraps `4294967299` to 3, all
// without a word: so every `v` and `f` line is checked here first, and
// reported with its line. The scan runs on its own thread, a few blocks
// ahead of the parser, which reads only text the scan has passed: the
// file is read once, never held whole, and the scan costs no time beside
// the parse. Internal to src/scene/obj_load*.cpp.
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <streambuf>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "scene/obj_usemtl.hpp"

namespace shadelab::obj_scan {

// What the scan counts: `v` lines, `f` lines with 3+ corners, and whether
// the file has any `s` statement (smoothing groups are then explicit).
// And the `usemtl` lines that select a material for no face (obj_usemtl.hpp).
struct ObjCounts {
    size_t v = 0, f = 0;
    bool has_s = false;
    std::vector<IdleUsemtl> idle_usemtl;
};

// The OBJ text as a stream buffer for tinyobjloader. The constructor opens
// the file (throwing InputError when it is missing, not a regular file or
// unreadable) and starts the scan. After the first problem the parser
// sees the end of the text, while the scan reads on to the end: a NUL byte
// anywhere is reported before a bad line, a bad line before too many faces
// (the order of the checks when the whole file was read first).
class ScannedObj : public std::streambuf {
public:
    explicit ScannedObj(const std::string& path);
    ~ScannedObj() override;
    ScannedObj(const ScannedObj&) = delete;
    ScannedObj& operator=(const ScannedObj&) = delete;

    // Waits for the scan to end (the parser reads no more); throws the first
    // problem it found as InputError (its line, when it has one).
    ObjCounts finish();

    // The next passed text, whole lines, for a parser that reads blocks in
    // place instead of characters (obj_load_plain.hpp); valid until the
    // next call. False at the end of what the scan passes.
    bool next_block(std::string_view& text);

protected:
    int_type underflow() override;

private:
    struct Block {
        std::vector<char> bytes;
        size_t begin = 0, size = 0;  // the passed text, bytes[begin, size): whole lines
    };
    void scan();
    void scan_blocks();
    bool read_more(Block& b, size_t& have, bool& eof);
    void check_lines(const Block& b, size_t cut);
    void hand_over(Block& b, size_t cut, size_t& have);
    Block fresh_block(size_t at_least);

    std::string path_;
    std::FILE* file_;
    // The scan's findings, read only after join (finish).
    ObjCounts counts_;
    UsemtlTracker usemtl_;
    int line_ = 0;                 // lines scanned so far
    unsigned long long newlines_ = 0;  // '\n' bytes before the current block (a NUL's line)
    size_t bytes_before_ = 0;          // bytes before the current block
    std::string read_error_, encoding_error_, line_error_;
    int encoding_line_ = 0, line_error_line_ = 0;
    std::exception_ptr failure_;   // anything else the scan threw (bad_alloc)
    // The blocks between the two threads.
    std::mutex mutex_;
    std::condition_variable changed_;
    std::deque<Block> ready_, spare_;
    Block reading_;               // the block the parser reads now
    bool fed_all_ = false;      // the scan hands over no more blocks
    bool scan_done_ = false, parser_done_ = false;
    // Set when the text is dropped unfinished (the destructor before
    // finish): nobody will read the scan's findings, so it stops reading.
    std::atomic<bool> abandoned_{false};
    std::thread thread_;
};

// The line of the k-th (from 0) `v` line, or of the k-th `f` line with 3+
// corners, of a file the scan passed; 0 when there is none. For messages
// only: it reads the file again.
int vertex_line(const std::string& path, size_t k);
int face_line(const std::string& path, size_t k);

}  // namespace shadelab::obj_scan
