// The Python module `levelmorph`: the operations of include/levelmorph/api.h under the same names as in
// Lua. Long operations release the GIL; numpy views share memory with the grid or mesh they come from
// (and keep it alive). Errors from the library raise levelmorph.Error (a RuntimeError).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>

#include "levelmorph/api.h"
#include "levelmorph/error.h"
#include "levelmorph/marching_cubes.h"
#include "levelmorph/mesh_check.h"
#include "levelmorph/mesh_io.h"
#include "levelmorph/reinitialise.h"

namespace py = pybind11;
using namespace lm;

namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles for the numpy view");
static_assert(sizeof(std::array<int32_t, 3>) == 3 * sizeof(int32_t));
static_assert(sizeof(Block) == kBlockVoxels * sizeof(float));

using MeshPtr = std::shared_ptr<TriMesh>;
using GridPtr = std::shared_ptr<SdfGrid>;

struct Frame {
  FrameRecord rec;
  MeshPtr mesh;  // when morph(..., meshes=True)
};

struct MorphFrames {
  std::vector<Frame> frames;
  MorphResult result;  // frames' records are in `frames`
};

struct Objective {
  std::shared_ptr<Evaluator> evaluator;
};

std::vector<std::string> nameList(const py::object& names) {
  if (names.is_none()) return {};
  if (py::isinstance<py::str>(names)) return {names.cast<std::string>()};
  return names.cast<std::vector<std::string>>();
}

py::tuple vec(const Vec3& v) { return py::make_tuple(v.x, v.y, v.z); }
py::tuple bounds(const BBox& b) { return py::make_tuple(vec(b.lo), vec(b.hi)); }

py::object fieldObject(double v, api::FieldType t) {
  switch (t) {
    case api::FieldType::Integer:
      return py::int_(int64_t(v));
    case api::FieldType::Boolean:
      return py::bool_(v != 0);
    default:
      return py::float_(v);
  }
}

bool isPathLike(py::handle h) {
  static py::object pathLike = py::module_::import("os").attr("PathLike");
  return py::isinstance(h, pathLike);
}

std::string pathString(py::handle h, const char* what) {
  if (py::isinstance<py::str>(h)) return h.cast<std::string>();
  if (isPathLike(h)) return py::str(py::module_::import("os").attr("fspath")(h)).cast<std::string>();
  throw py::type_error(std::string(what) + ": expected a path (str or os.PathLike), got " +
                       std::string(py::str(py::type::of(h).attr("__name__"))));
}

// A Solid, a Mesh (as a mesh solid) or a string / path (primitive spec or mesh file).
Solid toSolid(py::handle h, const char* fn) {
  if (py::isinstance<Solid>(h)) return h.cast<Solid>();
  if (py::isinstance<TriMesh>(h)) return Solid::mesh(h.cast<const TriMesh&>(), "mesh");
  if (py::isinstance<py::str>(h) || isPathLike(h)) return api::loadSolid(pathString(h, fn));
  throw py::type_error(std::string(fn) + ": expected a Solid, Mesh or spec string, got " +
                       std::string(py::str(py::type::of(h).attr("__name__"))));
}

// Options from a dict and/or keyword arguments (keywords win).
api::Options toOptions(std::string_view op, const py::object& opts, const py::kwargs& kw) {
  api::Options o;
  auto add = [&](const py::dict& d) {
    for (auto [k, v] : d) {
      const std::string key = py::str(k);
      if (py::isinstance<py::bool_>(v))
        o[key] = v.cast<bool>();
      else if (py::isinstance<py::str>(v) || isPathLike(v))
        o[key] = pathString(v, "option");
      else if (py::isinstance<Solid>(v))
        o[key] = v.cast<Solid>();
      else if (PyNumber_Check(v.ptr()) && !py::isinstance<py::sequence>(v) && !py::isinstance<py::array>(v))
        o[key] = v.cast<double>();
      else if (py::isinstance<py::sequence>(v) || py::isinstance<py::array>(v)) {
        try {
          o[key] = v.cast<std::vector<double>>();
        } catch (const py::cast_error&) {
          throw Error(std::string(op), "option '" + key + "' must be a list of numbers");
        }
      } else
        throw Error(std::string(op),
                    "option '" + key + "' cannot be a " + std::string(py::str(py::type::of(v).attr("__name__"))));
    }
  };
  if (!opts.is_none()) {
    if (!py::isinstance<py::dict>(opts)) throw py::type_error(std::string(op) + ": options must be a dict");
    add(opts.cast<py::dict>());
  }
  add(kw);
  api::checkOptions(op, o);
  return o;
}

template <class T>
py::array readonly(py::array_t<T> a) {
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::array leafValues(py::object self) {
  const SdfGrid& g = self.cast<const SdfGrid&>();
  static float empty = 0;
  const size_t n = g.leafCount();
  const float* data = n ? g.leaf(0).v : &empty;
  const py::ssize_t f = sizeof(float);
  return readonly(py::array_t<float>({py::ssize_t(n), py::ssize_t(8), py::ssize_t(8), py::ssize_t(8)},
                                     {512 * f, 64 * f, 8 * f, f}, data, self));
}

py::array leafBlocks(const SdfGrid& g) {
  py::array_t<int32_t> a({py::ssize_t(g.leafCount()), py::ssize_t(3)});
  auto m = a.mutable_unchecked<2>();
  for (size_t s = 0; s < g.leafCount(); ++s) {
    const Coord b = g.leafBlock(int32_t(s));
    m(s, 0) = b.i;
    m(s, 1) = b.j;
    m(s, 2) = b.k;
  }
  return a;
}

Vec3 toVec(const py::object& o, const char* what) {
  std::vector<double> v;
  try {
    v = o.cast<std::vector<double>>();
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(what) + ": expected three numbers");
  }
  if (v.size() != 3) throw py::type_error(std::string(what) + ": expected three numbers");
  return {v[0], v[1], v[2]};
}

py::array dense(const SdfGrid& g, const py::object& lo, const py::object& hi) {
  const Coord d = g.voxelDims();
  Coord a{0, 0, 0}, b{d.i - 1, d.j - 1, d.k - 1};
  if (lo.is_none() != hi.is_none()) throw py::type_error("dense: give both lo and hi, or neither");
  if (!lo.is_none()) {
    const Vec3 l = g.indexOf(toVec(lo, "dense lo")), h = g.indexOf(toVec(hi, "dense hi"));
    for (int ax = 0; ax < 3; ++ax) {
      a[ax] = std::max(0, int(std::floor(l[ax])));
      b[ax] = std::min(d[ax] - 1, int(std::ceil(h[ax])));
    }
    if (a.i > b.i || a.j > b.j || a.k > b.k) throw Error("dense", "the box lo..hi does not meet the grid");
  }
  const py::ssize_t nx = b.i - a.i + 1, ny = b.j - a.j + 1, nz = b.k - a.k + 1;
  requireMemory(double(nx) * ny * nz * sizeof(float), "dense", "a dense copy of the grid");
  py::array_t<float> out({nz, ny, nx});
  float* p = out.mutable_data();
  {
    py::gil_scoped_release rel;
    for (py::ssize_t k = 0; k < nz; ++k)
      for (py::ssize_t j = 0; j < ny; ++j)
        for (py::ssize_t i = 0; i < nx; ++i) *p++ = g.value({a.i + int32_t(i), a.j + int32_t(j), a.k + int32_t(k)});
  }
  return out;
}

py::array vertices(py::object self) {
  const TriMesh& m = self.cast<const TriMesh&>();
  static double empty = 0;
  const py::ssize_t d = sizeof(double);
  return readonly(py::array_t<double>({py::ssize_t(m.vertexCount()), py::ssize_t(3)}, {3 * d, d},
                                      m.vertices.empty() ? &empty : &m.vertices[0].x, self));
}

py::array triangles(py::object self) {
  const TriMesh& m = self.cast<const TriMesh&>();
  static int32_t empty = 0;
  const py::ssize_t d = sizeof(int32_t);
  return readonly(py::array_t<int32_t>({py::ssize_t(m.triangleCount()), py::ssize_t(3)}, {3 * d, d},
                                       m.triangles.empty() ? &empty : m.triangles[0].data(), self));
}

MeshPtr makeMesh(py::array_t<double, py::array::c_style | py::array::forcecast> v,
                 py::array_t<int64_t, py::array::c_style | py::array::forcecast> t) {
  if (v.ndim() != 2 || v.shape(1) != 3) throw Error("make_mesh", "vertices must have shape (V, 3)");
  if (t.ndim() != 2 || t.shape(1) != 3) throw Error("make_mesh", "triangles must have shape (T, 3)");
  auto m = std::make_shared<TriMesh>();
  auto vv = v.unchecked<2>();
  auto tt = t.unchecked<2>();
  for (py::ssize_t i = 0; i < v.shape(0); ++i) {
    const Vec3 p{vv(i, 0), vv(i, 1), vv(i, 2)};
    if (!isFinite(p)) throw Error("make_mesh", "vertex " + std::to_string(i) + " is not finite");
    m->vertices.push_back(p);
  }
  for (py::ssize_t i = 0; i < t.shape(0); ++i) {
    std::array<int32_t, 3> tri{};
    for (int c = 0; c < 3; ++c) {
      const int64_t x = tt(i, c);
      if (x < 0 || x >= v.shape(0))
        throw Error("make_mesh", "triangle " + std::to_string(i) + " has vertex index " + std::to_string(x) +
                                     " outside 0.." + std::to_string(v.shape(0) - 1));
      tri[c] = int32_t(x);
    }
    m->triangles.push_back(tri);
  }
  return m;
}

py::dict meshInfo(const TriMesh& m) {
  const MeshStats s = analyse(m);
  py::dict d;
  for (const auto& f : api::meshInfoFields())
    d[py::str(f.name.data(), f.name.size())] = fieldObject(api::meshInfoValue(s, f.name), f.type);
  return d;
}

MorphFrames morphPy(py::object a, py::object b, py::object opts, py::kwargs kw) {
  const Solid x = toSolid(a, "morph"), y = toSolid(b, "morph");
  const api::MorphRequest req = api::morphRequest(toOptions("morph", opts, kw));
  api::MorphRun run;
  {
    py::gil_scoped_release rel;
    run = api::runMorph(x, y, req);
  }
  MorphFrames out;
  for (size_t i = 0; i < run.result.frames.size(); ++i)
    out.frames.push_back({run.result.frames[i], i < run.meshes.size() ? run.meshes[i] : nullptr});
  out.result = std::move(run.result);
  return out;
}

std::vector<FrameRecord> recordsOf(py::handle frames) {
  std::vector<FrameRecord> recs;
  if (py::isinstance<MorphFrames>(frames)) {
    for (const Frame& f : frames.cast<const MorphFrames&>().frames) recs.push_back(f.rec);
    return recs;
  }
  for (py::handle h : frames) {
    if (py::isinstance<Frame>(h)) {
      recs.push_back(h.cast<const Frame&>().rec);
    } else if (py::isinstance<py::dict>(h)) {
      FrameRecord r;
      py::dict d = h.cast<py::dict>();
      for (const auto& f : api::frameFields()) {
        py::str k(f.name.data(), f.name.size());
        if (!d.contains(k)) throw Error("write_frames", "a frame has no field '" + std::string(f.name) + "'");
        api::setFrameValue(r, f.name, py::float_(d[k]).cast<double>());
      }
      recs.push_back(r);
    } else {
      throw py::type_error("write_frames: frames must be a morph result or a list of frame records / dicts");
    }
  }
  return recs;
}

Objective makeObjective(py::function fn, py::object names, std::string name) {
  std::vector<std::string> list = nameList(names);
  // The function is released with the GIL held, whichever thread drops the last reference.
  std::shared_ptr<py::object> held(new py::object(std::move(fn)), [](py::object* o) {
    if (Py_IsInitialized()) {
      py::gil_scoped_acquire g;
      delete o;
    }
  });
  auto call = [held](const std::string& stl, const std::string& dir) {
    py::gil_scoped_acquire g;
    std::map<std::string, double> values;
    try {
      py::object r = (*held)(stl, dir);
      if (!py::isinstance<py::dict>(r)) throw Error("objective", "the function must return a dict of name -> number");
      for (auto [k, v] : r.cast<py::dict>()) {
        if (!PyNumber_Check(v.ptr()))
          throw Error("objective", "value of '" + std::string(py::str(k)) + "' is not a number");
        values[py::str(k)] = v.cast<double>();
      }
    } catch (py::error_already_set& e) {
      throw Error("objective", e.what());
    }
    return values;
  };
  return {std::make_shared<api::FunctionEvaluator>(std::move(name), std::move(list), call)};
}

Evaluation evaluatePy(const Objective& o, py::object shape, py::object opts, py::kwargs kw) {
  const api::Options op = toOptions("evaluate", opts, kw);
  MeshPtr mesh;
  std::string path;
  if (py::isinstance<TriMesh>(shape))
    mesh = shape.cast<MeshPtr>();
  else
    path = pathString(shape, "evaluate");
  const api::EvaluateRequest req = api::evaluateRequest(op);
  py::gil_scoped_release rel;
  return api::evaluateShape(*o.evaluator, mesh.get(), path, req.workDir, req.seed, req.startFrom);
}

// `name`: what the script called (optimize or its alias, api.h), which the messages then name.
py::object optimizePy(const char* name, py::object parents, const Objective& o, py::object opts, py::kwargs kw) {
  std::vector<Solid> solids;
  std::vector<std::string> sources;
  for (py::handle p : parents) {
    solids.push_back(toSolid(p, name));
    if (py::isinstance<py::str>(p) || isPathLike(p))
      sources.push_back(pathString(p, name));
    else
      sources.push_back(py::isinstance<Solid>(p) ? p.cast<const Solid&>().describe() : "mesh");
  }
  const api::Options op = toOptions(name, opts, kw);
  api::OptimizeRun run;
  {
    py::gil_scoped_release rel;
    run = api::runOptimize(solids, sources, o.evaluator, op, name);
  }
  const OptimizeResult& r = run.result;
  return py::module_::import("types").attr("SimpleNamespace")(
      py::arg("best_id") = r.bestId, py::arg("best") = r.best, py::arg("best_stl") = run.bestStl,
      py::arg("best_objectives") = run.bestObjectives, py::arg("generations") = r.generations.size(),
      py::arg("evaluations") = r.evaluations, py::arg("cache_hits") = r.cacheHits, py::arg("pareto") = r.pareto,
      py::arg("stop_reason") = r.stopReason);
}

}  // namespace

PYBIND11_MODULE(levelmorph, m) {
  m.doc() =
      "levelmorph: digital geometry and level-set morphing (GT2018-76862). Same operations and names "
      "as the Lua scripting (levelmorph run); see docs/SCRIPTING.md.";
  m.attr("version") = "0.1.0";
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      error(api::scriptMessage(e, "=").c_str());  // the one place Python spells the core's fields: "res="
    }
  });

  // ---- Solid ----
  py::class_<Solid> solid(m, "Solid", "an analytic solid (primitives, transforms, CSG) or a mesh solid");
  solid
      .def(
          "translate",
          [](const Solid& s, double x, double y, double z) {
            return s.translated({x, y, z});
          },
          py::arg("x"), py::arg("y"), py::arg("z"))
      .def(
          "rotate",
          [](const Solid& s, double x, double y, double z) {
            return s.rotatedDeg({x, y, z});
          },
          py::arg("rx"), py::arg("ry"), py::arg("rz"))
      .def(
          "scale", [](const Solid& s, double f) { return s.scaled(f); }, py::arg("s"))
      .def(
          "distance",
          [](const Solid& s, double x, double y, double z) {
            return s.distance({x, y, z});
          },
          py::arg("x"), py::arg("y"), py::arg("z"))
      .def(
          "distance",
          [](const Solid& s, py::array_t<double, py::array::c_style | py::array::forcecast> p) {
            if (p.ndim() != 2 || p.shape(1) != 3) throw Error("distance", "points must have shape (N, 3)");
            py::array_t<double> out(p.shape(0));
            auto in = p.unchecked<2>();
            auto o = out.mutable_unchecked<1>();
            for (py::ssize_t i = 0; i < p.shape(0); ++i) o(i) = s.distance({in(i, 0), in(i, 1), in(i, 2)});
            return out;
          },
          py::arg("points"))
      .def("bounds", [](const Solid& s) { return bounds(s.bounds()); })
      .def("describe", &Solid::describe)
      .def("analytic", &Solid::analytic)
      .def(
          "__add__", [](const Solid& a, const Solid& b) { return a | b; }, py::is_operator())
      .def(
          "__or__", [](const Solid& a, const Solid& b) { return a | b; }, py::is_operator())
      .def(
          "__mul__", [](const Solid& a, const Solid& b) { return a & b; }, py::is_operator())
      .def(
          "__and__", [](const Solid& a, const Solid& b) { return a & b; }, py::is_operator())
      .def(
          "__sub__", [](const Solid& a, const Solid& b) { return a - b; }, py::is_operator())
      .def("__str__", &Solid::describe)
      .def("__repr__", [](const Solid& s) { return "Solid(" + s.describe() + ")"; });

  m.def("sphere", &Solid::sphere, py::arg("r"));
  m.def(
      "box",
      [](double x, py::object y, py::object z) {
        if (y.is_none() != z.is_none()) throw py::type_error("box: give x, y, z or one size");
        return y.is_none() ? Solid::box({x, x, x}) : Solid::box({x, y.cast<double>(), z.cast<double>()});
      },
      py::arg("x"), py::arg("y") = py::none(), py::arg("z") = py::none());
  m.def("cube", &Solid::cube, py::arg("side"));
  m.def("cylinder", &Solid::cylinder, py::arg("r"), py::arg("h"));
  m.def("cone", &Solid::cone, py::arg("r"), py::arg("h"));
  m.def("torus", &Solid::torus, py::arg("R"), py::arg("r"));
  m.def("prism", &Solid::prism, py::arg("side"), py::arg("h"));
  m.def("capsule", &Solid::capsule, py::arg("r"), py::arg("h"));
  m.def(
      "mesh",
      [](py::object src, py::object name) {
        if (py::isinstance<TriMesh>(src))
          return Solid::mesh(src.cast<const TriMesh&>(), name.is_none() ? "mesh" : name.cast<std::string>());
        const std::string path = pathString(src, "mesh");
        return Solid::mesh(readMesh(path), name.is_none() ? path : name.cast<std::string>());
      },
      py::arg("source"), py::arg("name") = py::none());
  m.def("spec", &parseSolidSpec, py::arg("text"));
  m.def(
      "solid", [](py::object input) { return api::loadSolid(pathString(input, "solid")); }, py::arg("input"));
  m.def(
      "union", [](const Solid& a, const Solid& b) { return a | b; }, py::arg("a"), py::arg("b"));
  m.def(
      "intersection", [](const Solid& a, const Solid& b) { return a & b; }, py::arg("a"), py::arg("b"));
  m.def(
      "difference", [](const Solid& a, const Solid& b) { return a - b; }, py::arg("a"), py::arg("b"));

  // ---- Grid ----
  py::class_<SdfGrid, GridPtr>(m, "Grid", "narrow-band signed distance grid (negative inside)")
      .def("voxel_size", &SdfGrid::voxelSize)
      .def("dims",
           [](const SdfGrid& g) {
             const Coord d = g.voxelDims();
             return py::make_tuple(d.i, d.j, d.k);
           })
      .def("origin", [](const SdfGrid& g) { return vec(g.origin()); })
      .def("bounds", [](const SdfGrid& g) { return bounds(g.worldBounds()); })
      .def("leaf_count", &SdfGrid::leafCount)
      .def("band", &SdfGrid::bandwidth)
      .def("memory_bytes", &SdfGrid::memoryBytes)
      .def(
          "value",
          [](const SdfGrid& g, double x, double y, double z) {
            return g.sample({x, y, z});
          },
          py::arg("x"), py::arg("y"), py::arg("z"))
      .def(
          "write",
          [](const SdfGrid& g, py::object path) {
            const std::string p = pathString(path, "write");
            py::gil_scoped_release rel;
            api::writeGrid(p, g);
          },
          py::arg("path"))
      .def("leaf_values", &leafValues)
      .def("leaf_blocks", &leafBlocks)
      .def("dense", &dense, py::arg("lo") = py::none(), py::arg("hi") = py::none())
      .def("__repr__", [](const SdfGrid& g) {
        const Coord d = g.voxelDims();
        return "Grid(" + std::to_string(d.i) + " x " + std::to_string(d.j) + " x " + std::to_string(d.k) + ", voxel " +
               std::to_string(g.voxelSize()) + ", " + std::to_string(g.leafCount()) + " leaves)";
      });

  // voxelize and its alias, each naming itself in its messages.
  for (const char* name : {"voxelize", "voxelise"})
    m.def(
        name,
        [name](py::object s, py::object opts, py::kwargs kw) {
          const Solid solid = toSolid(s, name);
          const LatticeOptions l = api::latticeOptions(toOptions(name, opts, kw), name);
          py::gil_scoped_release rel;
          return std::make_shared<SdfGrid>(rasterise(solid, l));
        },
        py::arg("solid"), py::arg("opts") = py::none());
  m.def(
      "read_grid",
      [](py::object path) { return std::make_shared<SdfGrid>(api::readGrid(pathString(path, "read_grid"))); },
      py::arg("path"));
  m.def(
      "reinitialise",
      [](const SdfGrid& g) {
        auto out = std::make_shared<SdfGrid>(g);
        py::gil_scoped_release rel;
        reinitialise(*out);
        return out;
      },
      py::arg("grid"));

  // ---- Mesh ----
  py::class_<TriMesh, MeshPtr>(m, "Mesh", "indexed triangle mesh (outward, counter-clockwise)")
      .def("triangle_count", &TriMesh::triangleCount)
      .def("vertex_count", &TriMesh::vertexCount)
      .def("bounds", [](const TriMesh& t) { return bounds(t.bounds()); })
      .def("info", &meshInfo)
      .def(
          "write",
          [](const TriMesh& t, py::object path) {
            const std::string p = pathString(path, "write");
            py::gil_scoped_release rel;
            api::writeSurface(p, t);
          },
          py::arg("path"))
      .def("vertices", &vertices)
      .def("triangles", &triangles)
      .def("__repr__", [](const TriMesh& t) {
        return "Mesh(" + std::to_string(t.vertexCount()) + " vertices, " + std::to_string(t.triangleCount()) +
               " triangles)";
      });
  m.def(
      "extract",
      [](const SdfGrid& g, py::object opts, py::kwargs kw) {
        const api::Options o = toOptions("extract", opts, kw);
        float iso = 0;
        if (auto it = o.find("iso"); it != o.end()) {
          const double* v = std::get_if<double>(&it->second);
          if (!v) throw Error("extract", "option 'iso' must be a number");
          if (!(std::fabs(*v) < g.background()))
            throw Error("extract", "option 'iso' must lie inside the narrow band (|iso| < " +
                                       std::to_string(g.background()) + ")");
          iso = float(*v);
        }
        py::gil_scoped_release rel;
        return std::make_shared<TriMesh>(extractSurface(g, iso));
      },
      py::arg("grid"), py::arg("opts") = py::none());
  m.def(
      "read_mesh", [](py::object path) { return std::make_shared<TriMesh>(readMesh(pathString(path, "read_mesh"))); },
      py::arg("path"));
  m.def("make_mesh", &makeMesh, py::arg("vertices"), py::arg("triangles"));

  // ---- morphing ----
  py::class_<Frame> frame(m, "FrameRecord", "one morph frame: the fields of docs/SCRIPTING.md");
  for (const auto& f : api::frameFields()) {
    const std::string name(f.name);
    const api::FieldType t = f.type;
    frame.def_property_readonly(name.c_str(),
                                [name, t](const Frame& fr) { return fieldObject(api::frameValue(fr.rec, name), t); });
  }
  frame
      .def_property_readonly("mesh",
                             [](const Frame& f) -> py::object { return f.mesh ? py::cast(f.mesh) : py::none(); })
      .def("as_dict",
           [](const Frame& fr) {
             py::dict d;
             for (const auto& f : api::frameFields())
               d[py::str(f.name.data(), f.name.size())] = fieldObject(api::frameValue(fr.rec, f.name), f.type);
             return d;
           })
      .def("__repr__", [](const Frame& f) {
        return "FrameRecord(index=" + std::to_string(f.rec.index) + ", time=" + std::to_string(f.rec.time) +
               ", volume=" + std::to_string(f.rec.volume) + ", genus=" + std::to_string(f.rec.genus) + ")";
      });
  py::class_<MorphFrames>(m, "MorphResult", "the frames of a morph (a sequence of FrameRecord) and how it ended")
      .def("__len__", [](const MorphFrames& r) { return r.frames.size(); })
      .def("__getitem__",
           [](const MorphFrames& r, py::ssize_t i) {
             const py::ssize_t n = py::ssize_t(r.frames.size());
             if (i < 0) i += n;
             if (i < 0 || i >= n) throw py::index_error("frame index out of range");
             return r.frames[size_t(i)];
           })
      .def(
          "__iter__", [](const MorphFrames& r) { return py::make_iterator(r.frames.begin(), r.frames.end()); },
          py::keep_alive<0, 1>())
      .def_property_readonly("converged", [](const MorphFrames& r) { return r.result.converged; })
      .def_property_readonly("final_time", [](const MorphFrames& r) { return r.result.finalTime; })
      .def_property_readonly("steps", [](const MorphFrames& r) { return r.result.steps; })
      .def_property_readonly("voxel_size", [](const MorphFrames& r) { return r.result.voxelSize; })
      .def_property_readonly("note", [](const MorphFrames& r) { return r.result.note; })
      .def("__repr__", [](const MorphFrames& r) {
        return "MorphResult(" + std::to_string(r.frames.size()) + " frames, " +
               (r.result.converged ? "converged" : "not converged") + ")";
      });
  m.def("morph", &morphPy, py::arg("a"), py::arg("b"), py::arg("opts") = py::none());
  m.def(
      "write_frames",
      [](py::object frames, py::object path) { api::writeFrames(pathString(path, "write_frames"), recordsOf(frames)); },
      py::arg("frames"), py::arg("path"));

  // ---- objectives ----
  py::class_<Objective>(m, "Objective", "a Python function fn(stl_path, work_dir) -> {name: value} as an evaluator")
      .def("name", [](const Objective& o) { return o.evaluator->name(); })
      .def("objective_names", [](const Objective& o) { return o.evaluator->objectiveNames(); });
  m.def("objective", &makeObjective, py::arg("fn"), py::arg("names"), py::arg("name") = "python");
  m.def(
      "geometric",
      [](py::object names, py::object opts, py::kwargs kw) {
        return Objective{api::geometricObjective(nameList(names), toOptions("geometric", opts, kw))};
      },
      py::arg("names") = py::none(), py::arg("opts") = py::none());
  m.def(
      "command",
      [](const std::string& cmd, py::object names, py::object opts, py::kwargs kw) {
        return Objective{api::commandObjective(cmd, nameList(names), toOptions("command", opts, kw))};
      },
      py::arg("command"), py::arg("names") = py::none(), py::arg("opts") = py::none());
  m.def(
      "openfoam",
      [](const std::string& flowCase, py::object opts, py::kwargs kw) {
        return Objective{api::openfoamObjective(flowCase, toOptions("openfoam", opts, kw))};
      },
      py::arg("case"), py::arg("opts") = py::none());
  m.def(
      "film_cooling_hole",
      [](const std::string& shape, py::object opts, py::kwargs kw) {
        return api::filmCoolingHoleSolid(shape, toOptions("film_cooling_hole", opts, kw));
      },
      py::arg("shape"), py::arg("opts") = py::none());
  m.def(
      "film_cooling_region",
      [](py::object opts, py::kwargs kw) {
        return api::filmCoolingRegionSolid(toOptions("film_cooling_region", opts, kw));
      },
      py::arg("opts") = py::none());
  for (const char* name : {"optimize", "optimise"})
    m.def(
        name,
        [name](py::object parents, const Objective& o, py::object opts, py::kwargs kw) {
          return optimizePy(name, parents, o, opts, kw);
        },
        py::arg("parents"), py::arg("objective"), py::arg("opts") = py::none());
  py::class_<Evaluation>(m, "Evaluation", "the result of evaluate()")
      .def_property_readonly("ok", &Evaluation::ok)
      .def_readonly("objectives", &Evaluation::objectives)
      .def_readonly("reason", &Evaluation::reason)
      .def_readonly("seconds", &Evaluation::seconds)
      .def_readonly("work_dir", &Evaluation::workDir)
      .def_readonly("started_from", &Evaluation::startedFrom)
      .def("__repr__", [](const Evaluation& e) {
        return std::string("Evaluation(") + (e.ok() ? "ok" : "failed: " + e.reason) + ")";
      });
  m.def("evaluate", &evaluatePy, py::arg("objective"), py::arg("shape"), py::arg("opts") = py::none());

  // ---- the table itself ----
  m.def("operations", [] {
    std::vector<std::string> names;
    for (const auto& op : api::operations())
      if (op.scope == api::Scope::Module) names.emplace_back(op.name);
    return names;
  });
  m.def(
      "_reference",
      [] {
        py::list l;
        for (const auto& op : api::operations())
          l.append(py::make_tuple(std::string(op.name), api::scopeName(op.scope), op.pythonOnly));
        return l;
      },
      "(name, scope, python_only) for every operation in the table");
  m.def("_fields", [](const std::string& which) {
    std::span<const api::FieldDoc> f = which == "frame"                               ? api::frameFields()
                                       : which == "morph"                             ? api::morphFields()
                                       : which == "mesh_info"                         ? api::meshInfoFields()
                                       : (which == "optimize" || which == "optimise") ? api::optimizeFields()
                                                                                      : api::evaluationFields();
    std::vector<std::string> names;
    for (const auto& x : f) names.emplace_back(x.name);
    return names;
  });
  m.def("_reference_markdown", &api::referenceMarkdown);
}
