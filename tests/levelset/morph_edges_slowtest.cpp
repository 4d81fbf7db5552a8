// Targets with inclined sharp edges converge at the default tolerance (issue 16), at N = 100 and 200.
#include "morph_edges.h"

namespace lm {
namespace {

TEST(MorphEdgesSlow, RotatedBoxesPrismsAndCylindersConvergeAtN100) { test::expectEdgesConverge(100); }
TEST(MorphEdgesSlow, RotatedBoxesPrismsAndCylindersConvergeAtN200) { test::expectEdgesConverge(200); }

}  // namespace
}  // namespace lm
