#pragma once
// Branch-free float logarithm and cosine for the noise draws, written as
// plain IEEE arithmetic (no library calls, no lookup tables) so that the
// compiler vectorises the per-pixel loop, and so that their results are the
// same bits on every x86-64 machine and in every lane or tail of the loop.
// Accuracy, checked over every input the noise generator can produce
// (tests/renderer/imaging/noise_math_test.cpp): a few ulp, far below the
// 1/255 step of the 8-bit image.
#include <cstdint>
#include <cstring>

namespace sonar::noise_math {

// SplitMix64 finaliser: a strong 64-bit mix, used as a counter-based
// generator (the draw for pixel i is mix(key + i)). The sequence is defined
// here, not by a library, and each pixel's draw depends only on (seed, frame,
// pixel): the bytes are the same whatever the threads or frames rendered.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline std::uint32_t bits_of(float x) {
  std::uint32_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
inline float float_of(std::uint32_t b) {
  float x;
  std::memcpy(&x, &b, sizeof x);
  return x;
}

// Natural logarithm of a positive normal float (Cephes logf: the mantissa
// brought into [sqrt(1/2), sqrt(2)), a degree-9 polynomial for log(1 + f),
// and log 2 split in two for the exponent).
inline float log_positive(float x) {
  const std::uint32_t b = bits_of(x);
  // Mantissa in [1, 2); when above sqrt(2) (bits 0x3FB504F3), halve it.
  // (Selections are written as integer arithmetic so that the loop that
  // calls this has no control flow left to vectorise around.)
  const std::uint32_t mant = (b & 0x007FFFFFu) | 0x3F800000u;
  const std::uint32_t high = static_cast<std::uint32_t>(mant > 0x3FB504F3u);
  const float m = float_of(mant - (high << 23));  // [sqrt(1/2), sqrt(2))
  const float e = static_cast<float>(static_cast<std::int32_t>(b >> 23) - 127 + static_cast<std::int32_t>(high));
  const float f = m - 1.0f;
  const float z = f * f;
  float y = 7.0376836292E-2f;
  y = y * f - 1.1514610310E-1f;
  y = y * f + 1.1676998740E-1f;
  y = y * f - 1.2420140846E-1f;
  y = y * f + 1.4249322787E-1f;
  y = y * f - 1.6668057665E-1f;
  y = y * f + 2.0000714765E-1f;
  y = y * f - 2.4999993993E-1f;
  y = y * f + 3.3333331174E-1f;
  y = y * f * z;
  y += -2.12194440E-4f * e;
  y += -0.5f * z;
  return f + y + 0.693359375f * e;
}

// cos(2 pi t) for t in [0, 1]: t in quarter turns is split into a whole
// number of quarters and a remainder within +-1/8 turn, where Cephes'
// minimax polynomials for sin and cos on [-pi/4, pi/4] apply.
inline float cos_two_pi(float t) {
  const float q = t * 4.0f;                                  // [0, 4]
  const std::int32_t n = static_cast<std::int32_t>(q + 0.5f);  // nearest quarter (q >= 0)
  const float x = (q - static_cast<float>(n)) * 1.57079632679489662f;  // [-pi/4, pi/4]
  const float z = x * x;
  const float c = ((2.443315711809948E-5f * z - 1.388731625493765E-3f) * z + 4.166664568298827E-2f) * z * z -
                  0.5f * z + 1.0f;
  const float s = ((-1.9515295891E-4f * z + 8.3321608736E-3f) * z - 1.6666654611E-1f) * z * x + x;
  // cos(n pi/2 + x): n mod 4 = 0: cos x, 1: -sin x, 2: -cos x, 3: sin x.
  const std::uint32_t odd = 0u - static_cast<std::uint32_t>(n & 1);  // all ones for odd n
  const std::uint32_t v = (bits_of(s) & odd) | (bits_of(c) & ~odd);
  return float_of(v ^ (static_cast<std::uint32_t>((n + 1) & 2) << 30));  // flip the sign for n = 1, 2
}

}  // namespace sonar::noise_math
