#pragma once
/// \file cli.hpp
/// Command-line parsing shared by the example programs: "--name value" or "--name=value"
/// options, flags, positional arguments, and the number formats they take.

#include <cstddef>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace examples {

/// A mistake on the command line; the programs print it with a hint to --help and exit 2.
struct UsageError : std::invalid_argument {
    using std::invalid_argument::invalid_argument;
};

/// The command line split into options (last one wins), flags and positional arguments.
struct Arguments {
    std::map<std::string, std::string> options;
    std::set<std::string> flags;
    std::vector<std::string> positional;

    bool has(const std::string& name) const { return options.count(name) || flags.count(name); }
    std::string get(const std::string& name, const std::string& fallback) const {
        const auto found = options.find(name);
        return found == options.end() ? fallback : found->second;
    }
};

/// Splits argv. `valued` names the options that take a value, `flags` those that do not;
/// anything else starting with "--" is a UsageError, as is a missing value.
inline Arguments split_arguments(int argc, const char* const* argv, const std::set<std::string>& valued,
                                 const std::set<std::string>& flags) {
    Arguments result;
    for (int i = 1; i < argc; ++i) {
        std::string arg = argv[i];
        if (arg.size() < 2 || arg[0] != '-' || arg == "-") {
            result.positional.push_back(arg);
            continue;
        }
        if (arg == "-h") arg = "--help";
        std::string value;
        bool has_value = false;
        if (const auto equals = arg.find('='); equals != std::string::npos) {
            value = arg.substr(equals + 1);
            arg = arg.substr(0, equals);
            has_value = true;
        }
        if (flags.count(arg)) {
            if (has_value) throw UsageError("option '" + arg + "' takes no value");
            result.flags.insert(arg);
        } else if (valued.count(arg)) {
            if (!has_value) {
                if (i + 1 >= argc) throw UsageError("option '" + arg + "' needs a value");
                value = argv[++i];
            }
            result.options[arg] = value;
        } else {
            throw UsageError("unknown option '" + arg + "'");
        }
    }
    return result;
}

/// A whole decimal number in [min, max]; `what` names the option in the error.
inline std::size_t parse_count(const std::string& text, const std::string& what, std::size_t min, std::size_t max) {
    std::size_t value = 0;
    bool ok = !text.empty() && text.size() <= 9;
    for (char c : text) {
        ok = ok && c >= '0' && c <= '9';
        if (ok) value = value * 10 + std::size_t(c - '0');
    }
    if (!ok || value < min || value > max)
        throw UsageError(what + ": '" + text + "' is not a whole number in [" + std::to_string(min) + ", " +
                         std::to_string(max) + "]");
    return value;
}

/// "WxH", e.g. "800x600"; each side in [1, 16384].
inline std::pair<std::size_t, std::size_t> parse_size(const std::string& text) {
    const auto x = text.find_first_of("xX");
    if (x == std::string::npos) throw UsageError("--size: '" + text + "' is not of the form WxH, e.g. 800x600");
    return {parse_count(text.substr(0, x), "--size width", 1, 16384),
            parse_count(text.substr(x + 1), "--size height", 1, 16384)};
}

/// "A..B" or a single depth "A"; A <= B <= 64.
inline std::pair<std::size_t, std::size_t> parse_depth_range(const std::string& text) {
    const auto dots = text.find("..");
    if (dots == std::string::npos) {
        const std::size_t depth = parse_count(text, "--depth", 0, 64);
        return {depth, depth};
    }
    const std::size_t first = parse_count(text.substr(0, dots), "--depth", 0, 64);
    const std::size_t last = parse_count(text.substr(dots + 2), "--depth", 0, 64);
    if (first > last) throw UsageError("--depth: '" + text + "' is an empty range");
    return {first, last};
}

}  // namespace examples
