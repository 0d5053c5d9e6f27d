#pragma once
/// Reproducible random numbers. Written by hand because the standard distributions are
/// implementation-defined: the same seed must give the same numbers with every compiler, thread
/// count and process count. A generator is keyed by (seed, stream), so item i of a parallel loop
/// draws from its own stream and results do not depend on scheduling.
#include <cmath>
#include <cstdint>
#include <numbers>

namespace hopnav::core {

/// Every tag hopnav mixes into a seed or stream, in one place so that no two uses of the same
/// seed draw the same numbers by accident. Changing a value changes every result drawn with it.
namespace stream_tag {
/// generate_body: the roughening of a generated body (stream of Rng(seed, ·)).
inline constexpr std::uint64_t kBodyShape = 0xb0d1;
/// The exterior expansion's fixed sample directions (the seed itself).
inline constexpr std::uint64_t kExteriorExpansion = 0x4d756c7469706f6cULL;
/// Sample generation: the start-state draws, XORed into the seed; hop i keeps stream i.
inline constexpr std::uint64_t kSampleStart = 0x5374617274537461ULL;
/// Evaluation: the simulated hops' seed (mix64(seed ^ tag)).
inline constexpr std::uint64_t kEvaluationHops = 0xe7a1'0a7e'5eed'0001ULL;
/// Evaluation: a randomized policy's choices, XORed into the seed; run r keeps stream r.
inline constexpr std::uint64_t kEvaluationPolicy = 0x9011'c7a9'0000'0002ULL;
/// Validation rollouts (hopnav train's selection): the hops', the policy's and the start points'
/// streams, a domain of their own so that selection never sees an evaluation's hops.
inline constexpr std::uint64_t kValidationHops = 0x7a11'da7e'5eed'0003ULL;
inline constexpr std::uint64_t kValidationPolicy = 0x7a11'da7e'9011'0004ULL;
inline constexpr std::uint64_t kValidationStart = 0x7a11'da7e'57a7'0005ULL;
/// Evaluation with random starts near the scenario start (EvaluationOptions::start_radius_m).
inline constexpr std::uint64_t kEvaluationStart = 0xe7a1'0a7e'57a7'0006ULL;
/// Localization (EvaluationOptions::localization_sigma_m): the fixes' noise and the belief's
/// particle draws and resampling (run r keeps stream r), and the particles' predicted hops
/// (mix64(seed ^ tag)), in evaluation's and validation's domains.
inline constexpr std::uint64_t kEvaluationFix = 0xe7a1'0a7e'f1c5'0007ULL;
inline constexpr std::uint64_t kEvaluationBelief = 0xe7a1'0a7e'be11'0008ULL;
inline constexpr std::uint64_t kValidationFix = 0x7a11'da7e'f1c5'0009ULL;
inline constexpr std::uint64_t kValidationBelief = 0x7a11'da7e'be11'000aULL;
}  // namespace stream_tag

/// SplitMix64 finalizer: a bijective 64-bit mix.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// xoshiro256** seeded from (seed, stream) through SplitMix64.
class Rng {
 public:
  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0) {
    std::uint64_t z = mix64(seed) ^ mix64(stream ^ 0x6a09e667f3bcc909ULL);
    for (auto& s : s_) {
      z += 0x9e3779b97f4a7c15ULL;
      s = mix64(z);
    }
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias below 2^-64·n).
  std::uint64_t below(std::uint64_t n) {
    __extension__ using U128 = unsigned __int128;
    return static_cast<std::uint64_t>((static_cast<U128>(next()) * n) >> 64);
  }
  /// Standard normal by Box–Muller (two uniforms per call, no cached state).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  static constexpr std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4]{};
};

}  // namespace hopnav::core
