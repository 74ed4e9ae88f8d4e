// Hashing and a portable Gaussian RNG for the simulation oracles (CLIP encoder, detector):
// results must not depend on the standard library's distributions, so that a seeded
// mission repeats on every machine.
#pragma once

#include <cmath>
#include <cstdint>
#include <span>
#include <string_view>

#include <Eigen/Core>

namespace sage::sim::oracle {

inline uint64_t mix64(uint64_t z) {  // splitmix64 finaliser
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
inline uint64_t hash_bytes(uint64_t h, std::string_view s) {  // FNV-1a, chained
  h ^= 0xcbf29ce484222325ull;
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 0x100000001b3ull;
  }
  return mix64(h ^ (s.size() * 0x9E3779B97F4A7C15ull));
}
inline uint64_t hash_u64(uint64_t h, uint64_t v) {
  return mix64(h ^ mix64(v + 0x9E3779B97F4A7C15ull));
}
// A hash as a uniform number in [0, 1).
inline double unit_interval(uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ull;
    return mix64(state_);
  }
  // Uniform in (-1, 1).
  double symmetric() { return static_cast<double>(next() >> 11) * 0x1.0p-52 - 1.0; }
  // Fills `out` with N(0, 1) values (Marsaglia's polar method: no trigonometry).
  template <typename T>
  void gaussians(std::span<T> out) {
    size_t i = 0;
    while (i < out.size()) {
      const double u = symmetric(), v = symmetric();
      const double s = u * u + v * v;
      if (s >= 1.0 || s == 0.0) continue;
      const double f = std::sqrt(-2.0 * std::log(s) / s);
      out[i++] = static_cast<T>(u * f);
      if (i < out.size()) out[i++] = static_cast<T>(v * f);
    }
  }
  double gaussian() {
    double g[2];
    gaussians(std::span<double>(g, 2));
    return g[0];
  }

 private:
  uint64_t state_;
};

// Euclidean distance from p to an axis-aligned box (0 inside).
inline double box_distance(const Eigen::Vector3d& min, const Eigen::Vector3d& max,
                           const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = (min - p).cwiseMax(p - max).cwiseMax(0.0);
  return d.norm();
}

}  // namespace sage::sim::oracle
