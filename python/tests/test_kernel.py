"""Solids, grids and meshes from Python, numpy views, files, and errors."""
import math
import os

import numpy as np
import pytest

import levelmorph as lm


def test_solids_operators_and_transforms():
    s, c = lm.sphere(0.5), lm.cube(0.8)
    assert (s + c).describe() == (s | c).describe() == lm.union(s, c).describe()
    assert (s * c).describe() == (s & c).describe() == lm.intersection(s, c).describe()
    assert (s - c).describe() == lm.difference(s, c).describe()
    assert (s + c).describe().startswith("union(")
    assert s.distance(1, 0, 0) == pytest.approx(0.5)
    assert s.translate(1, 0, 0).distance(1, 0, 0) == pytest.approx(-0.5)
    assert s.scale(2).distance(1, 0, 0) == pytest.approx(0, abs=1e-12)
    assert lm.box(1, 0.2, 0.2).rotate(0, 0, 90).distance(0, 0.5, 0) == pytest.approx(0, abs=1e-9)
    lo, hi = c.translate(1, 0, 0).bounds()
    assert lo == pytest.approx((0.6, -0.4, -0.4)) and hi == pytest.approx((1.4, 0.4, 0.4))
    d = s.distance(np.array([[1.0, 0, 0], [0, 0, 0], [0, 0.5, 0]]))
    assert d == pytest.approx([0.5, -0.5, 0.0])
    assert lm.spec("cylinder:r=0.3,h=1").describe() == "cylinder:r=0.3,h=1"
    assert lm.solid("torus:R=0.4,r=0.1").describe() == lm.torus(0.4, 0.1).describe()
    for solid in (lm.cylinder(0.3, 1), lm.cone(0.5, 1), lm.prism(0.5, 1), lm.capsule(0.2, 0.6), lm.box(0.8)):
        assert solid.analytic()
    assert str(s) == "sphere:r=0.5"


def test_deep_trees_from_loops():
    # Issue 14, item 4: describe() overflowed the stack at about 20k differences, and a union built one
    # operand at a time was quadratic. Both now build in O(N) and walk chains without recursion.
    s, u = lm.cube(2), lm.sphere(0.01)
    for i in range(50000):
        h = lm.sphere(0.001).translate((i * 0.618) % 2 - 1, (i * 0.414) % 2 - 1, 0)
        s, u = s - h, u + h
    assert s.describe().count("difference(") == 50000
    assert u.describe().count("union(") == 1
    assert s.distance(0, 0, 0.9) == pytest.approx(-0.1, abs=1e-12)  # no hole reaches z = 0.9
    assert u.distance(0, 0, 0.9) > 0.8
    del s, u  # freeing a chain recursively overflowed too


def test_out_of_range_sizes_and_coordinates():
    with pytest.raises(lm.Error, match="parameter 'r' = 1e-300 is out of range"):
        lm.sphere(1e-300)
    with pytest.raises(lm.Error, match="coordinates must lie within"):
        lm.sphere(0.5).translate(1e15, 0, 0)


def test_grid_views_are_zero_copy_and_consistent():
    g = lm.voxelise(lm.sphere(0.5), res=24, band=3)
    vals = g.leaf_values()
    assert vals.shape == (g.leaf_count(), 8, 8, 8) and vals.dtype == np.float32
    assert not vals.flags.writeable and not vals.flags.owndata  # a view into the grid
    assert np.shares_memory(vals, g.leaf_values())
    blocks = g.leaf_blocks()
    assert blocks.shape == (g.leaf_count(), 3)
    dense = g.dense()
    assert dense.shape == tuple(reversed(g.dims()))
    # leaf l, local (x, y, z) is sample 8 * block + local, i.e. dense[k, j, i]
    for l in (0, g.leaf_count() // 2, g.leaf_count() - 1):
        bi, bj, bk = blocks[l]
        np.testing.assert_array_equal(vals[l], dense[8 * bk:8 * bk + 8, 8 * bj:8 * bj + 8, 8 * bi:8 * bi + 8])
    assert g.value(0, 0, 0) < 0 < g.value(0.6, 0, 0)
    h = g.voxel_size()
    assert abs(g.value(0.5, 0, 0)) < 0.5 * h
    part = g.dense((-0.1, -0.1, -0.1), (0.1, 0.1, 0.1))
    assert part.size < dense.size and (part < 0).all()
    assert g.band() == 3 and g.memory_bytes() > 0
    view = g.leaf_values()
    del g  # the view keeps the grid alive
    assert np.isfinite(view).all()


def test_mesh_views_files_and_round_trips(tmp_path):
    g = lm.voxelise(lm.sphere(0.5), res=24)
    m = lm.extract(g)
    info = m.info()
    assert info["watertight"] and info["genus"] == 0 and info["shells"] == 1
    assert info["volume"] == pytest.approx(4 / 3 * math.pi * 0.125, rel=0.05)
    V, T = m.vertices(), m.triangles()
    assert V.shape == (m.vertex_count(), 3) and V.dtype == np.float64 and not V.flags.writeable
    assert T.shape == (m.triangle_count(), 3) and T.dtype == np.int32
    copy = lm.make_mesh(V, T)
    assert copy.info() == info
    for ext in ("stl", "obj", "vtp"):
        m.write(tmp_path / f"s.{ext}")
        assert (tmp_path / f"s.{ext}").stat().st_size > 0
    assert lm.read_mesh(str(tmp_path / "s.stl")).triangle_count() == m.triangle_count()
    g.write(tmp_path / "s.vdb")
    g.write(str(tmp_path / "s.vti"))
    back = lm.read_grid(tmp_path / "s.vdb")
    assert back.leaf_count() == g.leaf_count()
    np.testing.assert_array_equal(back.leaf_values(), g.leaf_values())
    assert lm.reinitialise(g).leaf_count() > 0
    assert lm.voxelise(m, voxel=g.voxel_size()).leaf_count() > 0
    assert lm.mesh(m).analytic() is False
    assert lm.extract(g, iso=0.01).info()["volume"] > info["volume"]


def test_errors():
    with pytest.raises(TypeError):
        lm.sphere("big")
    with pytest.raises(lm.Error, match="sphere"):
        lm.sphere(-1)
    with pytest.raises(lm.Error, match="voxelise: unknown option 'resolution'"):
        lm.voxelise(lm.sphere(0.5), resolution=10)
    with pytest.raises(lm.Error, match="'res' must be a number"):
        lm.voxelise(lm.sphere(0.5), res="fine")
    with pytest.raises(lm.Error, match="no closed-form distance"):
        lm.mesh(lm.extract(lm.voxelise(lm.sphere(0.5), res=12))).distance(0, 0, 0)
    with pytest.raises(lm.Error, match="/nonexistent/part.stl"):
        lm.read_mesh("/nonexistent/part.stl")
    with pytest.raises(lm.Error, match="unknown surface format"):
        lm.extract(lm.voxelise(lm.sphere(0.5), res=12)).write("/tmp/x.xyz")
    with pytest.raises(lm.Error, match="index 7"):
        lm.make_mesh(np.zeros((3, 3)), np.array([[0, 1, 7]]))
    assert issubclass(lm.Error, RuntimeError)


def test_core_errors_name_the_keyword_as_python_writes_it():
    # The core names the lattice's field ("resolution"); the script reads the keyword it passed.
    with pytest.raises(lm.Error, match=r"^res=: .*GiB"):
        lm.voxelize(lm.sphere(0.5), res=1048576)


def test_voxelize_takes_the_lattice_anchor():
    # As the CLI's --anchor: the lattice holds the anchor as a sample, so the origin lies a whole number of
    # voxels from it (up to the rounding of origin = anchor + h k); a wrong point names the option.
    g = lm.voxelize(lm.sphere(0.5), voxel=0.1, anchor=[0.03, -0.02, 0.01])
    for o, a in zip(g.origin(), [0.03, -0.02, 0.01]):
        k = (o - a) / 0.1
        assert abs(k - round(k)) < 1e-9
    with pytest.raises(lm.Error, match="voxelize: option 'anchor' must be a point"):
        lm.voxelize(lm.sphere(0.5), voxel=0.1, anchor=[0.03, 0.01])


def test_british_spellings_are_aliases():
    # voxelize and optimize as the CLI and C++ spell them; the British spellings of earlier scripts are
    # the same operations, each naming itself in its messages.
    a, b = lm.voxelize(lm.sphere(0.5), res=16), lm.voxelise(lm.sphere(0.5), res=16)
    assert a.leaf_count() == b.leaf_count() > 0
    assert a.voxel_size() == b.voxel_size()
    with pytest.raises(lm.Error, match="voxelize: unknown option 'resolution'"):
        lm.voxelize(lm.sphere(0.5), resolution=16)
    parents, volume = [lm.sphere(0.5), lm.cube(0.8)], lm.geometric(["volume"])
    with pytest.raises(lm.Error, match="optimize: option 'output'"):
        lm.optimize(parents, volume, frames=4)
    with pytest.raises(lm.Error, match="optimise: option 'output'"):
        lm.optimise(parents, volume, frames=4)
    assert lm._fields("optimize") == lm._fields("optimise")
