#include "levelmorph/triangle_bvh.h"

#include <gtest/gtest.h>

#include <random>

#include "../../src/levelset/triangle_distance.h"
#include "test_support.h"

namespace lm {
namespace {

TEST(TriangleBvh, DistanceEqualsBruteForceEverywhere) {
  TriMesh m = test::uvSphere(0.5, {0.1, 0, 0}, 3000);
  m.append(test::boxMesh({-0.9, -0.2, -0.3}, {-0.5, 0.4, 0.1}));
  const TriangleBvh bvh(m);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int n = 0; n < 2000; ++n) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    double brute = 1e300;
    for (const auto& t : m.triangles)
      brute = std::min(brute, detail::pointTriangleDistance2(p, m.vertices[size_t(t[0])], m.vertices[size_t(t[1])],
                                                             m.vertices[size_t(t[2])]));
    // Same arithmetic on the same triangles: equal to rounding of the final sqrt.
    ASSERT_NEAR(bvh.distance(p), std::sqrt(brute), 1e-12);
    // A valid upper bound as hint must not change the answer.
    ASSERT_NEAR(bvh.distance(p, std::sqrt(brute) + 0.01), std::sqrt(brute), 1e-12);
  }
}

}  // namespace
}  // namespace lm
