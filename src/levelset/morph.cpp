// morph(): lattice, rasterisation of A and B, the overlap check, an engine, frame times, frame records.
#include "levelmorph/morph.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "levelmorph/error.h"
#include "levelmorph/reinitialise.h"
#include "morph_arrival.h"
#include "morph_metrics.h"
#include "morph_pde.h"

namespace lm {

namespace {

double secondsSince(std::chrono::steady_clock::time_point& start) {
  const auto now = std::chrono::steady_clock::now();
  const double s = std::chrono::duration<double>(now - start).count();
  start = now;
  return s;
}

void validate(const MorphOptions& opt) {
  if (opt.frames < 2) throw Error("--frames", "need at least 2 frames (the source and the target)");
  if (!(opt.tolerance > 0)) throw Error("--tolerance", "must be a positive number of voxels");
  if (!(opt.maxTime > 0)) throw Error("--max-time", "must be positive");
  if (opt.maxSteps < 1) throw Error("--max-steps", "must be at least 1");
  if (!(opt.pde.cfl > 0 && opt.pde.cfl <= 1)) throw Error("--cfl", "must be in (0, 1]");
  if (opt.pde.reinitEvery < 1) throw Error("--reinit-every", "must be at least 1");
  for (size_t n = 0; n < opt.frameTimes.size(); ++n)
    if (!(opt.frameTimes[n] >= 0) || (n > 0 && !(opt.frameTimes[n] >= opt.frameTimes[n - 1])))
      throw Error("frame times", "must be non-negative and ascending");
}

// True if some sample lies inside both A and B.
bool overlap(const SdfGrid& a, const SdfGrid& b) {
  for (int64_t l = 0; l < int64_t(a.blockCount()); ++l) {
    const int32_t sa = a.slotLinear(l), sb = b.slotLinear(l);
    if (sa == SdfGrid::kInsideTile && sb == SdfGrid::kInsideTile) return true;
    if (sa == SdfGrid::kOutsideTile || sb == SdfGrid::kOutsideTile) continue;
    const Coord c = a.blockCoord(l);
    for (int n = 0; n < kBlockVoxels; ++n) {
      const Coord s{c.i * kBlockDim + (n & 7), c.j * kBlockDim + ((n >> 3) & 7), c.k * kBlockDim + (n >> 6)};
      if (a.value(s) < 0 && b.value(s) < 0) return true;
    }
  }
  return false;
}

[[noreturn]] void noOverlap(const Solid& a, const Solid& b) {
  const Vec3 d = a.bounds().center() - b.bounds().center();
  char msg[320];
  std::snprintf(msg, sizeof msg,
                "source and target do not overlap, and Breen-Whitaker morphing needs a common volume; place them "
                "so they intersect, e.g. --place-target %.4g,%.4g,%.4g moves the target's centre onto the source's",
                d.x, d.y, d.z);
  throw Error("morph", msg);
}

// Frame times: equal pseudo-time steps, or equal steps of the remaining symmetric-difference volume, given
// the arrival times at ranks among the samples that change by tEnd (timesAtRanks).
using TimesAtRanks = std::function<std::vector<double>(const std::function<std::vector<size_t>(size_t)>&)>;
std::vector<double> frameTimes(const MorphOptions& opt, double tEnd, const TimesAtRanks& timesAtRanks) {
  const int k = opt.frames;
  std::vector<double> t(static_cast<size_t>(k));
  for (int n = 0; n < k; ++n) t[size_t(n)] = tEnd * n / (k - 1);
  t.back() = tEnd;  // exactly: the last probe of the convergence check is this frame
  if (opt.spacing == FrameSpacing::Time || !timesAtRanks) return t;
  // remaining(t) = #{T > t}; the n-th frame removes n/(k-1) of what changes by tEnd.
  std::vector<size_t> ranks;
  const std::vector<double> at = timesAtRanks([&](size_t changed) {
    for (int n = 1; n < k - 1; ++n)
      ranks.push_back(std::min(changed, size_t(std::ceil(double(changed) * n / (k - 1)))));
    return ranks;
  });
  for (int n = 1; n < k - 1; ++n) t[size_t(n)] = ranks[size_t(n - 1)] == 0 ? 0.0 : std::min(tEnd, at[size_t(n - 1)]);
  return t;
}

// The arrival frame at time t with its measures; the frame goes to *out if given.
FrameRecord measureArrivalFrame(const SdfGrid& ga, TargetField& target, const detail::ArrivalSolution& sol, double t,
                                SdfGrid* out) {
  detail::FrameCounts counts;
  SdfGrid frame = detail::arrivalFrame(ga, target, sol, t, &counts);
  const double h = ga.voxelSize();
  FrameRecord rec;
  rec.symmetricDifference = double(counts.differ) * h * h * h;
  rec.similarity = counts.weighted * h * h * h;
  rec.maxDistanceVoxels = detail::crossingDistance(frame, target, detail::crossingBlocks(frame), sol.region);
  if (out) *out = std::move(frame);
  return rec;
}

// Gives A's leaves back as the frames pass (releaseSettledLeaves): `ga` is not used after it.
MorphResult runArrival(SdfGrid& ga, TargetField& target, const SdfGrid* region, const MorphOptions& opt,
                       const FrameSink& sink, const ProgressFn& report) {
  MorphResult res;
  auto clock = std::chrono::steady_clock::now();
  const double h = ga.voxelSize(), tol = opt.tolerance * h;
  detail::ArrivalSolution sol = detail::solveArrival(ga, target, region, tol);
  res.seconds.push_back({"solve", secondsSince(clock)});
  if (report) report("morph", 0.3);
  // Converged once the front is within the tolerance of S_B everywhere: by the end time of the solve
  // (the latest T(x) + ln(|f_B(x)| / tol)), unless some of the target is never reached.
  double tEnd = sol.endTime;
  const size_t stuck = sol.stuck;
  res.converged = stuck == 0 && tEnd <= opt.maxTime;
  if (stuck > 0) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "%zu samples (%.4g volume) of the target cannot be reached from the source through the target", stuck,
                  double(stuck) * h * h * h);
    res.note = msg;
  } else if (tEnd > opt.maxTime) {
    res.note = "stopped at the time limit before reaching the target";
  }
  // The estimate holds for the exact front; the discrete one lags by the fast-marching error, so check
  // the frame itself and go on by the same exponential law until its surface is within the tolerance.
  double previous = std::numeric_limits<double>::infinity(), previousVolume = previous;
  // The last probe is the last frame when it passes: its record is kept so that it is not measured twice
  // (the frame itself is cut again rather than held through the other frames: at fine lattices it is
  // the largest of them).
  FrameRecord lastRecord;
  double lastTime = -1;
  for (int tries = 0; tries < 8 && res.converged; ++tries) {
    const FrameRecord probe = measureArrivalFrame(ga, target, sol, tEnd, nullptr);
    lastRecord = probe;
    lastTime = tEnd;
    if (probe.maxDistanceVoxels <= opt.tolerance) break;
    // The gap shrinks by e per unit time; where neither it nor the remaining difference shrinks any
    // more, the lattice cannot resolve the target closer (sharp edges, corners): say so and stop.
    const bool stalled = probe.maxDistanceVoxels > 0.9 * previous && probe.symmetricDifference >= previousVolume;
    if (stalled || tries == 7 || tEnd > opt.maxTime) {
      res.converged = false;
      char msg[200];
      std::snprintf(msg, sizeof msg,
                    "the front stalled %.3g voxels from the target (tolerance %.3g): features of the target finer "
                    "than the lattice; use a finer --res or a larger --tolerance",
                    probe.maxDistanceVoxels, opt.tolerance);
      res.note = msg;
      break;
    }
    previous = probe.maxDistanceVoxels;
    previousVolume = probe.symmetricDifference;
    tEnd += std::log(probe.maxDistanceVoxels / opt.tolerance) + 1e-3;
  }
  tEnd = std::min(tEnd, opt.maxTime);
  res.finalTime = tEnd;
  res.seconds.push_back({"probe", secondsSince(clock)});
  TimesAtRanks timesAtRanks;
  if (sol.changing > 0)
    timesAtRanks = [&](const std::function<std::vector<size_t>(size_t)>& ranksFor) {
      return detail::arrivalTimesAtRanks(ga, sol, tEnd, ranksFor);
    };
  const std::vector<double> ts = opt.frameTimes.empty() ? frameTimes(opt, tEnd, timesAtRanks) : opt.frameTimes;
  double sinkSeconds = 0;
  for (size_t n = 0; n < ts.size(); ++n) {
    // (T - t) |f_B| is a first-order distance to the front, so the zero set needs no re-initialisation;
    // sinks that need a distance field away from it (OpenVDB output, new parents) re-initialise.
    SdfGrid frame;
    FrameRecord rec;
    // Frames come in order of time: the codes no later frame reads go back to the system first.
    detail::releaseSettledCodes(sol, ts, n);
    if (n > 0) detail::releaseSettledLeaves(sol, ga);  // after frame 0, which is A itself
    if (n == 0) {
      detail::measureFrame(ga, target, rec, region, &sol.blocks);  // A's differing blocks are the solved ones
    } else if (n + 1 == ts.size() && ts[n] == lastTime) {
      frame = detail::arrivalFrame(ga, target, sol, ts[n]);
      rec = lastRecord;
    } else {
      rec = measureArrivalFrame(ga, target, sol, ts[n], &frame);
    }
    rec.index = int(n);
    rec.time = ts[n];
    auto sinkStart = std::chrono::steady_clock::now();
    if (sink) sink(n == 0 ? ga : frame, rec);  // frame 0 is A itself
    sinkSeconds += secondsSince(sinkStart);
    res.frames.push_back(rec);
    if (report) report("morph", 0.3 + 0.7 * double(n + 1) / double(ts.size()));
  }
  res.seconds.push_back({"frames", secondsSince(clock) - sinkSeconds});
  res.seconds.push_back({"sink", sinkSeconds});
  return res;
}

// Runs the PDE from A, stopping exactly at each frame time.
MorphResult runPdeAt(const SdfGrid& ga, TargetField& target, const SdfGrid* region, const MorphOptions& opt,
                     const std::vector<double>& ts, const FrameSink& sink, const ProgressFn& report, MorphResult res) {
  detail::PdeMorpher run(ga, target, opt.pde, region);
  for (size_t n = 0; n < ts.size(); ++n) {
    if (ts[n] > run.time()) run.advance(ts[n], 0.0, opt.maxSteps);
    SdfGrid frame = run.phi();
    if (n > 0) reinitialise(frame);
    FrameRecord rec;
    rec.index = int(n);
    rec.time = run.time();
    detail::measureFrame(frame, target, rec, region);
    if (sink) sink(frame, rec);
    res.frames.push_back(rec);
    if (report) report("morph", 0.5 + 0.5 * double(n + 1) / double(ts.size()));
  }
  res.steps = run.steps();
  if (opt.frameTimes.size() > 0) {
    res.finalTime = run.time();
    res.converged = run.frontDistanceVoxels() <= opt.tolerance;
  }
  return res;
}

MorphResult runPde(const SdfGrid& ga, TargetField& target, const SdfGrid* region, const MorphOptions& opt,
                   const FrameSink& sink, const ProgressFn& report) {
  MorphResult res;
  if (!opt.frameTimes.empty()) return runPdeAt(ga, target, region, opt, opt.frameTimes, sink, report, res);
  // Pass 1: run to convergence, one step at a time, recording the remaining difference volume.
  detail::PdeMorpher probe(ga, target, opt.pde, region);
  std::vector<std::pair<double, double>> history;  // (time, symmetric difference)
  auto remaining = [&](const SdfGrid& phi) {
    FrameRecord r;
    detail::measureFrame(phi, target, r, region);
    return r.symmetricDifference;
  };
  history.push_back({0.0, remaining(ga)});
  while (probe.frontDistanceVoxels() > opt.tolerance && probe.steps() < opt.maxSteps && probe.time() < opt.maxTime) {
    probe.advance(opt.maxTime, opt.tolerance, probe.steps() + 1);
    if (opt.spacing == FrameSpacing::Volume) history.push_back({probe.time(), remaining(probe.phi())});
    if (report) report("morph", 0.5 * std::min(1.0, double(probe.steps()) / 400.0));
  }
  res.converged = probe.frontDistanceVoxels() <= opt.tolerance;
  if (!res.converged) res.note = "stopped at the step or time limit before reaching the target";
  res.finalTime = probe.time();
  std::vector<double> ts(static_cast<size_t>(opt.frames));
  for (int n = 0; n < opt.frames; ++n) ts[size_t(n)] = res.finalTime * n / (opt.frames - 1);
  if (opt.spacing == FrameSpacing::Volume && history.size() > 1) {
    const double v0 = history.front().second, v1 = history.back().second;
    for (int n = 1; n < opt.frames - 1; ++n) {
      const double want = v0 - (v0 - v1) * n / (opt.frames - 1);
      auto it = std::find_if(history.begin(), history.end(), [&](auto& p) { return p.second <= want; });
      if (it == history.begin() || it == history.end()) continue;
      const auto& [t0, w0] = *(it - 1);
      const auto& [t1, w1] = *it;
      ts[size_t(n)] = w0 == w1 ? t1 : t0 + (t1 - t0) * (w0 - want) / (w0 - w1);
    }
  }
  return runPdeAt(ga, target, region, opt, ts, sink, report, res);
}

}  // namespace

MorphResult morph(const Solid& a, const Solid& b, const MorphOptions& opt, const FrameSink& sink,
                  const ProgressFn& progress) {
  validate(opt);
  auto clock = std::chrono::steady_clock::now();
  BBox box = a.bounds();
  box.add(b.bounds());
  const SdfGrid lattice = makeLattice(box, opt.lattice);
  SdfGrid ga = lattice;
  rasteriseSolid(a, ga);
  TargetField target(b, lattice);
  std::optional<SdfGrid> region;
  if (opt.region) {
    region = lattice;
    rasteriseSolid(*opt.region, *region);
  }
  const double rasterised = secondsSince(clock);
  if (progress) progress("morph", 0.05);
  if (!overlap(ga, target.grid())) noOverlap(a, b);
  MorphResult res = opt.engine == MorphEngine::Arrival
                        ? runArrival(ga, target, region ? &*region : nullptr, opt, sink, progress)
                        : runPde(ga, target, region ? &*region : nullptr, opt, sink, progress);
  res.voxelSize = ga.voxelSize();
  res.seconds.insert(res.seconds.begin(), {"rasterise", rasterised});
  return res;
}

}  // namespace lm
