// VTK XML writers (.vtp surfaces, .vti fields) with raw appended binary data.
//
// Appended layout, as VTK's own writers produce with header_type="UInt64": after the '_' marker each
// array is a little-endian UInt64 byte count followed by the raw bytes; a DataArray's `offset` is the
// position of its count relative to the byte after '_'.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cstring>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "io_detail.h"
#include "levelmorph/atomic_file.h"
#include "levelmorph/error.h"
#include "levelmorph/vtk_io.h"

namespace lm {

namespace {

// Raw arrays are written straight from memory; the files declare LittleEndian.
static_assert(std::endian::native == std::endian::little, "VTK writers assume a little-endian host");

std::string num(double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);  // shortest exact form
  return std::string(buf, end);
}

void writeBytes(std::ostream& out, const void* p, size_t n) {
  out.write(static_cast<const char*>(p), std::streamsize(n));
}
void writeCount(std::ostream& out, uint64_t bytes) { writeBytes(out, &bytes, sizeof bytes); }

// Writes `total` values of T produced by fill(first, count, out) a buffer's worth at a time. Chunks are a
// multiple of 3 values, so a chunk of points holds whole vertices.
template <class T, class Fill>
void chunked(std::ostream& out, size_t total, Fill&& fill) {
  constexpr size_t kChunk = size_t(3) << 14;
  std::vector<T> buf(std::min(total, kChunk));
  for (size_t first = 0; first < total; first += kChunk) {
    const size_t count = std::min(kChunk, total - first);
    fill(first, count, buf.data());
    writeBytes(out, buf.data(), count * sizeof(T));
  }
}

constexpr const char* kFileHead = "<?xml version=\"1.0\"?>\n<VTKFile type=\"";
constexpr const char* kFileAttrs = "\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
constexpr const char* kAppendedHead = "  <AppendedData encoding=\"raw\">\n   _";
constexpr const char* kAppendedTail = "\n  </AppendedData>\n</VTKFile>\n";

std::string appendedArray(const std::string& indent, const std::string& type, const std::string& name, int components,
                          uint64_t offset) {
  std::string s = indent + "<DataArray type=\"" + type + "\" Name=\"" + name + "\"";
  if (components > 1) s += " NumberOfComponents=\"" + std::to_string(components) + "\"";
  return s + " format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n";
}

// One row (fixed j, k) of samples, a block at a time rather than a table lookup per sample.
void sampleRow(const SdfGrid& g, int j, int k, float* out) {
  const int bj = j >> kBlockLog2, bk = k >> kBlockLog2, lj = j & (kBlockDim - 1), lk = k & (kBlockDim - 1);
  for (int bi = 0; bi < g.blockDims().i; ++bi, out += kBlockDim) {
    const int32_t s = g.slot({bi, bj, bk});
    if (s < 0) {
      std::fill(out, out + kBlockDim, s == SdfGrid::kInsideTile ? -g.background() : g.background());
    } else {
      for (int x = 0; x < kBlockDim; ++x) out[x] = g.leaf(s).v[localIndex(x, lj, lk)];
    }
  }
}

// Inside flags of one z-slab of samples, x fastest.
void insideSlab(const SdfGrid& g, int k, std::vector<float>& row, std::vector<uint8_t>& slab) {
  const Coord d = g.voxelDims();
  for (int j = 0; j < d.j; ++j) {
    sampleRow(g, j, k, row.data());
    for (int i = 0; i < d.i; ++i) slab[size_t(j) * size_t(d.i) + size_t(i)] = row[size_t(i)] < 0.0f;
  }
}

void writeSdf(std::ostream& out, const SdfGrid& g) {
  const Coord d = g.voxelDims();
  std::vector<float> row(size_t(d.i));
  for (int k = 0; k < d.k; ++k)
    for (int j = 0; j < d.j; ++j) {
      sampleRow(g, j, k, row.data());
      writeBytes(out, row.data(), row.size() * sizeof(float));
    }
}

// Cell occupancy from the inside flags of its 8 corners, two slabs at a time.
void writeOccupancy(std::ostream& out, const SdfGrid& g) {
  const Coord d = g.voxelDims();
  const size_t plane = size_t(d.i) * size_t(d.j);
  std::vector<float> row(size_t(d.i));
  std::vector<uint8_t> lo(plane), hi(plane), cells(size_t(d.i - 1));
  insideSlab(g, 0, row, lo);
  for (int k = 0; k + 1 < d.k; ++k) {
    insideSlab(g, k + 1, row, hi);
    for (int j = 0; j + 1 < d.j; ++j) {
      for (int i = 0; i + 1 < d.i; ++i) {
        const size_t a = size_t(j) * size_t(d.i) + size_t(i), b = a + size_t(d.i);
        const int in = lo[a] + lo[a + 1] + lo[b] + lo[b + 1] + hi[a] + hi[a + 1] + hi[b] + hi[b + 1];
        cells[size_t(i)] = uint8_t(in == 0 ? Occupancy::Vacant : in == 8 ? Occupancy::Occupied : Occupancy::Cut);
      }
      writeBytes(out, cells.data(), cells.size());
    }
    std::swap(lo, hi);
  }
}

}  // namespace

void writeVtp(const std::string& path, const TriMesh& mesh) {
  io::checkMeshForWrite(path, mesh);
  const uint64_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
  // Int32 cell arrays (ParaView reads either width): half the bytes of Int64 for any mesh under 2^31
  // indices, which marching cubes never comes near.
  if (3 * nt > uint64_t(std::numeric_limits<int32_t>::max()))
    throw Error(path, "cannot write: more than 2^31 triangle corners for a .vtp");
  const uint64_t pointBytes = nv * 3 * sizeof(float), idBytes = nt * 3 * sizeof(int32_t),
                 offBytes = nt * sizeof(int32_t);
  const uint64_t connOffset = 8 + pointBytes, offOffset = connOffset + 8 + idBytes;
  std::string xml =
      std::string(kFileHead) + "PolyData" + kFileAttrs + "  <PolyData>\n" + "    <Piece NumberOfPoints=\"" +
      std::to_string(nv) + "\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
      std::to_string(nt) + "\">\n      <Points>\n" + appendedArray("        ", "Float32", "Points", 3, 0) +
      "      </Points>\n      <Polys>\n" + appendedArray("        ", "Int32", "connectivity", 1, connOffset) +
      appendedArray("        ", "Int32", "offsets", 1, offOffset) + "      </Polys>\n    </Piece>\n  </PolyData>\n" +
      kAppendedHead;
  writeStreamAtomically(path, [&](std::ostream& out) {
    out << xml;
    // Converted arrays go out in chunks through one fixed buffer: a call per vertex or cell costs more
    // than the data, and whole-array copies would be large allocations faulted in anew for every frame.
    writeCount(out, pointBytes);
    chunked<float>(out, 3 * nv, [&](size_t first, size_t count, float* p) {
      for (size_t v = first / 3; v < (first + count) / 3; ++v) {
        const Vec3& q = mesh.vertices[v];
        *p++ = float(q.x), *p++ = float(q.y), *p++ = float(q.z);
      }
    });
    static_assert(sizeof(mesh.triangles[0]) == 3 * sizeof(int32_t));
    writeCount(out, idBytes);
    writeBytes(out, mesh.triangles.data(), idBytes);
    writeCount(out, offBytes);
    chunked<int32_t>(out, nt, [](size_t first, size_t count, int32_t* p) {
      for (size_t n = first; n < first + count; ++n) *p++ = int32_t(3 * (n + 1));  // each cell's end in connectivity
    });
    out << kAppendedTail;
  });
}

void writeVti(const std::string& path, const SdfGrid& grid) {
  if (grid.blockCount() == 0) throw Error(path, "cannot write: the grid is empty");
  const Coord d = grid.voxelDims();
  const uint64_t points = uint64_t(d.i) * uint64_t(d.j) * uint64_t(d.k);
  const uint64_t cells = uint64_t(d.i - 1) * uint64_t(d.j - 1) * uint64_t(d.k - 1);
  const uint64_t sdfBytes = points * sizeof(float);
  const std::string extent =
      "0 " + std::to_string(d.i - 1) + " 0 " + std::to_string(d.j - 1) + " 0 " + std::to_string(d.k - 1);
  const Vec3& o = grid.origin();
  const std::string h = num(grid.voxelSize());
  std::string xml = std::string(kFileHead) + "ImageData" + kFileAttrs + "  <ImageData WholeExtent=\"" + extent +
                    "\" Origin=\"" + num(o.x) + " " + num(o.y) + " " + num(o.z) + "\" Spacing=\"" + h + " " + h + " " +
                    h + "\">\n    <Piece Extent=\"" + extent + "\">\n      <PointData Scalars=\"sdf\">\n" +
                    appendedArray("        ", "Float32", "sdf", 1, 0) +
                    "      </PointData>\n      <CellData Scalars=\"occupancy\">\n" +
                    appendedArray("        ", "UInt8", "occupancy", 1, 8 + sdfBytes) +
                    "      </CellData>\n    </Piece>\n  </ImageData>\n" + kAppendedHead;
  writeStreamAtomically(path, [&](std::ostream& out) {
    out << xml;
    writeCount(out, sdfBytes);
    writeSdf(out, grid);
    writeCount(out, cells);
    writeOccupancy(out, grid);
    out << kAppendedTail;
  });
}

}  // namespace lm
