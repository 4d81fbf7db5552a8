"""Python callables as objectives: the evaluator adapter, failures as data, calls from threads."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import levelmorph as lm


def volume_and_height(stl, work_dir):
    m = lm.read_mesh(stl)
    z = m.vertices()[:, 2]
    return {"volume": m.info()["volume"], "height": float(np.ptp(z))}


def test_objective_evaluates_a_mesh_and_a_path(tmp_path):
    obj = lm.objective(volume_and_height, ["volume", "height"], "python:geometry")
    assert obj.name() == "python:geometry" and obj.objective_names() == ["volume", "height"]
    m = lm.extract(lm.voxelise(lm.cylinder(0.3, 1), res=24))
    e = lm.evaluate(obj, m, work_dir=str(tmp_path / "w"))
    assert e.ok, e.reason
    assert abs(e.objectives["volume"] - m.info()["volume"]) < 1e-6
    assert abs(e.objectives["height"] - 1.0) < 0.05
    assert e.work_dir == str(tmp_path / "w") and (tmp_path / "w" / "shape.stl").exists()
    m.write(tmp_path / "c.stl")
    e2 = lm.evaluate(obj, tmp_path / "c.stl")
    assert e2.ok and e2.objectives["volume"] == e.objectives["volume"]


def test_failures_are_data():
    m = lm.extract(lm.voxelise(lm.sphere(0.5), res=12))

    def diverges(stl, work_dir):
        raise RuntimeError("solver diverged")

    e = lm.evaluate(lm.objective(diverges, "cd"), m)
    assert not e.ok and "solver diverged" in e.reason
    e = lm.evaluate(lm.objective(lambda s, w: {"lift": 1.0}, ["cd"]), m)
    assert not e.ok and "cd" in e.reason
    e = lm.evaluate(lm.objective(lambda s, w: [1, 2], "cd"), m)
    assert not e.ok and "dict" in e.reason


def test_evaluations_from_threads():
    obj = lm.objective(volume_and_height, ["volume", "height"])
    meshes = [lm.extract(lm.voxelise(lm.sphere(r), res=12)) for r in (0.3, 0.4, 0.5, 0.6)]
    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(lambda m: lm.evaluate(obj, m), meshes))
    assert all(r.ok for r in results)
    vols = [r.objectives["volume"] for r in results]
    assert vols == sorted(vols)


def test_optimise_with_a_python_objective_on_worker_threads(tmp_path):
    calls = []

    def volume(stl, work_dir):
        calls.append(stl)
        return {"volume": lm.read_mesh(stl).info()["volume"]}

    parents = [lm.cylinder(0.4, 1.0), lm.cone(0.5, 1.0), "box:size=0.8"]
    r = lm.optimise(parents, lm.objective(volume, "volume"), output=tmp_path / "a", frames=4, res=20,
                    max_generations=2, explore=0, workers=2)
    for f in lm._fields("optimise"):
        assert hasattr(r, f), f
    assert r.evaluations == len(calls) > 0
    assert r.best == r.best_objectives["volume"]
    assert r.best < 3.1416 * 0.25 / 3 * 1.05
    g = lm.optimise(parents, lm.geometric(["volume", "area"]), {"objectives": "volume:max,area"},
                    output=str(tmp_path / "g"), frames=4, res=20, max_generations=1, explore=0)
    assert g.pareto
    assert lm.command("echo volume=1", "volume").name() == "command:echo volume=1"


def test_film_cooling_shapes_and_objective():
    hole = lm.film_cooling_hole("triangle", exit_only=False)
    region = lm.film_cooling_region(exit_fraction=0.25)
    t = 3.5e-3 * np.sin(np.radians(35))
    assert region.distance(0, -0.2 * t, 0) < 0 < region.distance(0, -0.3 * t, 0)
    assert hole.distance(-2.867e-3 * 0.5, -0.5 * t, 0) < 0  # the axis's midpoint is inside the hole
    obj = lm.openfoam("film-cooling", mesh="tiny", plenum_pressure=13.3e5)
    assert obj.objective_names() == ["eta", "mdot"]
    try:
        lm.openfoam("film-cooling", mesh="huge")
        raise AssertionError("unknown mesh preset accepted")
    except Exception as e:
        assert "mesh" in str(e)
