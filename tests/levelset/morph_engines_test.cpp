// The two morph engines solve the same problem: frame by frame, their shapes must agree.
#include "engine_agreement.h"

namespace lm::test {
namespace {

TEST(MorphEngines, ArrivalAndPdeAgreeOnSphereToCubeAtN30) {
  expectEnginesAgree(Solid::sphere(0.5), Solid::cube(0.8), 30);
}

// Rotated polyhedra: every edge and corner inclined to the lattice, where the engines' errors differ most
// (first-order arrival times against WENO5), so the largest separation is compared as well as the mean.
TEST(MorphEngines, ArrivalAndPdeAgreeAtTheEdgesOfRotatedPolyhedraAtN30) {
  expectEnginesAgree(Solid::sphere(0.5), Solid::cube(0.8).rotatedDeg({30, 20, 10}), 30);
  expectEnginesAgree(Solid::sphere(0.5), Solid::prism(0.8, 0.6).rotatedDeg({17, 41, 5}), 30);
}

}  // namespace
}  // namespace lm::test
