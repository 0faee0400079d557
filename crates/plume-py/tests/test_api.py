"""The module's surface: the type stubs describe exactly what the extension exports, and
everything public has a docstring."""

import ast
import inspect
from pathlib import Path

import pytest

import plume
import plume._plume as ext
from support import REPO

PACKAGE = Path(plume.__file__).parent
STUB = PACKAGE / "_plume.pyi"
# Dunders that are part of the documented API (the rest come with every class).
API_DUNDERS = {"__enter__", "__exit__", "__len__", "__new__"}


def stub_members():
    """{top-level name: set of member names (classes) or None (functions, variables)}."""
    tree = ast.parse(STUB.read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            out[node.name] = {
                n.name if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) else n.target.id
                for n in node.body
                if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.AnnAssign))
            }
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = None
        elif isinstance(node, ast.AnnAssign):
            out[node.target.id] = None
        elif isinstance(node, ast.Assign) and node.targets[0].id == "__all__":
            out["__all__"] = None
    return out


def runtime_members(cls):
    own = set(vars(cls))
    if issubclass(cls, BaseException):
        # Set on each instance (errors.rs); `rollout` and `rows_valid` on those a rollout
        # raises (rollout.rs).
        return {"step", "time", "link", "quantity", "copy", "rollout", "rows_valid"}
    return {name for name in own if not name.startswith("_") or name in API_DUNDERS}


def test_the_package_ships_its_stubs_and_py_typed():
    assert STUB.is_file()
    assert (PACKAGE / "py.typed").is_file()


def test_every_export_is_in_the_stubs_and_back():
    stubs = stub_members()
    exported = set(plume.__all__)
    assert exported == {name for name in vars(ext) if not name.startswith("_")} | {"__version__"}
    assert exported == set(stubs) - {"__all__"}
    assert set(ext.__all__) == exported


@pytest.mark.parametrize("name", ["World", "Batch", "Recording", "DivergenceError"])
def test_class_members_match_the_stubs(name):
    cls = getattr(plume, name)
    # pyo3 gives every class a __new__; only Batch's is a constructor.
    stub = stub_members()[name] - {"__new__", "__all__"}
    assert runtime_members(cls) - {"__new__"} == stub


def test_everything_public_has_a_docstring():
    assert plume.__doc__ and plume.load.__doc__
    for name in ("World", "Batch", "Recording", "DivergenceError"):
        cls = getattr(plume, name)
        assert cls.__doc__, name
        for member in runtime_members(cls) - API_DUNDERS:
            if issubclass(cls, BaseException):
                continue
            doc = inspect.getattr_static(cls, member).__doc__
            assert doc and doc.strip(), f"{name}.{member} has no docstring"


def test_signatures_carry_the_defaults():
    assert str(inspect.signature(plume.World.step)) == "(self, /, n=1)"
    assert str(inspect.signature(plume.Batch.step)) == "(self, /, n=1)"
    assert str(inspect.signature(plume.World.from_toml)) == "(text, file='<string>')"
    assert str(inspect.signature(plume.World.mass_matrix)) == "(self, /, q=None)"


def test_version_is_the_crate_version():
    cargo = (REPO / "Cargo.toml").read_text()
    assert f'version = "{plume.__version__}"' in cargo


def test_the_readme_example_runs(tmp_path, monkeypatch):
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    code = readme.split("```python\n", 1)[1].split("```", 1)[0]
    (tmp_path / "scenes").symlink_to(REPO / "scenes")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "run.mcap").stat().st_size > 0
