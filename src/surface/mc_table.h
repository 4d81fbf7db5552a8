// Private: the marching-cubes case table, generated from first principles (no hand-typed 256 entries).
//
// For one cell with a given inside/outside sign pattern (8 bits) and a resolution bit per ambiguous face
// (6 bits), the surface is built as follows:
//  1. On each of the 6 faces, the contour is a set of segments between the crossings on the face's edges:
//     2 crossings give one segment; 4 crossings (an ambiguous face, signs alternating around it) give two
//     segments, cutting off either the two outside corners (the inside corners are "connected" through the
//     face, the face bit is 1) or the two inside corners (bit 0). The caller decides the bit from the face's
//     own four samples only (asymptotic decider), so the two cells sharing a face always agree.
//  2. Every segment is oriented so that, looking at the face from outside the cell, the inside region lies
//     to its right (equivalently: with n the face's outward normal and d the segment direction, n x d
//     points to the outside part of the face). The neighbour across the face sees the same segment with
//     the opposite normal, so it traverses it the other way: shared edges get opposite directions.
//  3. Each crossing lies on two faces, so it has exactly one incoming and one outgoing segment; following
//     them gives closed loops. A loop traversed in this order is counter-clockwise seen from outside the
//     solid, so triangulating it in loop order gives outward normals.
//  4. Each loop is triangulated by minimum total diagonal length (on the edge midpoints). Diagonals
//     between two crossings on a common face lie in that face and could coincide with one chosen by the
//     neighbouring cell (an edge used four times: non-manifold). They are avoided where possible (large
//     penalty) and, where a loop cannot do without, allowed for only one of the two cells sharing the face
//     (see inFaceAllowed), so every edge of the output is used by exactly two triangles.
//
// Conventions. Corner n sits at offset (n & 1, (n >> 1) & 1, (n >> 2) & 1). Edge e runs along axis
// a = e >> 2 from corner edgeCorner0(e) to edgeCorner0(e) | (1 << a); bit 0 of (e & 3) is the offset along
// the lower perpendicular axis, bit 1 along the higher one. Face f is normal to axis f >> 1, on the low
// (f & 1 == 0) or high side. faceCorner(f, q) lists the face's corners in the canonical order
// (0,0), (1,0), (0,1), (1,1) of its two in-plane axes (lower axis first): the decider reads them in that
// order, which is the same from both cells sharing the face.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

namespace lm::mc {

constexpr std::array<int, 2> perpAxes(int a) {
  return a == 0 ? std::array<int, 2>{1, 2} : (a == 1 ? std::array<int, 2>{0, 2} : std::array<int, 2>{0, 1});
}
constexpr int edgeAxis(int e) { return e >> 2; }
constexpr int edgeCorner0(int e) {
  auto p = perpAxes(e >> 2);
  return ((e & 1) << p[0]) | (((e >> 1) & 1) << p[1]);
}
constexpr int edgeCorner1(int e) { return edgeCorner0(e) | (1 << (e >> 2)); }
// The edge along axis a that starts at corner c (c must have bit a clear).
constexpr int edgeOf(int a, int c) {
  auto p = perpAxes(a);
  return a * 4 + ((c >> p[0]) & 1) + (((c >> p[1]) & 1) << 1);
}
constexpr int faceAxis(int f) { return f >> 1; }
constexpr int faceSide(int f) { return f & 1; }
constexpr int faceCorner(int f, int q) {
  auto p = perpAxes(f >> 1);
  return ((f & 1) << (f >> 1)) | ((q & 1) << p[0]) | (((q >> 1) & 1) << p[1]);
}
// Bit mask of the two faces an edge lies on.
constexpr int edgeFaces(int e) {
  int a = e >> 2, c = edgeCorner0(e);
  int m = 0;
  for (int f = 0; f < 6; ++f)
    if (faceAxis(f) != a && ((c >> faceAxis(f)) & 1) == faceSide(f)) m |= 1 << f;
  return m;
}

inline constexpr int kMaxCaseTriangles = 10;  // loops hold <= 12 crossings in all, each loop >= 3

struct Case {
  uint8_t triangles = 0;
  uint8_t edge[kMaxCaseTriangles * 3] = {};  // cell edges, 3 per triangle, CCW seen from outside
};

class Table {
 public:
  // Faces of `config` whose four corners alternate in sign (the only faces whose bit matters).
  uint8_t ambiguousFaces(int config) const { return ambiguous_[size_t(config)]; }
  // faceBits must only have bits of ambiguousFaces(config) set.
  const Case& lookup(int config, int faceBits) const { return cases_[size_t(config * 64 + faceBits)]; }
  // Number of loops for which no constrained triangulation existed (a plain fan was used instead, which
  // could make a non-manifold edge). 0 with the rule in inFaceAllowed; the tests check it.
  int fallbacks() const { return fallbacks_; }

  static const Table& get() {
    static const Table t;  // thread-safe initialisation (C++11 magic statics)
    return t;
  }

 private:
  Table() : cases_(256 * 64), ambiguous_(256) {
    for (int config = 0; config < 256; ++config) {
      int amb = 0;
      for (int f = 0; f < 6; ++f) {
        int s0 = (config >> faceCorner(f, 0)) & 1, s1 = (config >> faceCorner(f, 1)) & 1;
        int s2 = (config >> faceCorner(f, 2)) & 1, s3 = (config >> faceCorner(f, 3)) & 1;
        if (s0 == s3 && s1 == s2 && s0 != s1) amb |= 1 << f;
      }
      ambiguous_[size_t(config)] = uint8_t(amb);
      // Enumerate exactly the subsets of the ambiguous faces.
      for (int bits = amb;; bits = (bits - 1) & amb) {
        build(config, bits, cases_[size_t(config * 64 + bits)]);
        if (bits == 0) break;
      }
    }
  }

  static void fail() { std::abort(); }  // an internal inconsistency of the construction; cannot happen

  void build(int config, int faceBits, Case& out) {
    auto inside = [&](int c) { return ((config >> c) & 1) != 0; };
    auto crossed = [&](int e) { return inside(edgeCorner0(e)) != inside(edgeCorner1(e)); };
    // Doubled coordinates: corners at {0,2}^3, edge midpoints have one coordinate 1.
    auto cornerPos = [](int c) { return std::array<int, 3>{2 * (c & 1), 2 * ((c >> 1) & 1), 2 * ((c >> 2) & 1)}; };
    auto midPos = [&](int e) {
      auto p = cornerPos(edgeCorner0(e));
      p[size_t(edgeAxis(e))] += 1;
      return p;
    };
    int next[12], prev[12];
    for (int e = 0; e < 12; ++e) next[e] = prev[e] = -1;

    for (int f = 0; f < 6; ++f) {
      // The face's corners in cyclic order and the edges between consecutive ones.
      const int cyc[4] = {faceCorner(f, 0), faceCorner(f, 1), faceCorner(f, 3), faceCorner(f, 2)};
      int fe[4];
      for (int q = 0; q < 4; ++q) {
        int c0 = cyc[q], c1 = cyc[(q + 1) & 3];
        int diff = c0 ^ c1, a = diff == 1 ? 0 : (diff == 2 ? 1 : 2);
        fe[q] = edgeOf(a, c0 & c1);
      }
      int seg[2][2], nseg = 0;
      int xs[4], nx = 0;
      for (int q = 0; q < 4; ++q)
        if (crossed(fe[q])) xs[nx++] = fe[q];
      if (nx == 2) {
        seg[0][0] = xs[0], seg[0][1] = xs[1], nseg = 1;
      } else if (nx == 4) {
        // Edge fe[q] joins cyc[q] and cyc[q+1]; corner cyc[q] lies between fe[q-1] and fe[q].
        bool connected = ((faceBits >> f) & 1) != 0;
        // Cut off the outside corners when the inside ones are connected, else the inside ones.
        bool cutOdd = inside(cyc[1]) != connected;  // cut corners cyc[1], cyc[3]?
        if (cutOdd) {
          seg[0][0] = fe[0], seg[0][1] = fe[1], seg[1][0] = fe[2], seg[1][1] = fe[3];
        } else {
          seg[0][0] = fe[3], seg[0][1] = fe[0], seg[1][0] = fe[1], seg[1][1] = fe[2];
        }
        nseg = 2;
      } else if (nx != 0) {
        fail();
      }
      std::array<int, 3> n{0, 0, 0};
      n[size_t(faceAxis(f))] = faceSide(f) ? 1 : -1;
      for (int s = 0; s < nseg; ++s) {
        int p = seg[s][0], q = seg[s][1];
        auto mp = midPos(p), mq = midPos(q);
        std::array<int, 3> d{mq[0] - mp[0], mq[1] - mp[1], mq[2] - mp[2]};
        std::array<int, 3> cr{n[1] * d[2] - n[2] * d[1], n[2] * d[0] - n[0] * d[2], n[0] * d[1] - n[1] * d[0]};
        int cin = inside(edgeCorner0(p)) ? edgeCorner0(p) : edgeCorner1(p);
        auto cp = cornerPos(cin);
        int side = cr[0] * (cp[0] - mp[0]) + cr[1] * (cp[1] - mp[1]) + cr[2] * (cp[2] - mp[2]);
        if (side == 0) fail();
        if (side > 0) std::swap(p, q);  // the inside corner must lie on the -(n x d) side
        if (next[p] != -1 || prev[q] != -1) fail();
        next[p] = q;
        prev[q] = p;
      }
    }

    int count = 0;
    bool used[12] = {};
    for (int e0 = 0; e0 < 12; ++e0) {
      if (!crossed(e0)) {
        if (next[e0] != -1 || prev[e0] != -1) fail();
        continue;
      }
      if (next[e0] == -1 || prev[e0] == -1) fail();
      if (used[e0]) continue;
      int loop[12], L = 0;
      for (int e = e0; !used[e]; e = next[e]) {
        used[e] = true;
        loop[L++] = e;
      }
      if (L < 3) fail();
      triangulate(loop, L, out, count, midPos);
    }
    out.triangles = uint8_t(count);
  }

  // A diagonal between two crossings on a common (necessarily ambiguous) face f lies in that face, where
  // the neighbouring cell may also draw it. At most one of the two cells may use each such pair: the
  // pair on the two face edges along the face's lower in-plane axis only by the cell for which f is a low
  // face, the pair along the higher in-plane axis only by the cell for which f is a high face, and mixed
  // pairs by neither. (Among the exclusive rules this is one for which every loop of every case has a
  // triangulation: fallbacks() == 0, which the tests check.)
  static bool inFaceAllowed(int ea, int eb, int faceMask) {
    const int f = __builtin_ctz(unsigned(faceMask));
    if (edgeAxis(ea) != edgeAxis(eb)) return false;
    const bool lowerAxis = edgeAxis(ea) == perpAxes(faceAxis(f))[0];
    return lowerAxis ? faceSide(f) == 0 : faceSide(f) == 1;
  }

  template <class MidPos>
  void triangulate(const int* loop, int L, Case& out, int& count, const MidPos& midPos) {
    constexpr double kInf = 1e30;
    constexpr double kInFacePenalty = 100.0;  // longer than any set of ordinary diagonals
    double w[12][12];
    for (int i = 0; i < L; ++i)
      for (int j = 0; j < L; ++j) {
        bool polygonEdge = (j == i + 1) || (i == j + 1) || (i == 0 && j == L - 1) || (j == 0 && i == L - 1);
        if (polygonEdge) {
          w[i][j] = 0;
        } else {
          const int common = i == j ? 0x3f : (edgeFaces(loop[i]) & edgeFaces(loop[j]));
          if (i == j || (common && !inFaceAllowed(loop[i], loop[j], common))) {
            w[i][j] = kInf;
          } else {
            auto a = midPos(loop[i]), b = midPos(loop[j]);
            double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
            w[i][j] = std::sqrt(dx * dx + dy * dy + dz * dz) + (common ? kInFacePenalty : 0.0);
          }
        }
      }
    // best[i][j]: cheapest triangulation of the sub-polygon loop[i..j] closed by the chord (i, j).
    double best[12][12] = {};
    int split[12][12] = {};
    for (int len = 1; len < L; ++len)
      for (int i = 0; i + len < L; ++i) {
        int j = i + len;
        best[i][j] = len == 1 ? 0 : kInf;
        split[i][j] = -1;
        for (int k = i + 1; k < j; ++k) {
          double c = best[i][k] + best[k][j] + w[i][k] + w[k][j];
          if (w[i][k] >= kInf || w[k][j] >= kInf || best[i][k] >= kInf || best[k][j] >= kInf) continue;
          if (c < best[i][j]) best[i][j] = c, split[i][j] = k;
        }
      }
    auto emit = [&](int a, int b, int c) {
      if (count >= kMaxCaseTriangles) fail();
      out.edge[count * 3 + 0] = uint8_t(a);
      out.edge[count * 3 + 1] = uint8_t(b);
      out.edge[count * 3 + 2] = uint8_t(c);
      ++count;
    };
    if (best[0][L - 1] >= kInf) {
      ++fallbacks_;
      for (int i = 1; i + 1 < L; ++i) emit(loop[0], loop[i], loop[i + 1]);
      return;
    }
    // Emit triangles (i, k, j) in loop order, which keeps the loop's orientation.
    int stack[24][2], sp = 0;
    stack[sp][0] = 0, stack[sp][1] = L - 1, ++sp;
    while (sp > 0) {
      --sp;
      int i = stack[sp][0], j = stack[sp][1];
      if (j - i < 2) continue;
      int k = split[i][j];
      emit(loop[i], loop[k], loop[j]);
      stack[sp][0] = i, stack[sp][1] = k, ++sp;
      stack[sp][0] = k, stack[sp][1] = j, ++sp;
    }
  }

  std::vector<Case> cases_;
  std::vector<uint8_t> ambiguous_;
  int fallbacks_ = 0;
};

}  // namespace lm::mc
