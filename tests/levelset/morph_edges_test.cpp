// Targets with inclined sharp edges converge at the default tolerance (issue 16), at N = 50.
#include "morph_edges.h"

namespace lm {
namespace {

TEST(MorphEdges, RotatedBoxesPrismsAndCylindersConvergeAtN50) { test::expectEdgesConverge(50); }

}  // namespace
}  // namespace lm
