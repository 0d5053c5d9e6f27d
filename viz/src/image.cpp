#include "hopnav/viz/image.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "hopnav/core/error.hpp"
#include "hopnav/core/file_io.hpp"

// stb's implementations, private to this file (static functions: no clash with Debian's libstb).
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#define STBI_FAILURE_USERMSG
#include <stb_image.h>
#include <stb_easy_font.h>

namespace hopnav::viz {

namespace {
std::size_t checked_bytes(int w, int h) {
  if (w <= 0 || h <= 0 || w > 65536 || h > 65536) {
    throw InputError("image", "size must be 1-65536 px per side, got " + std::to_string(w) + "x" + std::to_string(h));
  }
  return static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3;
}
}  // namespace

Image::Image(int w, int h, const Rgb& fill) : width(w), height(h), rgb(checked_bytes(w, h)) {
  const std::uint8_t c[3] = {to_byte(fill(0)), to_byte(fill(1)), to_byte(fill(2))};
  for (std::size_t k = 0; k < rgb.size(); ++k) rgb[k] = c[k % 3];
}

void Image::set(int x, int y, const Rgb& c) {
  if (!contains(x, y)) return;
  std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
  for (int k = 0; k < 3; ++k) p[k] = to_byte(c(k));
}

Rgb Image::get(int x, int y) const {
  const std::uint8_t* p = &rgb[(static_cast<std::size_t>(y) * width + x) * 3];
  return {p[0] / 255.0f, p[1] / 255.0f, p[2] / 255.0f};
}

std::uint8_t to_byte(float c) {
  if (!(c > 0.0f)) return 0;
  if (c >= 1.0f) return 255;
  return static_cast<std::uint8_t>(std::lround(c * 255.0f));
}

namespace {
void append_bytes(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
}
}  // namespace

std::string encode_png(const Image& image) {
  std::string bytes;
  if (stbi_write_png_to_func(append_bytes, &bytes, image.width, image.height, 3, image.rgb.data(), image.width * 3) == 0) {
    throw InternalError("PNG encoding failed");
  }
  return bytes;
}

void write_png(const Image& image, const std::filesystem::path& path) { core::write_file_atomically(path, encode_png(image)); }

Image read_png(const std::filesystem::path& path) {
  const std::string bytes = core::read_file(path);
  int w = 0, h = 0, channels = 0;
  stbi_uc* data = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), static_cast<int>(bytes.size()), &w, &h,
                                        &channels, 3);
  if (data == nullptr) throw InputError(path.string(), std::string("not a readable PNG: ") + stbi_failure_reason());
  Image image;
  image.width = w;
  image.height = h;
  image.rgb.assign(data, data + static_cast<std::size_t>(w) * h * 3);
  stbi_image_free(data);
  return image;
}

void fill_rect(Image& image, int x, int y, int w, int h, const Rgb& c) {
  for (int j = std::max(y, 0); j < std::min(y + h, image.height); ++j) {
    for (int i = std::max(x, 0); i < std::min(x + w, image.width); ++i) image.set(i, j, c);
  }
}

void draw_rect(Image& image, int x, int y, int w, int h, const Rgb& c) {
  fill_rect(image, x, y, w, 1, c);
  fill_rect(image, x, y + h - 1, w, 1, c);
  fill_rect(image, x, y, 1, h, c);
  fill_rect(image, x + w - 1, y, 1, h, c);
}

void fill_disc(Image& image, double cx, double cy, double r, const Rgb& c) {
  const int x0 = static_cast<int>(std::floor(cx - r)), x1 = static_cast<int>(std::ceil(cx + r));
  const int y0 = static_cast<int>(std::floor(cy - r)), y1 = static_cast<int>(std::ceil(cy + r));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
      if (dx * dx + dy * dy <= r * r) image.set(x, y, c);
    }
  }
}

void paste(Image& image, const Image& src, int x, int y) {
  for (int j = 0; j < src.height; ++j) {
    for (int i = 0; i < src.width; ++i) {
      if (!image.contains(x + i, y + j)) continue;
      std::memcpy(&image.rgb[(static_cast<std::size_t>(y + j) * image.width + x + i) * 3],
                  &src.rgb[(static_cast<std::size_t>(j) * src.width + i) * 3], 3);
    }
  }
}

namespace {
/// The quads stb_easy_font emits for `text` (4 vertices of 16 bytes each: x, y, z float + RGBA),
/// as boxes (x0, y0, x1, y1) in font units.
std::vector<Eigen::Vector4f> text_quads(const std::string& text) {
  std::string copy = text;
  std::vector<char> buffer(copy.size() * 1200 + 64);  // up to ~18 quads of 64 bytes per glyph
  unsigned char colour[4] = {255, 255, 255, 255};
  const int quads = stb_easy_font_print(0.0f, 0.0f, copy.data(), colour, buffer.data(), static_cast<int>(buffer.size()));
  std::vector<Eigen::Vector4f> boxes;
  for (int q = 0; q < quads; ++q) {
    float v[4][4];
    std::memcpy(v, buffer.data() + static_cast<std::ptrdiff_t>(q) * 64, sizeof v);
    boxes.emplace_back(std::min({v[0][0], v[1][0], v[2][0], v[3][0]}), std::min({v[0][1], v[1][1], v[2][1], v[3][1]}),
                       std::max({v[0][0], v[1][0], v[2][0], v[3][0]}), std::max({v[0][1], v[1][1], v[2][1], v[3][1]}));
  }
  return boxes;
}
}  // namespace

Eigen::Vector2i text_size(const std::string& text, int scale) {
  // Measured from the glyph quads: stb_easy_font_width under-counts wide glyphs.
  float w = 0.0f, h = 0.0f;
  for (const Eigen::Vector4f& b : text_quads(text)) {
    w = std::max(w, b(2));
    h = std::max(h, b(3));
  }
  const auto s = static_cast<float>(scale);
  return {static_cast<int>(std::ceil(w * s)), static_cast<int>(std::ceil(h * s))};
}

void draw_text(Image& image, int x, int y, const std::string& text, const Rgb& c, int scale) {
  const auto s = static_cast<float>(scale);
  for (const Eigen::Vector4f& b : text_quads(text)) {
    fill_rect(image, x + static_cast<int>(std::lround(b(0) * s)), y + static_cast<int>(std::lround(b(1) * s)),
              static_cast<int>(std::lround((b(2) - b(0)) * s)), static_cast<int>(std::lround((b(3) - b(1)) * s)), c);
  }
}

}  // namespace hopnav::viz
