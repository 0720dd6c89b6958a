#pragma once
/// \file io/from_chars.hpp
/// std::from_chars for float, double and long double, also where the standard library lacks
/// it (libc++ before 20; the feature-test macro __cpp_lib_to_chars says which): the fallback
/// reads exactly the text from_chars would (chars_format::general: an optional '-', digits
/// with an optional point and exponent, inf, infinity, nan, nan(chars), no '+', no
/// whitespace, no hex) and gives the same value, correctly rounded by strtof/strtod/strtold,
/// whatever the C locale's decimal point.

#include <cerrno>
#include <charconv>
#include <clocale>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <system_error>
#include <type_traits>

#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
#define BVH_HAVE_FLOAT_FROM_CHARS 1
#else
#define BVH_HAVE_FLOAT_FROM_CHARS 0
#endif

namespace bvh::io::detail {

/// End of the longest prefix of [first, last) that from_chars reads as a number, or `first`.
inline const char* scan_real(const char* first, const char* last) {
    const char* p = first;
    if (p != last && *p == '-') ++p;
    const auto is_digit = [](char c) { return c >= '0' && c <= '9'; };
    // Case-insensitive match of a lower-case word at p: its end, or nullptr.
    const auto word = [&](const char* text) -> const char* {
        const char* q = p;
        for (; *text != '\0'; ++text, ++q)
            if (q == last || (*q | 0x20) != *text) return nullptr;
        return q;
    };
    if (const char* inf = word("inf")) {
        const char* infinity = word("infinity");
        return infinity ? infinity : inf;
    }
    if (const char* nan = word("nan")) {
        if (nan != last && *nan == '(') {
            const char* q = nan + 1;
            while (q != last && (is_digit(*q) || ((*q | 0x20) >= 'a' && (*q | 0x20) <= 'z') || *q == '_')) ++q;
            if (q != last && *q == ')') return q + 1;
        }
        return nan;
    }
    const char* digits = p;
    while (p != last && is_digit(*p)) ++p;
    bool any_digit = p != digits;
    if (p != last && *p == '.') {
        const char* fraction = ++p;
        while (p != last && is_digit(*p)) ++p;
        any_digit = any_digit || p != fraction;
    }
    if (!any_digit) return first;
    if (p != last && (*p == 'e' || *p == 'E')) {  // an exponent counts only with its digits
        const char* q = p + 1;
        if (q != last && (*q == '+' || *q == '-')) ++q;
        const char* exponent = q;
        while (q != last && is_digit(*q)) ++q;
        if (q != exponent) p = q;
    }
    return p;
}

/// from_chars(first, last, value) by strtof/strtod/strtold: the same text, value and errors
/// (invalid_argument with ptr = first; result_out_of_range, value left unchanged, on overflow
/// and on underflow to zero; subnormal results are values).
template <class F>
std::from_chars_result from_chars_portable(const char* first, const char* last, F& value) {
    static_assert(std::is_floating_point_v<F>, "from_chars_portable reads float, double or long double");
    const char* const end = scan_real(first, last);
    if (end == first) return {first, std::errc::invalid_argument};
    std::string text(first, end);
    // strto* read the C locale's decimal point; the text has '.'.
    const char* point = std::localeconv()->decimal_point;
    if (point && std::strcmp(point, ".") != 0)
        if (const std::size_t dot = text.find('.'); dot != std::string::npos) text.replace(dot, 1, point);
    char* parsed_end = nullptr;
    errno = 0;
    F parsed;
    if constexpr (std::is_same_v<F, float>) parsed = std::strtof(text.c_str(), &parsed_end);
    else if constexpr (std::is_same_v<F, double>) parsed = std::strtod(text.c_str(), &parsed_end);
    else parsed = std::strtold(text.c_str(), &parsed_end);
    if (parsed_end != text.c_str() + text.size()) return {first, std::errc::invalid_argument};
    // ERANGE also flags subnormal results, which are representable: only overflow (inf) and
    // underflow to zero are out of range, as libstdc++'s from_chars has it.
    if (errno == ERANGE && (parsed == 0 || parsed > std::numeric_limits<F>::max() || parsed < -std::numeric_limits<F>::max()))
        return {end, std::errc::result_out_of_range};
    value = parsed;
    return {end, std::errc()};
}

/// std::from_chars where the library has it for floating point, else from_chars_portable.
template <class F>
std::from_chars_result from_chars_real(const char* first, const char* last, F& value) {
#if BVH_HAVE_FLOAT_FROM_CHARS
    return std::from_chars(first, last, value);
#else
    return from_chars_portable(first, last, value);
#endif
}

}  // namespace bvh::io::detail
