#pragma once
/// 8-bit RGB images for renders, texture atlases and figures: PNG in and out (stb), and the few
/// drawing primitives figures need (rectangles, anti-aliasing-free lines and discs, bitmap text).
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace hopnav::viz {

/// An sRGB colour, components in [0, 1].
using Rgb = Eigen::Vector3f;

/// Row-major RGB, 3 bytes per pixel, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;

  Image() = default;
  Image(int w, int h, const Rgb& fill = Rgb(1.0f, 1.0f, 1.0f));
  [[nodiscard]] bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  /// Sets pixel (x, y) (column, row); ignored outside the image.
  void set(int x, int y, const Rgb& c);
  /// Pixel (x, y) as [0, 1] components; (x, y) must be inside.
  [[nodiscard]] Rgb get(int x, int y) const;
};

/// One [0, 1] component as the nearest byte (clamped; NaN → 0).
std::uint8_t to_byte(float c);

/// PNG bytes of the image (stb_image_write; deterministic: fixed compression settings).
std::string encode_png(const Image& image);
/// Writes a PNG atomically. Throws InputError for an unwritable destination.
void write_png(const Image& image, const std::filesystem::path& path);
/// Reads a PNG as RGB (grey and alpha are converted). Throws InputError naming the file.
Image read_png(const std::filesystem::path& path);

/// Fills the rectangle [x, x + w) × [y, y + h), clipped to the image.
void fill_rect(Image& image, int x, int y, int w, int h, const Rgb& c);
/// A rectangle outline one pixel wide.
void draw_rect(Image& image, int x, int y, int w, int h, const Rgb& c);
/// A filled disc of radius r [px] at (cx, cy) [px].
void fill_disc(Image& image, double cx, double cy, double r, const Rgb& c);
/// Pastes `src` with its top-left corner at (x, y), clipped.
void paste(Image& image, const Image& src, int x, int y);

/// Pixel size of `text` in the bitmap font at integer `scale` (stb_easy_font, 6-7 px per character
/// at scale 1; lines separated by '\n').
Eigen::Vector2i text_size(const std::string& text, int scale);
/// Draws `text` with its top-left corner at (x, y) [px].
void draw_text(Image& image, int x, int y, const std::string& text, const Rgb& c, int scale);

}  // namespace hopnav::viz
