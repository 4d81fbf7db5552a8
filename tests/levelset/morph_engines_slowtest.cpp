// The two morph engines solve the same problem: frame by frame, their shapes must agree (finer cases).
#include "engine_agreement.h"

namespace lm::test {
namespace {

TEST(MorphEnginesSlow, ArrivalAndPdeAgreeOnSphereToCube) {
  expectEnginesAgree(Solid::sphere(0.5), Solid::cube(0.8), 50);
}

TEST(MorphEnginesSlow, ArrivalAndPdeAgreeOnRotatedCubeToCone) {
  expectEnginesAgree(Solid::cube(0.7).rotatedDeg({20, 30, 0}), Solid::cone(0.45, 0.9), 40);
}

}  // namespace
}  // namespace lm::test
