// A branch-free float e^x - 1 that the compiler can vectorise (libm's expm1f is a call per value, and it
// was the largest single cost of cutting arrival frames). Internal to lm_levelset.
#pragma once
#include <bit>
#include <cstdint>

namespace lm::detail {

// e^x - 1 for x in [-80, 80], within 2 ulp of the exact value (tested against std::expm1). Cody-Waite
// reduction x = n ln2 + r with |r| <= ln2 / 2, then e^x - 1 = 2^n (e^r - 1) + (2^n - 1): for n = 0 this
// is e^r - 1 itself, so small arguments keep their full relative precision. e^r - 1 is its Taylor
// series to r^7 (truncation below 6e-9 relative for |r| <= ln2 / 2).
inline float expm1Fast(float x) {
  constexpr float kLog2e = 1.44269504088896341f;
  constexpr float kLn2Hi = 0.693145751953125f;      // ln 2 to 16 bits: n * kLn2Hi is exact
  constexpr float kLn2Lo = 1.428606765330187e-06f;  // ln 2 - kLn2Hi
  constexpr float kRound = 12582912.0f;             // 1.5 * 2^23: adding it rounds to an integer
  const float shifted = x * kLog2e + kRound;        // n sits in the low mantissa bits
  const float n = shifted - kRound;
  const float r = (x - n * kLn2Hi) - n * kLn2Lo;
  const float p =
      r + r * r * (0.5f + r * (1.f / 6 + r * (1.f / 24 + r * (1.f / 120 + r * (1.f / 720 + r * (1.f / 5040))))));
  // 2^n from n's bits, without a float-to-int conversion (which keeps the loops vectorisable).
  const float s = std::bit_cast<float>((std::bit_cast<int32_t>(shifted) - std::bit_cast<int32_t>(kRound) + 127) << 23);
  return s * p + (s - 1.0f);
}

}  // namespace lm::detail
