#pragma once
/// Errors of every hopnav library. Library code reports problems only by throwing these.
#include <stdexcept>
#include <string>

namespace hopnav {

/// Base of every exception hopnav throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input from the user: a file that is missing, malformed, or describes something unusable,
/// or a bad option value. `source()` names the file (or option) at fault; `what()` reads
/// "<source>: <problem>" so that it can be printed as one line.
class InputError : public Error {
 public:
  InputError(std::string source, const std::string& problem)
      : Error(source.empty() ? problem : source + ": " + problem),
        source_(std::move(source)),
        problem_(problem) {}
  [[nodiscard]] const std::string& source() const noexcept { return source_; }
  [[nodiscard]] const std::string& problem() const noexcept { return problem_; }

 private:
  std::string source_;
  std::string problem_;
};

/// A failure of hopnav itself or of a library it calls (not the user's fault).
class InternalError : public Error {
 public:
  using Error::Error;
};

}  // namespace hopnav
