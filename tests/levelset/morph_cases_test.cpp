// Morph behaviours the issue names: topology changes, region restriction, placement.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/morph.h"

namespace lm {
namespace {

std::vector<MeshStats> frames(const Solid& a, const Solid& b, MorphOptions opt, std::vector<SdfGrid>* grids = nullptr,
                              MorphResult* result = nullptr) {
  std::vector<MeshStats> out;
  MorphResult r = morph(a, b, opt, [&](const SdfGrid& g, FrameRecord&) {
    out.push_back(analyse(extractSurface(g)));
    if (grids) grids->push_back(g);
  });
  if (result) *result = r;
  return out;
}

// The ball's centre lies outside the torus, so the hole opens; every frame stays a valid closed surface.
TEST(MorphCases, BallToTorusAndBackChangesGenus) {
  MorphOptions opt;
  opt.frames = 8;
  opt.lattice.resolution = 80;
  const Solid ball = Solid::sphere(0.3), torus = Solid::torus(0.35, 0.12);
  for (int dir = 0; dir < 2; ++dir) {
    SCOPED_TRACE(dir == 0 ? "ball -> torus" : "torus -> ball");
    MorphResult r;
    const auto f = dir == 0 ? frames(ball, torus, opt, nullptr, &r) : frames(torus, ball, opt, nullptr, &r);
    ASSERT_TRUE(r.converged) << r.note;
    for (size_t n = 0; n < f.size(); ++n) {
      EXPECT_TRUE(f[n].watertight()) << "frame " << n;
      EXPECT_TRUE(f[n].oriented()) << "frame " << n;
    }
    EXPECT_EQ(f.front().genus, dir == 0 ? 0 : 1);
    EXPECT_EQ(f.back().genus, dir == 0 ? 1 : 0);
  }
}

// Only the part of A inside the region moves: outside it the frames keep A (the seed's figure 15 case).
TEST(MorphCases, RegionRestrictedMorphKeepsTheRestOfA) {
  MorphOptions opt;
  opt.frames = 4;
  opt.lattice.resolution = 60;
  opt.region = Solid::box({1.0, 2.0, 2.0}).translated({-0.5, 0, 0});  // x < 0
  std::vector<SdfGrid> g;
  MorphResult r;
  const Solid a = Solid::sphere(0.5), b = Solid::cube(0.8);
  frames(a, b, opt, &g, &r);
  const SdfGrid& last = g.back();
  const double h = last.voxelSize();
  size_t keptWrong = 0, movedWrong = 0, checked = 0;
  const Coord d = last.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) {
        const Vec3 p = last.worldOf(Coord{i, j, k});
        const bool in = last.value({i, j, k}) < 0;
        // Judge samples clear of every surface by 2 voxels (sign is unambiguous there).
        if (std::fabs(a.distance(p)) < 2 * h || std::fabs(b.distance(p)) < 2 * h || std::fabs(p.x) < 2 * h) continue;
        ++checked;
        if (p.x > 0 && in != (a.distance(p) < 0)) ++keptWrong;
        if (p.x < 0 && in != (b.distance(p) < 0)) ++movedWrong;
      }
  EXPECT_GT(checked, 10000u);
  EXPECT_EQ(keptWrong, 0u) << "outside the region the frame must stay A";
  EXPECT_EQ(movedWrong, 0u) << "inside the region the frame must become B";
}

// The seed's two region cases, with a target that is only the new part (as a designer's STL of it would
// be): the region keeps everything else of A. Checked on samples clear of every surface by 2 voxels: inside
// the region the last frame is B, outside it every frame is A.
void expectRegionMorph(const Solid& a, const Solid& b, const Solid& region, int resolution) {
  MorphOptions opt;
  opt.frames = 3;
  opt.lattice.resolution = resolution;
  opt.region = region;
  std::vector<SdfGrid> g;
  MorphResult r;
  frames(a, b, opt, &g, &r);
  EXPECT_TRUE(r.converged) << r.note;
  const double h = g.back().voxelSize();
  size_t kept = 0, keptWrong = 0, moved = 0, movedWrong = 0;
  const Coord d = g.back().voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) {
        const Vec3 p = g.back().worldOf(Coord{i, j, k});
        const double da = a.distance(p), db = b.distance(p), dr = region.distance(p);
        if (std::fabs(da) < 2 * h || std::fabs(db) < 2 * h || std::fabs(dr) < 2 * h) continue;
        if (dr > 0) {
          ++kept;
          for (const SdfGrid& f : g) keptWrong += (f.value({i, j, k}) < 0) != (da < 0);
        } else {
          ++moved;
          movedWrong += (g.back().value({i, j, k}) < 0) != (db < 0);
        }
      }
  EXPECT_GT(kept, 1000u);
  EXPECT_GT(moved, 100u);
  EXPECT_EQ(keptWrong, 0u) << "outside the region every frame must stay A";
  EXPECT_EQ(movedWrong, 0u) << "inside the region the last frame must be B";
}

// Figure 15: a film-cooling hole between a plenum and the mainstream, inclined at 35 degrees; its exit
// half (the upper half of the plate) turns from round to square of the same area, a shaped-hole exit,
// while the round metering section, the plenum and the mainstream stay.
TEST(MorphCases, CoolingHoleExitMorphsInsideThePlate) {
  const double r = 0.05, len = 0.5, tilt = 55;  // axis 35 degrees off the plate
  const Solid mainstream = Solid::box({0.9, 0.3, 0.2}).translated({0.15, 0, 0.25});
  const Solid plenum = Solid::box({0.6, 0.3, 0.2}).translated({-0.1, 0, -0.15});
  const Solid round = Solid::cylinder(r, len).rotatedDeg({0, tilt, 0}).translated({0, 0, 0.05});
  const double side = r * std::sqrt(std::numbers::pi);
  const Solid square = Solid::box({side, side, len}).rotatedDeg({0, tilt, 0}).translated({0, 0, 0.05});
  const Solid exitHalf = Solid::box({0.5, 0.24, 0.1}).translated({0, 0, 0.1});  // z in [0.05, 0.15]
  // The square's four edges run at 35 degrees to the lattice: converged at the default tolerance.
  expectRegionMorph(mainstream | plenum | round, square, exitHalf, 140);
}

// Pin fins: round pins across a passage become diamonds; the walls are not in the target, and the region
// (the gap between the walls) keeps them.
TEST(MorphCases, PinFinsMorphInsideAFixedPassage) {
  const Solid walls =
      Solid::box({1.0, 0.5, 0.05}).translated({0, 0, -0.175}) | Solid::box({1.0, 0.5, 0.05}).translated({0, 0, 0.175});
  Solid round = Solid::cylinder(0.07, 0.34).translated({-0.25, 0, 0});
  Solid diamond = Solid::box({0.124, 0.124, 0.34}).rotatedDeg({0, 0, 45}).translated({-0.25, 0, 0});
  for (double x : {0.0, 0.25}) {
    round = round | Solid::cylinder(0.07, 0.34).translated({x, 0, 0});
    diamond = diamond | Solid::box({0.124, 0.124, 0.34}).rotatedDeg({0, 0, 45}).translated({x, 0, 0});
  }
  const Solid gap = Solid::box({1.0, 0.5, 0.3});
  expectRegionMorph(walls | round, diamond, gap, 120);
}

// Figure 7: the relative position changes the whole path, so the placement must be honoured.
TEST(MorphCases, TranslatedTargetGivesADifferentPath) {
  MorphOptions opt;
  opt.frames = 5;
  opt.lattice.voxel = 0.02;
  const Solid a = Solid::sphere(0.4), cone = Solid::cone(0.4, 0.8);
  const auto centred = frames(a, cone, opt);
  const auto moved = frames(a, cone.translated({0.25, 0, 0}), opt);
  // Same end volume (the same cone), different middle.
  EXPECT_NEAR(centred.back().volume, moved.back().volume, 0.01 * centred.back().volume);
  const double mid0 = centred[2].bounds.center().x, mid1 = moved[2].bounds.center().x;
  EXPECT_GT(mid1 - mid0, 0.05) << "the intermediate shape must follow the moved target";
}

}  // namespace
}  // namespace lm

namespace lm {
namespace {

// A part of B that A cannot reach through B (here a second, separate ball) is never reached by the
// front -- in either engine -- so both report it, with the same verdict, instead of claiming convergence.
TEST(MorphCases, UnreachablePartOfTheTargetIsReported) {
  MorphOptions opt;
  opt.frames = 4;
  opt.lattice.resolution = 50;
  const Solid a = Solid::sphere(0.3);
  const Solid b = Solid::sphere(0.35) | Solid::sphere(0.15).translated({0.7, 0, 0});
  for (MorphEngine engine : {MorphEngine::Arrival, MorphEngine::Pde}) {
    SCOPED_TRACE(engine == MorphEngine::Arrival ? "arrival" : "pde");
    opt.engine = engine;
    MorphResult r;
    const auto f = frames(a, b, opt, nullptr, &r);
    EXPECT_FALSE(r.converged);
    EXPECT_NE(r.note.find("cannot be reached"), std::string::npos) << r.note;
    // The note says why, as measured: the small ball is 7 voxels deep, not a feature finer than the lattice.
    EXPECT_NE(r.note.find("place the shapes"), std::string::npos) << r.note;
    EXPECT_EQ(r.note.find("finer than the lattice"), std::string::npos) << r.note;
    // The reachable part converged: the last frame is the big ball, its surface within the 0.5-voxel
    // tolerance (a sphere approaches uniformly, so its radius is between R - 0.5 h and R; 0.5% for the
    // extraction).
    EXPECT_EQ(f.back().shells, 1u);
    const double h = r.voxelSize, R = 0.35;
    EXPECT_GT(f.back().volume, 4.0 / 3 * M_PI * std::pow(R - 0.5 * h, 3) * 0.995);
    EXPECT_LT(f.back().volume, 4.0 / 3 * M_PI * std::pow(R, 3) * 1.005);
  }
}

}  // namespace
}  // namespace lm
