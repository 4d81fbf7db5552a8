"""The operations table against the module: every listed name exists, nothing public is unlisted."""
import inspect

import levelmorph as lm

SCOPES = {"lm": lm, "Solid": lm.Solid, "Grid": lm.Grid, "Mesh": lm.Mesh, "Objective": lm.Objective}


def test_every_operation_exists():
    missing = [f"{scope}.{name}" for name, scope, _ in lm._reference() if not hasattr(SCOPES[scope], name)]
    assert not missing, f"in the operations table but not in the Python module: {missing}"


def test_no_unlisted_public_functions():
    listed = {(scope, name) for name, scope, _ in lm._reference()}
    extra = []
    for name, obj in vars(lm).items():
        if name.startswith("_") or inspect.isclass(obj) or not callable(obj):
            continue
        if ("lm", name) not in listed:
            extra.append(name)
    for scope in ("Solid", "Grid", "Mesh", "Objective"):
        for name in dir(SCOPES[scope]):
            if not name.startswith("_") and ("lm", name) not in listed and (scope, name) not in listed:
                extra.append(f"{scope}.{name}")
    assert not extra, f"public but not in the operations table (src/lua/api.cpp): {extra}"


def test_operations_lists_module_functions():
    assert set(lm.operations()) == {n for n, s, _ in lm._reference() if s == "lm"}


def test_record_fields():
    r = lm.morph(lm.sphere(0.5), lm.cube(0.8), frames=2, res=12)
    for f in lm._fields("frame"):
        assert hasattr(r[0], f), f
    assert set(r[0].as_dict()) == set(lm._fields("frame"))
    for f in lm._fields("morph"):
        assert hasattr(r, f), f
    info = lm.extract(lm.voxelise(lm.sphere(0.5), res=12)).info()
    assert list(info) == lm._fields("mesh_info")
    for f in lm._fields("evaluation"):
        assert hasattr(lm.Evaluation, f), f


def test_doc_holds_the_reference(source):
    doc = (source / "docs" / "SCRIPTING.md").read_text()
    assert lm._reference_markdown() in doc, "docs/SCRIPTING.md is out of date (LM_UPDATE_DOCS=1 lm_test_lua_fast)"
