// VTK XML writers: header fields, appended-data byte counts and payload, parsed back by hand (no
// dependency on a VTK installation).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "levelmorph/error.h"
#include "levelmorph/vtk_io.h"
#include "test_support.h"

namespace lm {
namespace {

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The parts of a VTK XML file with raw appended data that the tests look at.
struct VtkFile {
  std::string xml;      // everything before the '_' marker
  std::string payload;  // the bytes between '_' and the closing </AppendedData>

  explicit VtkFile(const std::string& bytes) {
    const std::string head = "<AppendedData encoding=\"raw\">";
    const size_t h = bytes.find(head);
    EXPECT_NE(h, std::string::npos);
    const size_t marker = bytes.find('_', h);
    xml = bytes.substr(0, marker);
    const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
    EXPECT_EQ(bytes.compare(bytes.size() - tail.size(), tail.size(), tail), 0) << "file ends after the payload";
    payload = bytes.substr(marker + 1, bytes.size() - tail.size() - marker - 1);
  }
  // Attribute `name` of the first <element ...> tag (plain string search: the files are ours and simple).
  std::string attr(const std::string& element, const std::string& name) const {
    const size_t open = xml.find("<" + element + " ");
    if (open == std::string::npos) return "<missing>";
    const std::string tag = xml.substr(open, xml.find('>', open) - open);
    const size_t at = tag.find(" " + name + "=\"");
    if (at == std::string::npos) return "<missing>";
    const size_t begin = at + name.size() + 3;
    return tag.substr(begin, tag.find('"', begin) - begin);
  }
  // Offset attribute of the DataArray named `name`.
  uint64_t offset(const std::string& name) const {
    const size_t at = xml.find("Name=\"" + name + "\"");
    EXPECT_NE(at, std::string::npos) << name;
    const size_t tagStart = xml.rfind('<', at);
    const std::string tag = xml.substr(tagStart, xml.find('>', at) - tagStart);
    const size_t off = tag.find(" offset=\"");
    EXPECT_NE(off, std::string::npos) << name;
    return std::stoull(tag.substr(off + 9));
  }
  uint64_t count(uint64_t offset) const {
    uint64_t n = 0;
    EXPECT_LE(offset + 8, payload.size());
    std::memcpy(&n, payload.data() + offset, 8);
    return n;
  }
  template <class T>
  T at(uint64_t offset, size_t index) const {
    T v;
    std::memcpy(&v, payload.data() + offset + 8 + index * sizeof(T), sizeof(T));
    return v;
  }
};

// Offsets must tile the payload exactly: each array's count plus 8 leads to the next array's offset,
// and the last one ends at the payload's end.
void expectContiguous(const VtkFile& f, const std::vector<std::pair<std::string, uint64_t>>& arrays) {
  uint64_t pos = 0;
  for (const auto& [name, bytes] : arrays) {
    EXPECT_EQ(f.offset(name), pos) << name;
    EXPECT_EQ(f.count(pos), bytes) << name;
    pos += 8 + bytes;
  }
  EXPECT_EQ(pos, f.payload.size());
}

TEST(Vtk, PolyDataHeaderAndPayload) {
  const std::string dir = test::tempDir("vtp");
  const TriMesh box = test::boxMesh({-1, 0.5, 2}, {1, 1.5, 2.25});
  writeVtp(dir + "/box.vtp", box);
  const VtkFile f(readBytes(dir + "/box.vtp"));
  EXPECT_EQ(f.xml.rfind("<?xml", 0), 0u);
  EXPECT_EQ(f.attr("VTKFile", "type"), "PolyData");
  EXPECT_EQ(f.attr("VTKFile", "version"), "1.0");
  EXPECT_EQ(f.attr("VTKFile", "byte_order"), "LittleEndian");
  EXPECT_EQ(f.attr("VTKFile", "header_type"), "UInt64");
  EXPECT_EQ(f.attr("Piece", "NumberOfPoints"), "8");
  EXPECT_EQ(f.attr("Piece", "NumberOfPolys"), "12");
  EXPECT_EQ(f.attr("AppendedData", "encoding"), "raw");
  expectContiguous(f, {{"Points", 8 * 3 * 4}, {"connectivity", 12 * 3 * 4}, {"offsets", 12 * 4}});
  // Exact: the box corners are representable in float32.
  for (size_t v = 0; v < 8; ++v)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(f.at<float>(f.offset("Points"), v * 3 + k), float(box.vertices[v][k]));
  for (size_t t = 0; t < 12; ++t) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(f.at<int32_t>(f.offset("connectivity"), t * 3 + c), box.triangles[t][c]);
    EXPECT_EQ(f.at<int32_t>(f.offset("offsets"), t), int32_t(3 * (t + 1)));
  }
}

TEST(Vtk, ImageDataHeaderAndPayload) {
  const std::string dir = test::tempDir("vti");
  SdfGrid g({-0.5, 0.25, 1}, 0.125, {2, 1, 1}, 2.0f);
  g.setTile({0, 0, 0}, true);
  g.setLeaves({1});
  for (int n = 0; n < kBlockVoxels; ++n) g.leaf(0).v[n] = (n % 7 - 3) * 0.05f;
  writeVti(dir + "/g.vti", g);
  const VtkFile f(readBytes(dir + "/g.vti"));
  EXPECT_EQ(f.attr("VTKFile", "type"), "ImageData");
  EXPECT_EQ(f.attr("VTKFile", "header_type"), "UInt64");
  EXPECT_EQ(f.attr("ImageData", "WholeExtent"), "0 15 0 7 0 7");
  EXPECT_EQ(f.attr("Piece", "Extent"), "0 15 0 7 0 7");
  EXPECT_EQ(f.attr("ImageData", "Origin"), "-0.5 0.25 1");
  EXPECT_EQ(f.attr("ImageData", "Spacing"), "0.125 0.125 0.125");
  expectContiguous(f, {{"sdf", 16 * 8 * 8 * 4}, {"occupancy", 15 * 7 * 7}});
  // Exact: the payload is the grid's own float32 samples, x fastest; occupancy is computed from signs.
  size_t n = 0;
  for (int k = 0; k < 8; ++k)
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 16; ++i) ASSERT_EQ(f.at<float>(f.offset("sdf"), n++), g.value({i, j, k})) << i << j << k;
  n = 0;
  for (int k = 0; k < 7; ++k)
    for (int j = 0; j < 7; ++j)
      for (int i = 0; i < 15; ++i)
        ASSERT_EQ(f.at<uint8_t>(f.offset("occupancy"), n++), uint8_t(g.cellOccupancy({i, j, k}))) << i << j << k;
}

// A grid levelmorph writes, it reads back: every sample, tile and the lattice.
TEST(Vtk, ImageDataReadsBackWhatWasWritten) {
  const std::string dir = test::tempDir("vti_read");
  auto ball = [](const Vec3& p) { return length(p - Vec3{0.1, 0, 0}) - 0.4; };
  const SdfGrid g = test::analyticGrid(ball, {{-0.5, -0.5, -0.5}, {0.7, 0.5, 0.5}}, 0.02, 2.5f);
  ASSERT_GT(g.insideTileCount(), 0u);
  writeVti(dir + "/g.vti", g);
  const SdfGrid r = readVti(dir + "/g.vti");
  EXPECT_EQ(r.origin(), g.origin());
  EXPECT_EQ(r.voxelSize(), g.voxelSize());
  EXPECT_EQ(r.blockDims(), g.blockDims());
  EXPECT_EQ(r.background(), g.background());
  SdfGrid compacted = g;  // leaves wholly beyond the band come back as tiles
  compacted.compact();
  EXPECT_EQ(r.leafCount(), compacted.leafCount());
  EXPECT_EQ(r.insideTileCount(), compacted.insideTileCount());
  const Coord d = g.voxelDims();
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j)
      for (int i = 0; i < d.i; ++i) ASSERT_EQ(r.value({i, j, k}), g.value({i, j, k})) << i << " " << j << " " << k;
}

// Anything but our own layout is refused by name, never misread.
TEST(Vtk, ImageDataReaderRefusesOtherFiles) {
  const std::string dir = test::tempDir("vti_bad");
  SdfGrid g({0, 0, 0}, 0.1, {1, 1, 1}, 2.0f);
  g.setLeaves({0});
  for (int n = 0; n < kBlockVoxels; ++n) g.leaf(0).v[n] = (n % 5 - 2) * 0.1f;
  writeVti(dir + "/g.vti", g);
  const std::string good = readBytes(dir + "/g.vti");
  auto expectRefused = [&](const std::string& name, const std::string& bytes, const std::string& fragment) {
    const std::string path = dir + "/" + name;
    std::ofstream(path, std::ios::binary) << bytes;
    try {
      readVti(path);
      ADD_FAILURE() << name << " was read";
    } catch (const Error& e) {
      EXPECT_EQ(e.source(), path);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  expectRefused("truncated.vti", good.substr(0, good.size() / 2), "truncated");
  expectRefused("text.vti", "hello", "not a VTK XML file");
  expectRefused("poly.vti", replaced("ImageData", "PolyData"), "levelmorph reads only the .vti files it writes");
  expectRefused("big.vti", replaced("UInt64", "UInt32"), "header_type");
  expectRefused("f64.vti", replaced("\"Float32\"", "\"Float64\""), "Float32");
  expectRefused("extent.vti", replaced("WholeExtent=\"0 7", "WholeExtent=\"0 6"), "extent");
  expectRefused("spacing.vti", replaced("Spacing=\"0.1 ", "Spacing=\"nan "), "Spacing");
  for (size_t n = 0; n + 1 < good.size(); n += 7) {  // every cut file is refused
    std::ofstream(dir + "/cut.vti", std::ios::binary) << good.substr(0, n);
    EXPECT_THROW(readVti(dir + "/cut.vti"), Error) << n;
  }
}

}  // namespace
}  // namespace lm
