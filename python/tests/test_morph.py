"""Morphing from Python: records, meshes, frame files, options."""
import json

import pytest

import levelmorph as lm


def test_morph_in_memory_with_meshes(tmp_path):
    r = lm.morph(lm.sphere(0.5), "box:size=0.8", {"frames": 4}, res=20, meshes=True)
    assert len(r) == 4 and r.converged and r.steps == 0 and r.voxel_size > 0
    assert [f.index for f in r] == [0, 1, 2, 3]
    assert r[-1].index == 3 and r[-1].genus == 0 and r[-1].watertight
    assert r[-1].mesh.triangle_count() > 0
    lm.write_frames(r, tmp_path / "f.csv")
    lm.write_frames(list(r), str(tmp_path / "f.json"))
    lines = (tmp_path / "f.csv").read_text().splitlines()
    assert lines[0] == ",".join(lm._fields("frame")) and len(lines) == 5
    rows = json.loads((tmp_path / "f.json").read_text())
    assert rows[3]["volume"] == r[3].volume  # full precision
    lm.write_frames([f.as_dict() for f in r], tmp_path / "g.csv")
    assert (tmp_path / "g.csv").read_bytes() == (tmp_path / "f.csv").read_bytes()


def test_morph_to_folder_and_options(tmp_path):
    out = tmp_path / "m"
    r = lm.morph(lm.cylinder(0.4, 1), lm.cone(0.5, 1), frames=3, res=20, output=out, engine="arrival",
                 spacing="volume", region=lm.box(2, 2, 2))
    assert len(r) == 3
    assert (out / "frames" / "frame_002.stl").exists() and (out / "morph.pvd").exists()
    t = lm.morph(lm.sphere(0.5), lm.cube(0.8), res=20, times=[0, 0.05, 0.1])
    assert [f.time for f in t] == pytest.approx([0, 0.05, 0.1])
    with pytest.raises(lm.Error, match="morph: unknown option 'frame'"):
        lm.morph(lm.sphere(0.5), lm.cube(0.8), frame=3)
    with pytest.raises(lm.Error, match="engine"):
        lm.morph(lm.sphere(0.5), lm.cube(0.8), engine="magic")
    with pytest.raises(lm.Error, match="'vdb' needs 'output'"):
        lm.morph(lm.sphere(0.5), lm.cube(0.8), vdb=True)
