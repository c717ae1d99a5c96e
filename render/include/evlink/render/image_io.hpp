// Loading background textures and writing rendered irradiance as images a person can look at.
//
// Texture: any image OpenCV reads, converted to grey; 8-bit values are sRGB-decoded
//   (IEC 61966-2-1: c ≤ 0.04045 → c/12.92, else ((c + 0.055)/1.055)^2.4), 16-bit and float
//   values are taken as linear; the result is a linear reflectance in [0, 1].
// Image: PNG (8-bit, tone-mapped) or TIFF (.tif/.tiff: 32-bit float lux, no tone mapping).
//   Log tone map: v = (log10 E − lo)/(hi − lo), lo = log10(1st percentile) − 0.3, hi = log10(max),
//   then 8-bit sRGB-like gamma 1/2.2. Linear: v = E / (99.5th percentile).
#pragma once

#include <filesystem>
#include <memory>
#include <span>

#include "evlink/render/scene_instant.hpp"

namespace evlink::render {

/// Loads a texture. Throws IoError when the file cannot be read as an image.
[[nodiscard]] std::shared_ptr<const Texture> load_texture(const std::filesystem::path& path);

enum class ToneMap { kLog, kLinear };

/// Writes width × height lux values (row-major, top first). Throws IoError on failure.
void write_image(const std::filesystem::path& path, int width, int height, std::span<const float> lux,
                 ToneMap tone = ToneMap::kLog);

}  // namespace evlink::render
