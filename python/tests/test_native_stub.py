"""The type stub `_native.pyi` must declare every public name of the compiled module."""

from __future__ import annotations

import ast
from pathlib import Path

import lissom
from lissom import _native

STUB = Path(lissom.__file__).with_name("_native.pyi")


def stub_names() -> set[str]:
    names: set[str] = set()
    for node in ast.parse(STUB.read_text()).body:
        if isinstance(node, ast.ClassDef | ast.FunctionDef):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return names


def test_stub_lists_every_public_native_name() -> None:
    public = {n for n in dir(_native) if not n.startswith("_")}
    missing = public - stub_names()
    assert not missing, f"add these to {STUB.name}: {sorted(missing)}"


def test_stub_has_no_names_the_module_lacks() -> None:
    declared = {n for n in stub_names() if not n.startswith("_")}
    extra = declared - set(dir(_native))
    assert not extra, f"{STUB.name} declares names the module does not export: {sorted(extra)}"


def test_py_typed_marker_is_shipped() -> None:
    assert Path(lissom.__file__).with_name("py.typed").exists()


def test_stub_classes_list_every_public_member() -> None:
    missing = []
    for node in ast.parse(STUB.read_text()).body:
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(_native, node.name, None)
        if not isinstance(cls, type) or issubclass(cls, BaseException):
            continue
        declared = set()
        for item in node.body:
            if isinstance(item, ast.FunctionDef):
                declared.add(item.name)
            elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                declared.add(item.target.id)
        public = {n for n in vars(cls) if not n.startswith("_")}
        missing += [f"{node.name}.{n}" for n in sorted(public - declared)]
    assert not missing, f"add these to {STUB.name}: {missing}"
