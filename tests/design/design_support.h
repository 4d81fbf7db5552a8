// Test objectives for the design layer: small, deterministic and independent of the flow back ends.
#pragma once
#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <string>

#include "levelmorph/design.h"
#include "levelmorph/error.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/rasterise.h"

namespace lm::test {

// Volume of the symmetric difference between the shape and a reference solid, sampled on a fixed
// lattice (voxel count * h^3). Counts calls; can be told to "crash" (throw lm::Error, which the
// optimiser treats as a configuration error and stops on) after N evaluations.
class SymDiffEvaluator : public Evaluator {
 public:
  SymDiffEvaluator(Solid reference, BBox box, int res) : box_(box) {
    LatticeOptions lo;
    lo.resolution = res;
    lattice_ = lo;
    ref_ = makeLattice(box_, lattice_);
    rasteriseSolid(reference, ref_);
  }
  std::string name() const override { return "test:symdiff"; }
  std::vector<std::string> objectiveNames() const override { return {"symdiff", "volume"}; }
  Evaluation evaluate(const std::string& stl, const std::string& workDir, uint64_t) override {
    const int n = ++calls;
    if (crashAfter > 0 && n > crashAfter) throw Error("test", "injected crash");
    {
      std::lock_guard lock(mu);
      seen.insert(stl);
    }
    Evaluation e;
    e.workDir = workDir;
    TriMesh m = readStl(stl);
    SdfGrid g = makeLattice(box_, lattice_);
    rasteriseMesh(m, g);
    const Coord d = g.voxelDims();
    int64_t diff = 0, in = 0;
    for (int k = 0; k < d.k; ++k)
      for (int j = 0; j < d.j; ++j)
        for (int i = 0; i < d.i; ++i) {
          const bool a = g.inside({i, j, k}), b = ref_.inside({i, j, k});
          diff += a != b;
          in += a;
        }
    const double h3 = std::pow(g.voxelSize(), 3);
    e.status = Evaluation::Status::Done;
    e.objectives["symdiff"] = double(diff) * h3;
    e.objectives["volume"] = double(in) * h3;
    if (failVolumeAbove > 0 && double(in) * h3 > failVolumeAbove) {
      e.status = Evaluation::Status::Failed;
      e.objectives.clear();
      e.reason = "volume too large (test)";
    }
    return e;
  }
  std::atomic<int> calls{0};
  int crashAfter = 0;
  double failVolumeAbove = 0;
  std::mutex mu;
  std::set<std::string> seen;

 private:
  BBox box_;
  LatticeOptions lattice_;
  SdfGrid ref_;
};

}  // namespace lm::test
