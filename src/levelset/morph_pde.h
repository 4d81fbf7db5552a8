// The PDE engine of the morph: narrow-band upwind Hamilton-Jacobi time stepping of
//   d phi / dt = f_B(x) |grad phi|      (the seed's eq. 4 with our sign: phi, f_B < 0 inside)
// i.e. phi_t + F |grad phi| = 0 with normal speed F = -f_B. Internal to lm_levelset; morph() drives it.
#pragma once
#include "levelmorph/morph.h"
#include "levelmorph/target_field.h"

namespace lm::detail {

class PdeMorpher {
 public:
  // phi: A rasterised on the morph lattice (narrow band). target: f_B on the same lattice.
  // region: optional mask on the same lattice; the front only moves where region < 0 (F = 0 elsewhere).
  PdeMorpher(SdfGrid phi, TargetField& target, const PdeOptions& opt, const SdfGrid* region = nullptr);

  // Steps until time t1 is reached exactly (the last step is shortened), or until the front is within
  // `tolerance` voxels of S_B (then returns early), or `maxSteps` total steps. Returns the time reached.
  double advance(double t1, double tolerance, int maxSteps);

  double time() const { return time_; }
  int steps() const { return steps_; }
  const SdfGrid& phi() const { return phi_; }
  // max |f_B| over samples adjacent to the zero level set of phi, in voxels (the convergence measure).
  double frontDistanceVoxels() const;

 private:
  SdfGrid phi_;
  TargetField& target_;
  PdeOptions opt_;
  const SdfGrid* region_;
  double time_ = 0;
  int steps_ = 0;
};

}  // namespace lm::detail
