#pragma once
/// \file pgm.hpp
/// 8-bit greyscale images and the binary PGM (P5) format they are written in.

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace examples {

/// Row-major 8-bit greyscale image; row 0 is the top of the picture.
struct GrayImage {
    std::size_t width = 0, height = 0;
    std::vector<std::uint8_t> pixels;  ///< width * height values, 0 = black

    GrayImage() = default;
    GrayImage(std::size_t w, std::size_t h, std::uint8_t value = 0) : width(w), height(h), pixels(w * h, value) {}
    std::uint8_t& at(std::size_t x, std::size_t y) { return pixels[y * width + x]; }
    std::uint8_t at(std::size_t x, std::size_t y) const { return pixels[y * width + x]; }
};

/// Writes `image` as binary PGM (P5, maxval 255). Throws std::runtime_error naming the path
/// when the file cannot be written.
inline void write_pgm(const std::string& path, const GrayImage& image) {
    std::ofstream out(path, std::ios::binary);
    if (!out) throw std::runtime_error("cannot open '" + path + "' for writing");
    out << "P5\n" << image.width << ' ' << image.height << "\n255\n";
    out.write(reinterpret_cast<const char*>(image.pixels.data()), std::streamsize(image.pixels.size()));
    if (!out) throw std::runtime_error("cannot write '" + path + "'");
}

/// Reads a binary PGM with maxval 255 as write_pgm writes it (comments after the magic are
/// skipped). Throws std::runtime_error naming the path on anything else.
inline GrayImage read_pgm(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot open '" + path + "'");
    const auto fail = [&](const std::string& why) { return std::runtime_error("'" + path + "': " + why); };
    std::string magic;
    in >> magic;
    if (magic != "P5") throw fail("not a binary PGM (magic '" + magic + "')");
    const auto next_number = [&]() {
        in >> std::ws;
        while (in.peek() == '#') {
            std::string comment;
            std::getline(in, comment);
            in >> std::ws;
        }
        long long value = -1;
        if (!(in >> value) || value < 0) throw fail("bad header");
        return std::size_t(value);
    };
    const std::size_t width = next_number(), height = next_number(), maxval = next_number();
    if (maxval != 255) throw fail("maxval " + std::to_string(maxval) + " is not 255");
    if (in.get() == EOF) throw fail("no pixel data");  // the single whitespace after maxval
    GrayImage image(width, height);
    in.read(reinterpret_cast<char*>(image.pixels.data()), std::streamsize(image.pixels.size()));
    if (std::size_t(in.gcount()) != image.pixels.size()) throw fail("truncated pixel data");
    return image;
}

}  // namespace examples
