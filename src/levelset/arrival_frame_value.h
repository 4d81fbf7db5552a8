// The closed-form value of an arrival frame at a sample (see morph_arrival.h), shared by the solve (which
// cuts each block's tile windows from it) and the frames (which evaluate it). Internal to lm_levelset.
#pragma once
#include <algorithm>
#include <cmath>

#include "morph_arrival.h"

namespace lm::detail {

// Whether sample s of block b counts in the measures: inside the region, or everywhere without one.
inline bool inRegion(const SdfGrid* region, const Coord& b, int s) {
  if (!region) return true;
  const int32_t slot = region->slot(b);
  return slot >= 0 ? region->leaf(slot).v[s] < 0 : slot == SdfGrid::kInsideTile;
}

// A's value at sample s of the block in `slot` (a leaf, or a tile's +-band).
inline float sampleOf(const SdfGrid& a, int32_t slot, int s) {
  const float bg = a.background();
  return slot >= 0 ? a.leaf(slot).v[s] : (slot == SdfGrid::kInsideTile ? -bg : bg);
}

// Where A and B agree, the bound the frame starts from: the union's distance outside, the
// intersection's inside (A n B <= frame <= A u B).
inline float boundOf(float vA, float fb) { return vA < 0 ? std::max(vA, fb) : std::min(vA, fb); }

// A frame time: the fixed samples' relaxation factor e^{-t}, and e^t, from which each block's e^{b - t}
// is taken once (b its base times).
struct FrameTime {
  float decay;
  double growth;
  explicit FrameTime(double t) : decay(float(std::exp(-t))), growth(std::exp(t)) {}
  // e^{b - t} for base u = e^{-b} (0 where the class has no time in the block).
  float ahead(float u) const { return u > 0 ? float(1 / (double(u) * growth)) : 0.0f; }
};

// The value of a sample in the frame, given its code, A's value there, f_B, and its block's e^{b - t}
// per class (ahead) and code step. Branch-free, so that the loop over a block's samples vectorises.
[[gnu::always_inline]] inline float frameValue(uint16_t c, float vA, float fb, float ahead0, float ahead1, float delta,
                                               float decay, float bg) {
  const bool inA = vA < 0, inB = fb < 0;
  // Fixed: the frame starts from the bound u (boundOf). Between such a sample and S_B the frame's surface
  // may run through a sliver of A xor B thinner than a voxel, with no sample to carry an arrival time;
  // by the same exponential law its gap to S_B shrinks as e^{-t}, so the distance is
  // f_B + (u - f_B) e^{-t}: u at t = 0, f_B (the target's own value) as the morph converges.
  const float u = boundOf(vA, fb);
  const float relaxed = std::clamp(fb + (u - fb) * decay, std::min(u, fb), std::max(u, fb));  // no rounding past them
  // Changing: with speed equal to the distance to S_B the front's gap to S_B along the normal decays as
  // e^{-t}, so a sample at |f_B| from S_B reached at time T is (e^{T-t} - 1) |f_B| from the front at time
  // t (exact for a planar S_B; (T - t) |f_B| to first order near the front). e^{T - t} is the block's
  // e^{b - t} over the code's 1 - c delta (see CodeBlock).
  // One select per statement: nested conditionals keep the compiler from turning them into vector selects.
  const float ahead = inA ? ahead1 : ahead0;
  const float gap = (ahead / (1.0f - float(c) * delta) - 1.0f) * std::fabs(fb);
  const float front = inB ? gap : -gap;
  const float fixedValue = c == kPinnedCode ? u : relaxed;
  const bool changes = inA != inB;
  float v = changes ? front : fixedValue;
  v = v < -bg ? -bg : v;
  v = v > bg ? bg : v;
  // Frozen samples, and changing ones the front never reaches, keep A's value.
  const bool keepsA = changes & (c >= kFrozenCode);
  return keepsA ? vA : v;
}

}  // namespace lm::detail
