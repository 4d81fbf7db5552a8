// Reads back the .vti files writeVti writes (src/io/vtk.cpp has the layout), so a grid levelmorph wrote
// is a grid it can read. Other ImageData files (compressed, base64, Float64, several pieces) are refused
// with a message that says so: they are ParaView's to read.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "io_detail.h"
#include "levelmorph/error.h"
#include "levelmorph/vtk_io.h"

namespace lm {

namespace {

constexpr const char* kOnlyOurs = "; levelmorph reads only the .vti files it writes";

class VtiHeader {
 public:
  VtiHeader(std::string_view xml, const std::string& path) : xml_(xml), path_(path) {}

  // Attribute `name` of the first <element ...> tag.
  std::string attr(std::string_view element, std::string_view name) const {
    const size_t open = xml_.find("<" + std::string(element) + " ");
    if (open == std::string_view::npos) fail("no <" + std::string(element) + "> element");
    return attrIn(xml_.substr(open, xml_.find('>', open) - open), name);
  }
  // The <DataArray> tag whose Name is `name`.
  std::string_view dataArray(std::string_view name) const {
    const size_t at = xml_.find("Name=\"" + std::string(name) + "\"");
    const size_t open = at == std::string_view::npos ? at : xml_.rfind("<DataArray", at);
    if (open == std::string_view::npos) fail("no \"" + std::string(name) + "\" point data");
    return xml_.substr(open, xml_.find('>', at) - open);
  }
  std::string attrIn(std::string_view tag, std::string_view name) const {
    const size_t at = tag.find(" " + std::string(name) + "=\"");
    if (at == std::string_view::npos) fail("no " + std::string(name) + " attribute");
    const size_t begin = at + name.size() + 3, end = tag.find('"', begin);
    if (end == std::string_view::npos) fail("unterminated " + std::string(name) + " attribute");
    return std::string(tag.substr(begin, end - begin));
  }
  void expect(std::string_view element, std::string_view name, std::string_view value) const {
    const std::string v = attr(element, name);
    if (v != value) fail(std::string(name) + " is " + io::quoted(v) + ", not '" + std::string(value) + "'");
  }
  // `count` whitespace-separated numbers.
  std::vector<double> numbers(const std::string& text, size_t count, std::string_view what) const {
    std::vector<double> v;
    size_t p = 0;
    while (p < text.size()) {
      const size_t b = text.find_first_not_of(' ', p);
      if (b == std::string::npos) break;
      const size_t e = std::min(text.find(' ', b), text.size());
      double x;
      if (!io::parseDouble(std::string_view(text).substr(b, e - b), x) || !std::isfinite(x))
        fail(std::string(what) + " " + io::quoted(text) + " is not " + std::to_string(count) + " finite numbers");
      v.push_back(x);
      p = e;
    }
    if (v.size() != count)
      fail(std::string(what) + " " + io::quoted(text) + " is not " + std::to_string(count) + " numbers");
    return v;
  }
  [[noreturn]] void fail(const std::string& problem) const {
    throw Error(path_, "cannot read .vti: " + problem + kOnlyOurs);
  }

 private:
  std::string_view xml_;
  const std::string& path_;
};

}  // namespace

SdfGrid readVti(const std::string& path) {
  const std::string data = io::readWholeFile(path);
  const std::string head = "<AppendedData encoding=\"raw\">";
  const size_t appended = data.find(head);
  const size_t marker = appended == std::string::npos ? appended : data.find('_', appended + head.size());
  const VtiHeader x(std::string_view(data).substr(0, std::min(marker, data.size())), path);
  if (data.compare(0, 5, "<?xml") != 0 || data.find("<VTKFile") == std::string::npos) x.fail("not a VTK XML file");
  x.expect("VTKFile", "type", "ImageData");
  x.expect("VTKFile", "byte_order", "LittleEndian");
  x.expect("VTKFile", "header_type", "UInt64");
  if (marker == std::string::npos) x.fail("no raw appended data");
  // Only the closing tags follow the data: a file cut anywhere before them is refused, not half read.
  const size_t close = data.find_last_not_of(" \n\r\t");
  if (close == std::string::npos || close < 9 || data.compare(close - 9, 10, "</VTKFile>") != 0)
    throw Error(path, "truncated .vti: it does not end with </VTKFile>");

  const std::vector<double> extent = x.numbers(x.attr("ImageData", "WholeExtent"), 6, "WholeExtent");
  const std::vector<double> origin = x.numbers(x.attr("ImageData", "Origin"), 3, "Origin");
  const std::vector<double> spacing = x.numbers(x.attr("ImageData", "Spacing"), 3, "Spacing");
  const double h = spacing[0];
  if (!(h > 0) || spacing[1] != h || spacing[2] != h) x.fail("voxels are not cubes of positive size");
  // writeVti covers the grid's whole index domain, which is whole 8^3 blocks from index 0.
  Coord blocks;
  for (int a = 0; a < 3; ++a) {
    const double n = extent[size_t(2 * a + 1)] + 1;
    if (extent[size_t(2 * a)] != 0 || !(n >= kBlockDim && n <= double(1 << 23)) || std::fmod(n, kBlockDim) != 0)
      x.fail("extent " + io::quoted(x.attr("ImageData", "WholeExtent")) + " is not whole 8^3 blocks from 0");
    blocks[a] = int32_t(n) / kBlockDim;
  }
  const std::string_view sdf = x.dataArray("sdf");
  if (x.attrIn(sdf, "type") != "Float32" || x.attrIn(sdf, "format") != "appended")
    x.fail("\"sdf\" is not appended Float32 data");
  const std::string offsetText = x.attrIn(sdf, "offset");
  double offset;
  if (!io::parseDouble(offsetText, offset) || !(offset >= 0) || offset != std::floor(offset))
    x.fail("bad \"sdf\" offset " + io::quoted(offsetText));
  const uint64_t samples = uint64_t(blocks.i) * uint64_t(blocks.j) * uint64_t(blocks.k) * kBlockVoxels;
  const uint64_t at = uint64_t(marker) + 1 + uint64_t(offset);
  uint64_t bytes = 0;
  if (at + 8 <= data.size()) std::memcpy(&bytes, data.data() + at, 8);
  if (at + 8 > data.size() || bytes != samples * sizeof(float) || data.size() - (at + 8) < bytes)
    throw Error(path, "truncated .vti: the \"sdf\" array does not hold " + std::to_string(samples) + " samples");
  const char* values = data.data() + at + 8;
  auto value = [&](const Coord& ijk) {
    const size_t n =
        (size_t(ijk.k) * size_t(blocks.j * kBlockDim) + size_t(ijk.j)) * size_t(blocks.i * kBlockDim) + size_t(ijk.i);
    float v;
    std::memcpy(&v, values + n * sizeof(float), sizeof v);
    if (std::isnan(v)) throw Error(path, "the \"sdf\" array holds a NaN");
    return v;
  };

  // The band is not stored: writeVti writes tiles, and the samples of leaves beyond the band, as exactly
  // +/- background, so the largest magnitude is the background.
  float background = 0;
  for (uint64_t n = 0; n < samples; ++n) {
    float v;
    std::memcpy(&v, values + n * sizeof(float), sizeof v);
    if (std::fabs(v) > background) background = std::fabs(v);
  }
  const float bandwidth = float(double(background) / h);
  if (!(bandwidth >= 1.0f) || !std::isfinite(bandwidth))
    x.fail("the samples span under one voxel (largest |sdf| " + std::to_string(background) + ")");
  SdfGrid g;
  try {
    g = SdfGrid({origin[0], origin[1], origin[2]}, h, blocks, bandwidth);
  } catch (const Error& e) {
    throw Error(path, e.problem());
  }
  // Blocks all at -background are Inside tiles, all at +background stay Outside; the rest are leaves.
  const float bg = g.background();
  std::vector<int64_t> leaves;
  for (int64_t b = 0; b < int64_t(g.blockCount()); ++b) {
    const Coord c = g.blockCoord(b), o{c.i * kBlockDim, c.j * kBlockDim, c.k * kBlockDim};
    bool allIn = true, allOut = true;
    for (int l = 0; l < kBlockVoxels; ++l) {
      const float v = value({o.i + (l & 7), o.j + (l >> 3 & 7), o.k + (l >> 6)});
      allIn = allIn && v <= -bg;
      allOut = allOut && v >= bg;
    }
    if (allIn) g.setTile(c, true);
    if (!allIn && !allOut) leaves.push_back(b);
  }
  g.setLeaves(leaves);
  for (int32_t s = 0; s < int32_t(leaves.size()); ++s) {
    const Coord c = g.leafBlock(s), o{c.i * kBlockDim, c.j * kBlockDim, c.k * kBlockDim};
    for (int z = 0; z < kBlockDim; ++z)
      for (int y = 0; y < kBlockDim; ++y)
        for (int xx = 0; xx < kBlockDim; ++xx)
          g.leaf(s).v[localIndex(xx, y, z)] = std::clamp(value({o.i + xx, o.j + y, o.k + z}), -bg, bg);
  }
  return g;
}

}  // namespace lm
