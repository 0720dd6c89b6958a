#pragma once
/// \file off_error.hpp
/// The exception thrown for OFF files that cannot be read or written.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>

namespace bvh::io {

/// A malformed or unreadable OFF file. `what()` reads "file:line: reason" (the compiler
/// convention, so editors can jump to it), or "file: reason" when no line applies
/// (the file cannot be opened, a write failed).
class OffError : public std::runtime_error {
public:
    OffError(std::string file, std::size_t line, std::string reason)
        : std::runtime_error(format(file, line, reason)),
          file_(std::move(file)),
          reason_(std::move(reason)),
          line_(line) {}

    /// The file name (or stream name) given to the reader or writer.
    const std::string& file() const noexcept { return file_; }
    /// The 1-based line the problem was found on; 0 when it concerns no particular line.
    std::size_t line() const noexcept { return line_; }
    /// What is wrong, without file and line.
    const std::string& reason() const noexcept { return reason_; }

private:
    static std::string format(const std::string& file, std::size_t line, const std::string& reason) {
        return line == 0 ? file + ": " + reason : file + ":" + std::to_string(line) + ": " + reason;
    }

    std::string file_;
    std::string reason_;
    std::size_t line_;
};

}  // namespace bvh::io
