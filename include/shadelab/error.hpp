// error.hpp — the one error type for bad input.
// Every failure a user can cause (a missing file, a malformed line, a bad
// value) is an InputError: its what() is one line "file:line: message"
// (or "file: message" when there is no line), and the CLI exits 1 with it.
#pragma once
#include <stdexcept>
#include <string>

namespace shadelab {

struct InputError : std::runtime_error {
    std::string file;
    int line = 0;  // 1-based; 0 when the problem is not on one line
    std::string message;

    InputError(std::string file_, int line_, std::string message_)
        : std::runtime_error(format(file_, line_, message_)),
          file(std::move(file_)), line(line_), message(std::move(message_)) {}

    static std::string format(const std::string& file, int line, const std::string& message) {
        std::string s = file;
        if (line > 0) s += ":" + std::to_string(line);
        return s + ": " + message;
    }
};

}  // namespace shadelab
