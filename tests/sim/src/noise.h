// Deterministic procedural noise: integer hashing and multi-octave value noise.
//
// Everything the scene draws comes from these pure functions of (seed,
// coordinates), so output never depends on time, threads or addresses.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace canopy::sim {

// Avalanching 32-bit integer hash (lowbias32).
inline uint32_t hash32(uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}

inline uint32_t hashCombine(uint32_t seed, uint32_t value) {
    return hash32(seed ^ (value + 0x9e3779b9U + (seed << 6) + (seed >> 2)));
}

inline uint32_t hash2(uint32_t seed, int32_t ix, int32_t iy) {
    return hashCombine(hashCombine(seed, static_cast<uint32_t>(ix)), static_cast<uint32_t>(iy));
}

inline constexpr double kHashToUnit = 1.0 / 4294967296.0;

// Uniform in [0, 1) from a hash.
inline double unitFromHash(uint32_t h) {
    return static_cast<double>(h) * kHashToUnit;
}

// Lattice value in [0, 1): one multiply-xor mix plus one avalanche (hot path).
inline double latticeValue(uint32_t seed, int32_t ix, int32_t iy) {
    constexpr uint32_t kPrimeX = 0x8da6b343U;
    constexpr uint32_t kPrimeY = 0xd8163841U;
    return unitFromHash(hash32((static_cast<uint32_t>(ix) * kPrimeX) ^
                               (static_cast<uint32_t>(iy) * kPrimeY) ^ seed));
}

inline double smoothStep01(double t) {
    return t * t * (3.0 - 2.0 * t);
}

inline double smoothStep(double edge0, double edge1, double x) {
    const double t = std::fmin(1.0, std::fmax(0.0, (x - edge0) / (edge1 - edge0)));
    return smoothStep01(t);
}

// Bilinear value noise with smoothstep fade, values in [0, 1), period 1.
// floor() without a libm call (baseline x86-64 has no SSE4.1 round);
// valid for |x| < 2^31.
inline int32_t fastFloor(double x) {
    const auto i = static_cast<int32_t>(x);
    return x < static_cast<double>(i) ? i - 1 : i;
}

inline double valueNoise(uint32_t seed, double x, double y) {
    const int32_t ix = fastFloor(x);
    const int32_t iy = fastFloor(y);
    const double tx = smoothStep01(x - ix);
    const double ty = smoothStep01(y - iy);
    const double v00 = latticeValue(seed, ix, iy);
    const double v10 = latticeValue(seed, ix + 1, iy);
    const double v01 = latticeValue(seed, ix, iy + 1);
    const double v11 = latticeValue(seed, ix + 1, iy + 1);
    const double a = v00 + (v10 - v00) * tx;
    const double b = v01 + (v11 - v01) * tx;
    return a + (b - a) * ty;
}

// Fractal sum of `octaves` value-noise octaves (frequency x2, amplitude x0.5),
// normalised to [0, 1). Each octave gets its own seed and a rotation-like
// offset so lattice lines do not align across octaves.
inline double fbm(uint32_t seed, double x, double y, int octaves) {
    constexpr double kLacunarity = 2.03;
    constexpr double kGain = 0.5;
    constexpr double kOctaveShift = 17.31;
    double sum = 0.0;
    double norm = 0.0;
    double amp = 1.0;
    for (int o = 0; o < octaves; ++o) {
        sum += amp * valueNoise(hashCombine(seed, static_cast<uint32_t>(o)), x + o * kOctaveShift,
                                y - o * kOctaveShift);
        norm += amp;
        amp *= kGain;
        x *= kLacunarity;
        y *= kLacunarity;
    }
    return norm > 0.0 ? sum / norm : 0.5;
}

// Approximately standard-normal value from a hash (sum of three uniforms,
// rescaled to unit variance): cheap and deterministic sensor noise.
inline double gaussianFromHash(uint32_t h) {
    constexpr double kUnitVarianceScale = 2.0;  // var(sum of 3 U(0,1)) = 1/4
    const double a = unitFromHash(h);
    const double b = unitFromHash(hash32(h ^ 0x68e31da4U));
    const double c = unitFromHash(hash32(h ^ 0xb5297a4dU));
    return (a + b + c - 1.5) * kUnitVarianceScale;
}

// Deterministic uniform stream from a base hash.
class HashStream {
  public:
    explicit HashStream(uint32_t state) : state_(state) {}
    double next() {
        state_ = hash32(state_ + 0x9e3779b9U);
        return unitFromHash(state_);
    }
    double range(double lo, double hi) { return lo + (hi - lo) * next(); }
    uint32_t nextHash() {
        next();
        return hash32(state_);
    }

  private:
    uint32_t state_;
};

// Normal(0, 1) draw from a stream (Box-Muller on two uniforms).
inline double gaussian(HashStream& rng) {
    const double u1 = std::max(rng.next(), 1e-12);
    const double u2 = rng.next();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace canopy::sim
