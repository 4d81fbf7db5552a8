"""Every example script runs and asserts on its own results; Lua and Python give the same morph."""
import filecmp
import os
import pathlib
import runpy
import subprocess
import sys

import pytest


def examples(source, lang, ext):
    return sorted((source / "examples" / lang).glob(f"*.{ext}"))


def test_every_python_example_runs(source, tmp_path):
    scripts = examples(source, "python", "py")
    assert scripts
    for script in scripts:
        out = tmp_path / script.stem
        subprocess.run([sys.executable, str(script), str(out)], check=True, cwd=tmp_path, timeout=300)


def test_python_sphere_to_cube_result(source, tmp_path):
    mod = runpy.run_path(str(source / "examples" / "python" / "sphere_to_cube.py"))
    r = mod["main"](["x", str(tmp_path / "out"), "32", "5"])
    assert r["frames"] == 5 and r["genus"] == 0


def tree(root):
    return sorted(p.relative_to(root) for p in pathlib.Path(root).rglob("*") if p.is_file())


def test_lua_and_python_write_identical_frames(source, cli, tmp_path):
    lua_out, py_out = tmp_path / "lua", tmp_path / "py"
    subprocess.run([cli, "run", str(source / "examples/lua/sphere_to_cube.lua"), str(lua_out), "48", "9"],
                   check=True, timeout=300)
    subprocess.run([sys.executable, str(source / "examples/python/sphere_to_cube.py"), str(py_out), "48", "9"],
                   check=True, timeout=300)
    files = tree(lua_out)
    assert files == tree(py_out)
    stl = [f for f in files if f.suffix == ".stl"]
    assert len(stl) == 9 and pathlib.Path("frames.csv") in files
    # Every output but the wall-clock stage times (timing.json) is byte-identical.
    different = [str(f) for f in files
                 if f.name != "timing.json" and not filecmp.cmp(lua_out / f, py_out / f, shallow=False)]
    assert not different, f"Lua and Python wrote different bytes: {different}"

