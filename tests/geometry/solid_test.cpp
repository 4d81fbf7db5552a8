// Analytic solids: exact primitive distances against independent references, transforms, CSG,
// bounds, descriptions, parameter validation and mesh leaves.
#include "levelmorph/solid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "levelmorph/error.h"
#include "test_support.h"

namespace lm {
namespace {

constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------------
// Independent reference: a dense parametric sampling of the primitive's surface.
//
// Every sample lies on the surface, so the distance to the nearest sample is >= the true distance; and
// every surface point lies within `spacing` (the largest distance between parametric neighbours, which
// bounds the covering radius of the samples) of a sample, so it is <= true distance + spacing.
struct SurfaceSamples {
  std::vector<Vec3> points;
  double spacing = 0;

  // Samples p(u, v) on an (nu + 1) x (nv + 1) grid of [0,1]^2 and records the largest neighbour gap.
  void patch(int nu, int nv, const std::function<Vec3(double, double)>& p) {
    std::vector<Vec3> row(size_t(nv + 1)), prev;
    for (int a = 0; a <= nu; ++a) {
      for (int b = 0; b <= nv; ++b) {
        row[size_t(b)] = p(double(a) / nu, double(b) / nv);
        points.push_back(row[size_t(b)]);
        if (b > 0) spacing = std::max(spacing, length(row[size_t(b)] - row[size_t(b - 1)]));
        if (a > 0) spacing = std::max(spacing, length(row[size_t(b)] - prev[size_t(b)]));
      }
      prev = row;
    }
  }
  double nearest(const Vec3& q) const {
    double best = 1e300;
    for (const auto& s : points) best = std::min(best, length2(q - s));
    return std::sqrt(best);
  }
};

Vec3 polar(double rho, double theta, double z) { return {rho * std::cos(theta), rho * std::sin(theta), z}; }

// A disk of radius r at height z (as rings).
void disk(SurfaceSamples& s, double r, double z, int n) {
  s.patch(n, 4 * n, [&](double u, double v) { return polar(r * u, 2 * kPi * v, z); });
}

struct Case {
  std::string name;
  Solid solid;
  SurfaceSamples surface;
  std::function<bool(const Vec3&)> inside;  // membership, written independently of distance()
};

std::vector<Case> cases() {
  std::vector<Case> out;
  {
    const double r = 0.5;
    Case c{"sphere", Solid::sphere(r), {}, [r](const Vec3& p) { return p.x * p.x + p.y * p.y + p.z * p.z < r * r; }};
    c.surface.patch(200, 400, [&](double u, double v) {
      double th = kPi * u, ph = 2 * kPi * v;
      return Vec3{r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th)};
    });
    out.push_back(std::move(c));
  }
  {
    const Vec3 s{0.8, 0.4, 0.2}, hs = s * 0.5;
    Case c{"box", Solid::box(s), {}, [hs](const Vec3& p) {
             return std::fabs(p.x) < hs.x && std::fabs(p.y) < hs.y && std::fabs(p.z) < hs.z;
           }};
    for (int ax = 0; ax < 3; ++ax)
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        const int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
        c.surface.patch(160, 160, [&](double u, double v) {
          Vec3 p;
          p[ax] = sgn * hs[ax];
          p[a1] = (2 * u - 1) * hs[a1];
          p[a2] = (2 * v - 1) * hs[a2];
          return p;
        });
      }
    out.push_back(std::move(c));
  }
  {
    const double r = 0.3, h = 1.0;
    Case c{"cylinder", Solid::cylinder(r, h), {}, [=](const Vec3& p) {
             return p.x * p.x + p.y * p.y < r * r && std::fabs(p.z) < h / 2;
           }};
    c.surface.patch(250, 400, [&](double u, double v) { return polar(r, 2 * kPi * v, (u - 0.5) * h); });
    disk(c.surface, r, h / 2, 100);
    disk(c.surface, r, -h / 2, 100);
    out.push_back(std::move(c));
  }
  {
    const double r = 0.5, h = 1.0;
    Case c{"cone", Solid::cone(r, h), {}, [=](const Vec3& p) {
             // At height z the cross-section is a disk of radius r * (h/2 - z) / h.
             const double rz = r * (h / 2 - p.z) / h;
             return p.z > -h / 2 && p.z < h / 2 && std::sqrt(p.x * p.x + p.y * p.y) < rz;
           }};
    disk(c.surface, r, -h / 2, 120);
    c.surface.patch(300, 500, [&](double u, double v) { return polar(r * (1 - u), 2 * kPi * v, -h / 2 + u * h); });
    out.push_back(std::move(c));
  }
  {
    const double R = 0.4, r = 0.1;
    Case c{"torus", Solid::torus(R, r), {}, [=](const Vec3& p) {
             const double rho = std::sqrt(p.x * p.x + p.y * p.y);
             return (rho - R) * (rho - R) + p.z * p.z < r * r;
           }};
    c.surface.patch(600, 160, [&](double u, double v) {
      double th = 2 * kPi * u, ph = 2 * kPi * v;
      return polar(R + r * std::cos(ph), th, r * std::sin(ph));
    });
    out.push_back(std::move(c));
  }
  {
    const double side = 0.5, h = 0.6;
    // Vertices from the circumradius, independently of the implementation's constants.
    const double rc = side / (2 * std::sin(kPi / 3));
    const Vec3 A = polar(rc, 0, 0), B = polar(rc, 2 * kPi / 3, 0), C = polar(rc, 4 * kPi / 3, 0);
    auto cross2 = [](const Vec3& o, const Vec3& a, const Vec3& p) {
      return (a.x - o.x) * (p.y - o.y) - (a.y - o.y) * (p.x - o.x);
    };
    Case c{"prism", Solid::prism(side, h), {}, [=](const Vec3& p) {
             // CCW triangle A, B, C: inside when left of all three edges.
             return cross2(A, B, p) > 0 && cross2(B, C, p) > 0 && cross2(C, A, p) > 0 && std::fabs(p.z) < h / 2;
           }};
    const Vec3 V[3] = {A, B, C};
    for (int e = 0; e < 3; ++e) {
      const Vec3 a = V[e], b = V[(e + 1) % 3];
      c.surface.patch(200, 240, [&](double u, double v) { return a + (b - a) * u + Vec3{0, 0, (v - 0.5) * h}; });
    }
    for (double z : {-h / 2, h / 2})
      c.surface.patch(200, 200, [&](double u, double v) { return A + ((B - A) + (C - B) * v) * u + Vec3{0, 0, z}; });
    out.push_back(std::move(c));
  }
  {
    const double r = 0.2, h = 0.6;
    Case c{"capsule", Solid::capsule(r, h), {}, [=](const Vec3& p) {
             const double rho2 = p.x * p.x + p.y * p.y;
             if (std::fabs(p.z) <= h / 2) return rho2 < r * r;
             const double dz = std::fabs(p.z) - h / 2;
             return rho2 + dz * dz < r * r;
           }};
    c.surface.patch(200, 400, [&](double u, double v) { return polar(r, 2 * kPi * v, (u - 0.5) * h); });
    for (int sgn = -1; sgn <= 1; sgn += 2)
      c.surface.patch(100, 400, [&](double u, double v) {
        double th = 0.5 * kPi * u, ph = 2 * kPi * v;
        return polar(r * std::sin(th), ph, sgn * (h / 2 + r * std::cos(th)));
      });
    out.push_back(std::move(c));
  }
  return out;
}

// Tolerance: |d| must lie in [ref - spacing, ref], ref = distance to the nearest surface sample (see
// SurfaceSamples); plus 1e-12 for rounding. Sign: checked against the membership test wherever the
// point is farther than `spacing` from the surface (closer, rounding in either test could decide).
TEST(SolidPrimitives, DistanceMatchesSampledSurfaceAndMembership) {
  std::mt19937_64 rng(12345);
  for (auto& c : cases()) {
    SCOPED_TRACE(c.name);
    ASSERT_LT(c.surface.spacing, 0.01) << "reference sampling too coarse";
    const BBox b = c.solid.bounds().padded(0.25);
    std::uniform_real_distribution<double> ux(b.lo.x, b.hi.x), uy(b.lo.y, b.hi.y), uz(b.lo.z, b.hi.z);
    std::vector<Vec3> pts;
    for (int n = 0; n < 300; ++n) pts.push_back({ux(rng), uy(rng), uz(rng)});
    // Points close to the surface, where the exact formulas are most delicate.
    std::normal_distribution<double> jitter(0, 0.02);
    for (int n = 0; n < 200; ++n) {
      const Vec3& s = c.surface.points[rng() % c.surface.points.size()];
      pts.push_back(s + Vec3{jitter(rng), jitter(rng), jitter(rng)});
    }
    double worstGap = 0;
    for (const auto& p : pts) {
      const double d = c.solid.distance(p);
      const double ref = c.surface.nearest(p);
      EXPECT_LE(std::fabs(d), ref + 1e-12) << p.x << "," << p.y << "," << p.z;
      EXPECT_GE(std::fabs(d), ref - c.surface.spacing - 1e-12) << p.x << "," << p.y << "," << p.z;
      worstGap = std::max(worstGap, ref - std::fabs(d));
      if (ref > c.surface.spacing) {
        EXPECT_EQ(d < 0, c.inside(p)) << p.x << "," << p.y << "," << p.z;
      }
    }
    // Informational: how close the sampled reference gets (well inside the tolerance).
    RecordProperty(c.name + "_worst_gap", std::to_string(worstGap));
    EXPECT_LE(worstGap, c.surface.spacing);
  }
}

TEST(SolidPrimitives, BoundsAreTightAndContainSurface) {
  for (auto& c : cases()) {
    SCOPED_TRACE(c.name);
    const BBox b = c.solid.bounds();
    BBox s;
    for (const auto& p : c.surface.points) s.add(p);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(b.lo[a], s.lo[a], 1e-9);
      EXPECT_NEAR(b.hi[a], s.hi[a], 1e-9);
    }
  }
}

// Exact spot values, computed by hand; tolerance 1e-12 (double rounding only).
TEST(SolidPrimitives, ExactSpotValues) {
  constexpr double e = 1e-12;
  const Solid sph = Solid::sphere(0.5);
  EXPECT_NEAR(sph.distance({0, 0, 0}), -0.5, e);
  EXPECT_NEAR(sph.distance({1, 0, 0}), 0.5, e);
  EXPECT_NEAR(sph.distance({0.3, 0.4, 0}), 0.0, e);

  const Solid box = Solid::box({0.8, 0.4, 0.2});
  EXPECT_NEAR(box.distance({0, 0, 0}), -0.1, e);
  EXPECT_NEAR(box.distance({0.5, 0, 0}), 0.1, e);                  // off the +x face
  EXPECT_NEAR(box.distance({0.35, 0, 0}), -0.05, e);               // inside, nearest the +x face
  EXPECT_NEAR(box.distance({0.5, 0.3, 0.2}), std::sqrt(0.03), e);  // off the corner
  EXPECT_NEAR(box.distance({0.4, 0.2, 0.1}), 0.0, e);              // the corner
  EXPECT_NEAR(box.distance({0.5, 0.3, 0}), std::sqrt(0.02), e);    // off an edge

  const Solid tor = Solid::torus(0.4, 0.1);
  EXPECT_NEAR(tor.distance({0.4, 0, 0}), -0.1, e);  // tube centre
  EXPECT_NEAR(tor.distance({0, -0.4, 0}), -0.1, e);
  EXPECT_NEAR(tor.distance({0.4 / std::sqrt(2.0), 0.4 / std::sqrt(2.0), 0}), -0.1, e);
  EXPECT_NEAR(tor.distance({0, 0, 0}), 0.3, e);      // the hole's centre
  EXPECT_NEAR(tor.distance({0, 0.4, 0.3}), 0.2, e);  // above the tube
  EXPECT_NEAR(tor.distance({0.5, 0, 0}), 0.0, e);

  const Solid cone = Solid::cone(0.5, 1.0);
  EXPECT_NEAR(cone.distance({0, 0, 0.5}), 0.0, e);     // apex
  EXPECT_NEAR(cone.distance({0, 0, 1.0}), 0.5, e);     // above the apex: the apex is nearest
  EXPECT_NEAR(cone.distance({0.5, 0, -0.5}), 0.0, e);  // base rim
  EXPECT_NEAR(cone.distance({0, 0.5, -0.5}), 0.0, e);
  EXPECT_NEAR(cone.distance({0, 0, -0.7}), 0.2, e);   // below the base centre
  EXPECT_NEAR(cone.distance({0, 0, -0.4}), -0.1, e);  // just inside the base
  // On the axis at mid-height: the axis is not boundary; the slant 2 rho + z = 1/2 is at 0.5 / sqrt(5).
  EXPECT_NEAR(cone.distance({0, 0, 0}), -0.5 / std::sqrt(5.0), e);
  EXPECT_NEAR(cone.distance({0.8, 0, -0.9}), std::hypot(0.3, 0.4), e);  // beyond the rim, below

  const Solid cyl = Solid::cylinder(0.3, 1.0);
  EXPECT_NEAR(cyl.distance({0, 0, 0}), -0.3, e);
  EXPECT_NEAR(cyl.distance({0, 0, 0.7}), 0.2, e);
  EXPECT_NEAR(cyl.distance({0.4, 0, 0.6}), std::sqrt(0.02), e);
  EXPECT_NEAR(cyl.distance({0, 0.25, 0.45}), -0.05, e);

  const double side = 0.5, rc = side / std::sqrt(3.0), ri = rc / 2;
  const Solid pr = Solid::prism(side, 2.0);
  EXPECT_NEAR(pr.distance({0, 0, 0}), -ri, e);
  EXPECT_NEAR(pr.distance({rc, 0, 0}), 0.0, e);                              // the +x vertex
  EXPECT_NEAR(pr.distance({rc + 0.1, 0, 0}), 0.1, e);                        // beyond the vertex
  EXPECT_NEAR(pr.distance({-ri - 0.05, 0, 0}), 0.05, e);                     // beyond the opposite edge
  EXPECT_NEAR(pr.distance({-ri - 0.05, 0, 1.1}), std::hypot(0.05, 0.1), e);  // beyond the edge and the cap
  EXPECT_NEAR(pr.distance({0, 0, 0.95}), -0.05, e);                          // inside near a cap

  const Solid cap = Solid::capsule(0.2, 0.6);
  EXPECT_NEAR(cap.distance({0, 0, 0.5}), 0.0, e);
  EXPECT_NEAR(cap.distance({0, 0, 0}), -0.2, e);
  EXPECT_NEAR(cap.distance({0.5, 0, 0.1}), 0.3, e);
  EXPECT_NEAR(cap.distance({0.3, 0, 0.7}), 0.3, e);  // beyond the top hemisphere: |(0.3, 0.4)| - 0.2
}

TEST(SolidPrimitives, RejectsBadParameters) {
  const double bad[] = {0.0, -1.0, std::nan(""), INFINITY};
  auto expectError = [](const std::function<void()>& f, const std::string& source, const std::string& key) {
    try {
      f();
      ADD_FAILURE() << "no error for " << source << " " << key;
    } catch (const Error& e) {
      EXPECT_EQ(e.source(), source);
      EXPECT_NE(e.problem().find("'" + key + "'"), std::string::npos) << e.what();
    }
  };
  for (double v : bad) {
    expectError([&] { Solid::sphere(v); }, "sphere", "r");
    expectError([&] { Solid::box({1, v, 1}); }, "box", "size");
    expectError([&] { Solid::cylinder(v, 1); }, "cylinder", "r");
    expectError([&] { Solid::cylinder(1, v); }, "cylinder", "h");
    expectError([&] { Solid::cone(v, 1); }, "cone", "r");
    expectError([&] { Solid::cone(1, v); }, "cone", "h");
    expectError([&] { Solid::torus(v, 0.1); }, "torus", "R");
    expectError([&] { Solid::torus(1, v); }, "torus", "r");
    expectError([&] { Solid::prism(v, 1); }, "prism", "side");
    expectError([&] { Solid::prism(1, v); }, "prism", "h");
    expectError([&] { Solid::capsule(v, 1); }, "capsule", "r");
    expectError([&] { Solid::capsule(1, v); }, "capsule", "h");
  }
  expectError([] { Solid::torus(0.2, 0.2); }, "torus", "r");  // minor must be < major
  expectError([] { Solid::torus(0.1, 0.2); }, "torus", "r");
  EXPECT_THROW(Solid::sphere(1).scaled(0), Error);
  EXPECT_THROW(Solid::sphere(1).scaled(-2), Error);
  EXPECT_THROW(Solid::sphere(1).translated({NAN, 0, 0}), Error);
  Similarity refl;
  refl.r[0] = -1;  // a mirror, not a rotation
  EXPECT_THROW(Solid::sphere(1).transformed(refl), Error);
  Similarity skew;
  skew.r[1] = 0.5;
  EXPECT_THROW(Solid::sphere(1).transformed(skew), Error);
}

// ---------------------------------------------------------------------------------------------------
// Transforms

Similarity randomSimilarity(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ang(-180, 180), tr(-1, 1), sc(0.3, 3);
  return Similarity::scaling(sc(rng))
      .then(Similarity::rotationDeg({ang(rng), ang(rng), ang(rng)}))
      .then(Similarity::translation({tr(rng), tr(rng), tr(rng)}));
}

TEST(SolidTransform, SimilarityAlgebra) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int n = 0; n < 100; ++n) {
    const Similarity a = randomSimilarity(rng), b = randomSimilarity(rng);
    const Vec3 p{u(rng), u(rng), u(rng)};
    EXPECT_LT(length(a.applyInverse(a.apply(p)) - p), 1e-12);
    EXPECT_LT(length(a.then(b).apply(p) - b.apply(a.apply(p))), 1e-12);
    EXPECT_NEAR(length(a.apply(p) - a.apply(Vec3{})), a.scale * length(p), 1e-12);  // uniform scale
  }
  // Extrinsic x, then y, then z: rotating +x by 90 about z gives +y; +y by 90 about x gives +z.
  EXPECT_LT(length(Similarity::rotationDeg({0, 0, 90}).apply({1, 0, 0}) - Vec3{0, 1, 0}), 1e-15);
  EXPECT_LT(length(Similarity::rotationDeg({90, 0, 0}).apply({0, 1, 0}) - Vec3{0, 0, 1}), 1e-15);
  EXPECT_LT(length(Similarity::rotationDeg({0, 90, 0}).apply({0, 0, 1}) - Vec3{1, 0, 0}), 1e-15);
  // Order: x first, then z. (0,1,0) -x90-> (0,0,1) -z90-> (0,0,1); (0,0,1) -x90-> (0,-1,0) -z90-> (1,0,0).
  const Similarity xz = Similarity::rotationDeg({90, 0, 90});
  EXPECT_LT(length(xz.apply({0, 1, 0}) - Vec3{0, 0, 1}), 1e-15);
  EXPECT_LT(length(xz.apply({0, 0, 1}) - Vec3{1, 0, 0}), 1e-15);
}

// d_T(T p) = s * d(p) exactly (up to rounding: tolerance 1e-12 relative to the scale).
TEST(SolidTransform, PreservesDistanceScaledByS) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& c : cases()) {
    SCOPED_TRACE(c.name);
    for (int n = 0; n < 20; ++n) {
      const Similarity s = randomSimilarity(rng);
      const Solid t = c.solid.transformed(s);
      EXPECT_EQ(t.kind(), SolidKind::Transform);
      for (int m = 0; m < 20; ++m) {
        const Vec3 p{u(rng), u(rng), u(rng)};
        EXPECT_NEAR(t.distance(s.apply(p)), s.scale * c.solid.distance(p), 1e-12 * s.scale);
      }
      // Bounds of a transformed solid contain the transformed surface.
      const BBox b = t.bounds().padded(1e-9);
      for (size_t k = 0; k < c.surface.points.size(); k += 97) EXPECT_TRUE(b.contains(s.apply(c.surface.points[k])));
    }
  }
}

TEST(SolidTransform, QuarterTurnOfBoxIsTheSwappedBox) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const Solid b = Solid::box({0.8, 0.4, 0.2});
  const Solid z90 = b.rotatedDeg({0, 0, 90}), x90 = b.rotatedDeg({90, 0, 0}), y90 = b.rotatedDeg({0, -90, 0});
  const Solid zs = Solid::box({0.4, 0.8, 0.2}), xs = Solid::box({0.8, 0.2, 0.4}), ys = Solid::box({0.2, 0.4, 0.8});
  for (int n = 0; n < 500; ++n) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    EXPECT_NEAR(z90.distance(p), zs.distance(p), 1e-15);
    EXPECT_NEAR(x90.distance(p), xs.distance(p), 1e-15);
    EXPECT_NEAR(y90.distance(p), ys.distance(p), 1e-15);
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(z90.bounds().lo[a], zs.bounds().lo[a], 1e-15);
    EXPECT_NEAR(z90.bounds().hi[a], zs.bounds().hi[a], 1e-15);
  }
}

TEST(SolidTransform, NestedTransformsFoldAndIdentityVanishes) {
  const Solid s = Solid::sphere(0.5);
  const Solid t = s.translated({1, 0, 0}).scaled(2).rotatedDeg({0, 0, 30});
  EXPECT_EQ(t.kind(), SolidKind::Transform);
  EXPECT_EQ(t.node().children[0].kind(), SolidKind::Sphere);  // one node, not three
  EXPECT_EQ(s.translated({0, 0, 0}).kind(), SolidKind::Sphere);
  EXPECT_EQ(s.translated({1, 2, 3}).translated({-1, -2, -3}).kind(), SolidKind::Sphere);
  // Translate then scale: the centre moves to (2, 0, 0) and the radius doubles.
  const Solid ts = s.translated({1, 0, 0}).scaled(2);
  EXPECT_NEAR(ts.distance({2, 0, 0}), -1.0, 1e-15);
  EXPECT_NEAR(ts.distance({3, 0, 0}), 0.0, 1e-15);
}

// ---------------------------------------------------------------------------------------------------
// CSG

TEST(SolidCsg, OperatorsAreMinMaxAndDifference) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  const Solid a = Solid::sphere(0.5).translated({0.2, 0, 0});
  const Solid b = Solid::box({0.6, 0.6, 0.6}).rotatedDeg({10, 20, 30});
  const Solid c = Solid::torus(0.5, 0.1);
  const Solid un = a | b | c, in = a & b & c, di = a - b;
  EXPECT_EQ(un.kind(), SolidKind::Union);
  // Built as binary nodes (O(1) each), seen as one n-ary node.
  EXPECT_EQ(un.operands().size(), 3u);
  EXPECT_EQ(in.operands().size(), 3u);
  EXPECT_EQ(un.describe(), "union(" + a.describe() + ", " + b.describe() + ", " + c.describe() + ")");
  for (int n = 0; n < 500; ++n) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    const double da = a.distance(p), db = b.distance(p), dc = c.distance(p);
    EXPECT_EQ(un.distance(p), std::min({da, db, dc}));
    EXPECT_EQ(in.distance(p), std::max({da, db, dc}));
    EXPECT_EQ(di.distance(p), std::max(da, -db));
  }
}

// The CSG value is a conservative bound: |d| <= true distance to the combined surface. For two
// overlapping spheres the union's surface is known in closed form; check against a sampling of it.
TEST(SolidCsg, UnionIsConservativeAndExactOutside) {
  const double r = 0.5;
  const Vec3 c1{-0.3, 0, 0}, c2{0.3, 0, 0};
  const Solid u = Solid::sphere(r).translated(c1) | Solid::sphere(r).translated(c2);
  SurfaceSamples surf;
  for (const Vec3& c : {c1, c2}) {
    const Vec3 other = c == c1 ? c2 : c1;
    surf.patch(200, 400, [&](double a, double b) {
      double th = kPi * a, ph = 2 * kPi * b;
      Vec3 p = c + Vec3{r * std::cos(th), r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph)};
      // Points of one sphere inside the other are not on the union's surface; push them onto the seam.
      if (length(p - other) < r) {
        const double x = 0, rs = std::sqrt(r * r - 0.09);
        const double rho = std::hypot(p.y, p.z);
        p = rho > 0 ? Vec3{x, p.y / rho * rs, p.z / rho * rs} : Vec3{x, rs, 0};
      }
      return p;
    });
  }
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(-1.2, 1.2), uy(-0.8, 0.8);
  for (int n = 0; n < 300; ++n) {
    const Vec3 p{ux(rng), uy(rng), uy(rng)};
    const double d = u.distance(p), ref = surf.nearest(p);
    EXPECT_LE(std::fabs(d), ref + 1e-12);
    if (d > 0) {
      EXPECT_GE(d, ref - 0.01);  // exact outside (tolerance: sampling spacing bound)
    }
  }
}

TEST(SolidCsg, Bounds) {
  const Solid a = Solid::box({1, 1, 1});
  const Solid b = Solid::sphere(0.5).translated({0.75, 0, 0});
  const BBox un = (a | b).bounds(), in = (a & b).bounds(), di = (a - b).bounds();
  EXPECT_EQ(un.lo, (Vec3{-0.5, -0.5, -0.5}));
  EXPECT_EQ(un.hi, (Vec3{1.25, 0.5, 0.5}));
  EXPECT_EQ(in.lo, (Vec3{0.25, -0.5, -0.5}));
  EXPECT_EQ(in.hi, (Vec3{0.5, 0.5, 0.5}));
  EXPECT_EQ(di.lo, a.bounds().lo);
  EXPECT_EQ(di.hi, a.bounds().hi);
  EXPECT_TRUE((a & Solid::sphere(0.1).translated({5, 0, 0})).bounds().empty());
  // A rotated box's bounds are the box of its rotated corners.
  const BBox r = Solid::cube(1).rotatedDeg({0, 0, 45}).bounds();
  EXPECT_NEAR(r.hi.x, std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(r.hi.z, 0.5, 1e-15);
}

// ---------------------------------------------------------------------------------------------------
// Descriptions and mesh leaves

TEST(SolidDescribe, PrimitivesRoundTripThroughTheParser) {
  EXPECT_EQ(Solid::sphere(0.5).describe(), "sphere:r=0.5");
  EXPECT_EQ(Solid::cube(0.8).describe(), "box:size=0.8");
  EXPECT_EQ(Solid::box({0.8, 0.4, 0.2}).describe(), "box:size=0.8,0.4,0.2");
  EXPECT_EQ(Solid::torus(0.4, 0.1).describe(), "torus:R=0.4,r=0.1");
  EXPECT_EQ(Solid::sphere(0.5).translated({0.1, 0, -2}).describe(), "sphere:r=0.5,at=0.1,0,-2");
  EXPECT_EQ((Solid::sphere(0.5) | Solid::cube(0.8)).describe(), "union(sphere:r=0.5, box:size=0.8)");
  EXPECT_EQ((Solid::sphere(0.5) - Solid::cube(0.8)).describe(), "difference(sphere:r=0.5, box:size=0.8)");
  const std::string spec = "box:size=0.8,0.4,0.2,at=0.1,0,0,rot=0,0,45,scale=2";
  EXPECT_EQ(parseSolidSpec(spec).describe(), spec);

  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  for (auto& c : cases()) {
    for (int n = 0; n < 10; ++n) {
      const Solid t = c.solid.transformed(randomSimilarity(rng));
      const std::string d = t.describe();
      SCOPED_TRACE(d);
      const Solid back = parseSolidSpec(d);
      EXPECT_EQ(back.describe(), d);
      // Angles are printed to 1e-9 degree: distances agree to ~1e-10 at these scales.
      for (int m = 0; m < 20; ++m) {
        const Vec3 p{2 * u(rng), 2 * u(rng), 2 * u(rng)};
        EXPECT_NEAR(back.distance(p), t.distance(p), 1e-9);
      }
    }
  }
}

TEST(SolidMesh, LeafHasNoClosedFormDistance) {
  const TriMesh m = test::boxMesh({0, 0, 0}, {1, 2, 3});
  const Solid s = Solid::mesh(m, "part.stl");
  EXPECT_EQ(s.kind(), SolidKind::Mesh);
  EXPECT_FALSE(s.analytic());
  EXPECT_EQ(s.bounds().lo, (Vec3{0, 0, 0}));
  EXPECT_EQ(s.bounds().hi, (Vec3{1, 2, 3}));
  EXPECT_EQ(s.node().mesh->triangleCount(), 12u);
  try {
    s.distance({0, 0, 0});
    ADD_FAILURE() << "expected lm::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.source(), "solid");
    EXPECT_NE(e.problem().find("mesh leaf"), std::string::npos);
    EXPECT_NE(e.problem().find("rasterise it instead"), std::string::npos);
  }
  const Solid u = Solid::sphere(0.5) | s.translated({1, 0, 0});
  EXPECT_FALSE(u.analytic());
  EXPECT_TRUE(Solid::sphere(0.5).analytic());
  EXPECT_THROW(u.distance({5, 5, 5}), Error);
  EXPECT_EQ(u.bounds().hi, (Vec3{2, 2, 3}));
  EXPECT_EQ(u.describe(), "union(sphere:r=0.5, transform(mesh(part.stl), at=1,0,0))");
  // Copies share the mesh.
  const Solid copy = s;
  EXPECT_EQ(copy.node().mesh.get(), s.node().mesh.get());
}

// The batch evaluation is the same function as the point-wise one: exactly equal values, for every
// primitive, under transforms and through each CSG operator (the morph reads f_B through both).
TEST(SolidBatch, DistancesEqualDistanceExactly) {
  const std::vector<Solid> solids = {
      Solid::sphere(0.4),
      Solid::box({0.8, 0.5, 0.3}),
      Solid::cylinder(0.3, 0.7),
      Solid::cone(0.35, 0.6),
      Solid::torus(0.3, 0.1),
      Solid::prism(0.6, 0.4),
      Solid::capsule(0.2, 0.5),
      Solid::cube(0.5).rotatedDeg({10, 20, 30}).translated({0.1, -0.05, 0.02}).scaled(1.3),
      (Solid::sphere(0.4) | Solid::cube(0.5).translated({0.3, 0, 0})) & Solid::cylinder(0.45, 0.9),
      Solid::cube(0.7) - Solid::sphere(0.4) - Solid::cylinder(0.1, 2.0),
  };
  std::vector<Vec3> p;
  for (int i = 0; i < 3000; ++i)  // a deterministic cloud around the solids, through their surfaces
    p.push_back(Vec3{0.8 * std::sin(1.7 * i), 0.8 * std::cos(0.9 * i + 0.3), 0.8 * std::sin(0.41 * i + 1.1)});
  for (const Solid& s : solids) {
    std::vector<double> batch(p.size());
    s.distances(p.data(), p.size(), batch.data());
    for (size_t i = 0; i < p.size(); ++i) ASSERT_EQ(batch[i], s.distance(p[i])) << s.describe() << " at " << i;
  }
  const Solid withMesh = Solid::sphere(0.5) | Solid::mesh(test::boxMesh({0, 0, 0}, {1, 1, 1}), "part.stl");
  double out[1];
  EXPECT_THROW(withMesh.distances(p.data(), 1, out), Error);
}

}  // namespace
}  // namespace lm
