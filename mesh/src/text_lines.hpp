#pragma once
// Private: the line and word splitting that the format checks and the PLY reader share.
#include <algorithm>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hopnav::mesh::detail {

/// Splits `line` at spaces and tabs (and \f, \v) into `words` (cleared first).
inline void split_words(std::string_view line, std::vector<std::string_view>& words) {
  words.clear();
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\f' || c == '\v'; };
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && blank(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !blank(line[j])) ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
}

/// The lines of a text, one at a time (LF or CRLF line ends; a final line without one counts).
class Lines {
 public:
  explicit Lines(std::string_view text, std::size_t position = 0, std::size_t line_number = 0)
      : text_(text), pos_(position), number_(line_number) {}
  /// The next line, without its line end; false at the end of the text.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    pos_ = end + 1;
    ++number_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  }
  /// 1-based number of the line last returned.
  [[nodiscard]] std::size_t number() const { return number_; }
  /// Offset of the first byte after the line last returned and its line end.
  [[nodiscard]] std::size_t position() const { return std::min(pos_, text_.size()); }

 private:
  std::string_view text_;
  std::size_t pos_;
  std::size_t number_;
};

/// The whole of `s` as an integer (an optional leading '+' allowed).
inline bool parse_integer(std::string_view s, std::int64_t& out) {
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last && first != last;
}

/// The whole of `s` as a number (an optional leading '+'; out-of-range values saturate).
inline bool parse_number(std::string_view s, double& out) {
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (first != last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, out);
  return (ec == std::errc() || ec == std::errc::result_out_of_range) && ptr == last && first != last;
}

/// Offset of the first byte of `text` that is a control character other than tab, CR and LF (a
/// NUL, form feed or vertical tab, say), or npos. Text formats are checked for these first: the
/// libraries split lines and words at some of them and not others (assimp ends a line at \f
/// and \0), so a check that read them differently would be checking another file.
inline std::size_t find_control_character(std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if ((c < 32 && c != '\t' && c != '\r' && c != '\n') || c == 127) return i;
  }
  return std::string_view::npos;
}

/// At most `max` characters of `s` for a message, non-printable bytes as '?'.
inline std::string printable(std::string_view s, std::size_t max = 32) {
  std::string out(s.substr(0, max));
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  }
  return s.size() > max ? out + "..." : out;
}

}  // namespace hopnav::mesh::detail
