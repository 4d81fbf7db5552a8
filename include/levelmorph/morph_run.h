// A morph written to a folder: what `levelmorph morph` does, and what the scripting layers call.
//
//   DIR/frames/frame_000.stl ...      every frame as binary STL, .vtp and/or .vdb (MorphOutput says which)
//   DIR/morph.pvd                     ParaView collection of the .vtp frames (written only with vtp)
//   DIR/summary.json, summary.csv     per frame: time, volume, area, genus, M, |T xor B|, distance to B
//
//   DIR/.levelmorph-morph             marker: this folder is a morph output (isMorphOutputFolder)
//
// The folder is built under DIR.partial and renamed to DIR only when complete, so an interrupted run
// never leaves a folder that looks finished. An existing DIR (and DIR.partial, DIR.old) is replaced only
// when it is empty, or carries the marker and holds none of the input files; anything else there is refused with
// lm::Error before any work (docs/CLI.md, "What levelmorph does to your files").
#pragma once
#include <string>

#include "levelmorph/morph.h"

namespace lm {

struct MorphOutput {
  std::string dir;
  bool stl = true;
  bool vtp = true;   // needed by morph.pvd
  bool vdb = false;  // re-initialised OpenVDB level set per frame
  std::string sourceName = "A", targetName = "B";  // recorded in the summary
};

// True when `path` is a folder that morphToFolder wrote (it has the marker file).
bool isMorphOutputFolder(const std::string& path);

MorphResult morphToFolder(const Solid& a, const Solid& b, const MorphOptions& opt, const MorphOutput& out,
                          const ProgressFn& progress = {});

}  // namespace lm
