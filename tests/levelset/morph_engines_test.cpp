// The two morph engines solve the same problem: frame by frame, their shapes must agree.
#include "engine_agreement.h"

namespace lm::test {
namespace {

TEST(MorphEngines, ArrivalAndPdeAgreeOnSphereToCubeAtN30) {
  expectEnginesAgree(Solid::sphere(0.5), Solid::cube(0.8), 30);
}

}  // namespace
}  // namespace lm::test
