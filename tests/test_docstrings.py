"""Every public function, class and method of the library (its tools included) has a docstring.

The modules are found with :func:`pkgutil.walk_packages` under ``regret_search_env``; in
each module only the objects *defined there* are checked
(``obj.__module__ == module.__name__``), so a re-export is checked once, where it lives.
Public means a name that does not start with ``_``.

* A function or a class needs its own, non-empty docstring. A dataclass without one gets
  an automatic ``Name(field, ...)`` signature as ``__doc__``: that does not count.
* A method (plain, ``classmethod``, ``staticmethod`` or ``property``) defined in a class
  body needs a docstring of its own or one inherited from the method it overrides in a
  base class (``inspect.getdoc``), as Sphinx's autodoc shows it. Inherited members are
  checked in the class that defines them.

A module is skipped only when importing it fails because an optional extra is missing
(``torch``, ``stable_baselines3``, ``ray``, ``supersuit``, ``pygame``); any other import
error fails its test.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import sys
from types import ModuleType

import pytest

PACKAGES = ("regret_search_env",)
#: Top-level modules of the optional extras (``rl``, ``ray``, ``render``).
OPTIONAL_EXTRAS = frozenset({"torch", "stable_baselines3", "ray", "supersuit", "pygame"})


def _module_names() -> list[str]:
    names: list[str] = []
    for package in PACKAGES:
        names.append(package)
        root = importlib.import_module(package)
        # walk_packages imports subpackages to recurse into them; one that fails to import
        # is still listed (onerror), so that its own test reports or skips it.
        for info in pkgutil.walk_packages(root.__path__, package + ".", onerror=names.append):
            names.append(info.name)
    return sorted(set(names))


MODULES = _module_names()


def _import(name: str) -> ModuleType:
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        missing = (exc.name or "").split(".")[0]
        if missing in OPTIONAL_EXTRAS:
            pytest.skip(f"{name} needs the optional extra providing {missing!r}")
        raise


def _own_doc(obj: object) -> str:
    doc = obj.__dict__.get("__doc__") if isinstance(obj, type) else obj.__doc__
    return (doc or "").strip()


def _class_doc_missing(cls: type) -> bool:
    doc = _own_doc(cls)
    if not doc:
        return True
    # dataclasses fill a missing docstring with the constructor's signature.
    if hasattr(cls, "__dataclass_fields__"):
        try:
            auto = cls.__name__ + str(inspect.signature(cls)).replace(" -> None", "")
        except (TypeError, ValueError):  # pragma: no cover - no signature
            auto = None
        if doc == auto:
            return True
    return False


def _methods(cls: type) -> list[tuple[str, object]]:
    """Public methods and properties defined in the body of ``cls`` (not inherited)."""
    out = []
    for name, raw in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(raw, (staticmethod, classmethod)):
            func = raw.__func__
        elif isinstance(raw, property):
            func = raw.fget
        elif inspect.isfunction(raw):
            func = raw
        else:
            continue
        # A function assigned into the class from elsewhere is checked where it is defined.
        if func is None or not getattr(func, "__qualname__", "").startswith(cls.__qualname__ + "."):
            continue
        out.append((name, raw))
    return out


def _method_doc_missing(cls: type, name: str, raw: object) -> bool:
    attr = raw if isinstance(raw, property) else getattr(cls, name)
    return not (inspect.getdoc(attr) or "").strip()


def missing_docstrings(module: ModuleType) -> list[str]:
    """``module:name`` of every public object defined in ``module`` without a docstring."""
    missing = []
    for name, obj in sorted(vars(module).items()):
        # Test the kind first: some modules (supersuit) raise ImportError, not
        # AttributeError, for an unknown attribute such as ``__module__``.
        if name.startswith("_") or not (inspect.isclass(obj) or inspect.isfunction(obj)):
            continue
        if obj.__module__ != module.__name__:
            continue
        if inspect.isclass(obj):
            if _class_doc_missing(obj):
                missing.append(name)
            missing.extend(
                f"{name}.{meth}"
                for meth, raw in _methods(obj)
                if _method_doc_missing(obj, meth, raw)
            )
        elif inspect.isfunction(obj) and not _own_doc(obj):
            missing.append(name)
    return [f"{module.__name__}:{m}" for m in missing]


def test_packages_are_found():
    assert "regret_search_env.env.regret_search" in MODULES
    assert "regret_search_env.experiments.bench" in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_public_objects_have_docstrings(name):
    module = _import(name)
    missing = missing_docstrings(module)
    assert not missing, "missing docstrings:\n  " + "\n  ".join(missing)


def test_the_checker_catches_what_it_should(tmp_path, monkeypatch):
    """The checker itself: a bare function, class, method, property and dataclass."""
    (tmp_path / "fake_docstring_module.py").write_text(
        '''"""A module."""

import dataclasses
from json import dumps  # imported: checked in its own module, not here


def documented():
    """Yes."""


def bare():
    pass


def _private():
    pass


class Base:
    """Yes."""

    def run(self):
        """Inherited by overrides."""


class Child(Base):
    """Yes."""

    def run(self):
        pass

    def extra(self):
        pass

    @property
    def size(self):
        return 1

    @classmethod
    def make(cls):
        """Yes."""


@dataclasses.dataclass
class Plain:
    x: int = 0
'''
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        module = importlib.import_module("fake_docstring_module")
        found = missing_docstrings(module)
    finally:
        sys.modules.pop("fake_docstring_module", None)  # no trace for later tests
    assert found == [
        "fake_docstring_module:Child.extra",
        "fake_docstring_module:Child.size",
        "fake_docstring_module:Plain",
        "fake_docstring_module:bare",
    ]
