/**
 * @file image.hpp
 * @brief An 8-bit RGB image, a linear-light box downscale (the antialiasing
 *        step after supersampling) and a libpng writer.
 *
 * Header-only: included by tools/apps/arm_render.cpp and tools/bench only,
 * so libpng is linked into those binaries and nothing else.
 */
#pragma once

#include <png.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

namespace render {

/** Row-major RGB, top row first, 3 bytes per pixel. */
struct Image {
    int width = 0;
    int height = 0;
    std::vector<uint8_t> rgb;

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3, 0) {}
    const uint8_t* at(int x, int y) const { return &rgb[(static_cast<size_t>(y) * width + x) * 3]; }
    uint8_t* at(int x, int y) { return &rgb[(static_cast<size_t>(y) * width + x) * 3]; }
};

namespace detail {
// sRGB <-> linear tables: averaging sRGB bytes directly darkens every
// antialiased edge (a 50 % black/white edge would come out at 0.5 sRGB,
// i.e. 21 % light), so the downscale averages in linear light.
inline const std::array<float, 256>& srgb_to_linear_lut() {
    static const std::array<float, 256> lut = [] {
        std::array<float, 256> t{};
        for (int i = 0; i < 256; ++i) {
            const double c = i / 255.0;
            t[i] = static_cast<float>(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
        }
        return t;
    }();
    return lut;
}
// Linear -> sRGB byte through a 16384-entry table: finer than one output
// step everywhere (the steepest part, near black, moves 0.8 of a byte per
// 1/16384), and a pow() per channel was a tenth of the frame time.
constexpr int kLinearLutSize = 16384;
inline const std::array<uint8_t, kLinearLutSize + 1>& linear_to_srgb_lut() {
    static const std::array<uint8_t, kLinearLutSize + 1> lut = [] {
        std::array<uint8_t, kLinearLutSize + 1> t{};
        for (int i = 0; i <= kLinearLutSize; ++i) {
            const double v = static_cast<double>(i) / kLinearLutSize;
            const double c = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
            t[i] = static_cast<uint8_t>(std::lround(std::min(1.0, std::max(0.0, c)) * 255.0));
        }
        return t;
    }();
    return lut;
}
inline uint8_t linear_to_srgb(float v) {
    if (v <= 0.0f) return 0;
    if (v >= 1.0f) return 255;
    return linear_to_srgb_lut()[static_cast<size_t>(v * kLinearLutSize + 0.5f)];
}
}  // namespace detail

/**
 * Box-filter an RGBA framebuffer (bottom row first, as glReadPixels returns
 * it) of size (w*factor) x (h*factor) down to a w x h RGB image (top row
 * first).  factor 1 only flips and drops alpha.
 */
inline Image downscale_rgba_bottom_up(const std::vector<uint8_t>& rgba, int w, int h, int factor) {
    Image out(w, h);
    if (factor == 1) {
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const uint8_t* i = &rgba[(static_cast<size_t>(h - 1 - y) * w + x) * 4];
                uint8_t* o = out.at(x, y);
                o[0] = i[0];
                o[1] = i[1];
                o[2] = i[2];
            }
        return out;
    }
    const auto& lut = detail::srgb_to_linear_lut();
    const int W = w * factor;
    const float inv = 1.0f / static_cast<float>(factor * factor);
    for (int y = 0; y < h; ++y) {
        const int src_y0 = (h - 1 - y) * factor;
        for (int x = 0; x < w; ++x) {
            float acc[3] = {0, 0, 0};
            for (int dy = 0; dy < factor; ++dy) {
                const uint8_t* row = &rgba[(static_cast<size_t>(src_y0 + dy) * W + x * factor) * 4];
                for (int dx = 0; dx < factor; ++dx) {
                    acc[0] += lut[row[dx * 4 + 0]];
                    acc[1] += lut[row[dx * 4 + 1]];
                    acc[2] += lut[row[dx * 4 + 2]];
                }
            }
            uint8_t* o = out.at(x, y);
            for (int c = 0; c < 3; ++c) o[c] = detail::linear_to_srgb(acc[c] * inv);
        }
    }
    return out;
}

/**
 * Write img as an 8-bit RGB PNG (zlib level 0-9; 1 for throw-away frames).
 * Written to PATH.tmp and renamed, so a failed write never leaves a partial
 * PNG behind.
 * @throws std::runtime_error naming the file on any I/O or libpng error.
 */
inline void write_png(const std::string& path, const Image& img, int compression_level = 6) {
    const std::string tmp = path + ".tmp";
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error(path + ": cannot open for writing");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        std::fclose(f);
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": libpng initialisation failed");
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        std::fclose(f);
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": libpng write error");
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, static_cast<png_uint_32>(img.width), static_cast<png_uint_32>(img.height), 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    // Level 6 with adaptive filters: renders are mostly smooth gradients and
    // flat ground, where this is ~3x smaller than level 1 for ~2x the time.
    png_set_compression_level(png, compression_level);
    png_write_info(png, info);
    for (int y = 0; y < img.height; ++y)
        png_write_row(png, const_cast<png_bytep>(img.at(0, y)));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    const bool ok = std::fflush(f) == 0;
    if (std::fclose(f) != 0 || !ok) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": write failed");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": cannot rename " + tmp);
    }
}

}  // namespace render
