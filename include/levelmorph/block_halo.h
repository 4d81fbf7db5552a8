// Gathering one block of an SdfGrid together with a halo of its neighbours into a dense padded array,
// so stencils (upwind differences, WENO, interface tests) run without per-sample hash or table lookups.
#pragma once
#include <algorithm>
#include <cstring>
#include <vector>

#include "levelmorph/sdf_grid.h"

namespace lm {

/// @brief Padded edge length for halo H.
template <int H>
inline constexpr int kPadded = kBlockDim + 2 * H;
/// @brief Index of local position (x, y, z) in a padded array of halo H, x fastest.
template <int H>
inline constexpr int padIndex(int x, int y, int z) {  // x, y, z in [-H, 8 + H)
  return ((z + H) * kPadded<H> + (y + H)) * kPadded<H> + (x + H);
}

/// @brief Overwrites halo entries that lie outside the domain with the nearest in-domain entry of the same
/// array.
/// @param g    the grid
/// @param b    the block `out` was gathered around
/// @param out  kPadded<H>^3 floats
template <int H>
void clampHaloToDomain(const SdfGrid& g, const Coord& b, float* out) {
  const Coord nb = g.blockDims();
  if (b.i > 0 && b.j > 0 && b.k > 0 && b.i + 1 < nb.i && b.j + 1 < nb.j && b.k + 1 < nb.k) return;
  const Coord d = g.voxelDims(), base{b.i * kBlockDim, b.j * kBlockDim, b.k * kBlockDim};
  auto clampLocal = [&](int x, int a) { return std::clamp(base[a] + x, 0, d[a] - 1) - base[a]; };
  for (int z = -H; z < kBlockDim + H; ++z)
    for (int y = -H; y < kBlockDim + H; ++y)
      for (int x = -H; x < kBlockDim + H; ++x) {
        const int cx = clampLocal(x, 0), cy = clampLocal(y, 1), cz = clampLocal(z, 2);
        if (cx != x || cy != y || cz != z) out[padIndex<H>(x, y, z)] = out[padIndex<H>(cx, cy, cz)];
      }
}

/// @brief What a halo reads beyond the edge of the domain.
enum class Edge { Fill, Clamp };  // Fill: outsideValue; Clamp: the nearest sample in the domain (Neumann)

/// @brief Fills out[kPadded<H>^3] around block `b`.
/// @param g             the grid whose blocks and slots are read
/// @param b             the block at the centre
/// @param leafValues    leafValues(slot): a pointer to the 512 floats of a leaf, laid out like Block
/// @param outsideValue  what Outside tiles (and, with Edge::Fill, positions outside the domain) read
/// @param insideValue   what Inside tiles read
/// @param out           kPadded<H>^3 floats
/// @param edge          what positions outside the domain read
template <int H, class LeafValues>
void gatherHalo(const SdfGrid& g, const Coord& b, LeafValues&& leafValues, float outsideValue, float insideValue,
                float* out, Edge edge = Edge::Fill) {
  static_assert(H >= 0 && H <= kBlockDim);
  const Coord nb = g.blockDims();
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (H == 0 && (dx || dy || dz)) continue;
        // Range of local coordinates of the neighbour block that falls inside the padded box.
        auto range = [](int d, int& lo, int& hi) {
          lo = d < 0 ? kBlockDim - H : 0;
          hi = d > 0 ? H : kBlockDim;  // exclusive
        };
        int x0, x1, y0, y1, z0, z1;
        range(dx, x0, x1);
        range(dy, y0, y1);
        range(dz, z0, z1);
        const Coord n{b.i + dx, b.j + dy, b.k + dz};
        const bool inside = n.i >= 0 && n.j >= 0 && n.k >= 0 && n.i < nb.i && n.j < nb.j && n.k < nb.k;
        const int32_t s = inside ? g.slot(n) : SdfGrid::kOutsideTile;
        const float* src = s >= 0 ? leafValues(s) : nullptr;
        const float fill = s == SdfGrid::kInsideTile ? insideValue : outsideValue;
        for (int z = z0; z < z1; ++z)
          for (int y = y0; y < y1; ++y) {
            float* row = out + padIndex<H>(dx * kBlockDim + x0, dy * kBlockDim + y, dz * kBlockDim + z);
            // Row lengths are compile-time constants (8 in the block, H in the halo): fixed-size copies
            // compile to a few moves, where a variable-length copy costs a library call per row.
            if (src) {
              const float* from = src + localIndex(x0, y, z);
              if (dx == 0)
                std::memcpy(row, from, kBlockDim * sizeof(float));
              else
                std::memcpy(row, from, H * sizeof(float));
            } else if (dx == 0) {
              std::fill_n(row, kBlockDim, fill);
            } else {
              std::fill_n(row, H, fill);
            }
          }
      }
  if (edge == Edge::Clamp && H > 0) clampHaloToDomain<H>(g, b, out);
}

/// @brief The grid's own values with halo H around leaf `slot`; beyond the domain edge the nearest sample
/// is repeated, so the edge never looks like an interface.
/// @param g     the grid
/// @param slot  a leaf slot (>= 0)
/// @param out   kPadded<H>^3 floats
template <int H>
void gatherHalo(const SdfGrid& g, int32_t slot, float* out) {
  gatherHalo<H>(
      g, g.leafBlock(slot), [&](int32_t s) { return g.leaf(s).v; }, g.background(), -g.background(), out, Edge::Clamp);
}

}  // namespace lm
