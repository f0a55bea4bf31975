"""The compile cache per module: each module's kernels keyed by its own source and the
sources it imports, so that an edit recompiles what depends on it and nothing else."""

from __future__ import annotations

import importlib
import os
from pathlib import Path

from numba.core.registry import CPUDispatcher

from frabs import _jit

PACKAGE = Path(_jit.__file__).resolve().parent
#: Every module that defines cached kernels.
KERNEL_MODULES = sorted(
    ".".join(("frabs", *p.relative_to(PACKAGE).with_suffix("").parts))
    for p in PACKAGE.rglob("*.py")
    if "cache=True" in p.read_text(encoding="utf-8") and p.name != "_jit.py"
)


def test_every_cached_kernel_is_keyed_by_its_module_sources():
    checked = 0
    for name in KERNEL_MODULES:
        module = importlib.import_module(name.removesuffix(".__init__"))
        for value in vars(module).values():
            if not isinstance(value, CPUDispatcher) or value.__module__ != module.__name__:
                continue
            impl = getattr(value._cache, "_impl", None)
            if impl is None:  # a kernel compiled without cache=True
                continue
            locator = impl.locator
            assert isinstance(locator, _jit.SourceTreeLocator), value
            where = _jit.cache_dir(Path(module.__file__), value.py_func.__qualname__)
            assert Path(locator.get_cache_path()) == where
            checked += 1
    assert checked > 50


def _tree(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_a_module_key_follows_what_it_imports_and_nothing_else(tmp_path):
    package = _tree(
        tmp_path,
        {
            "__init__.py": "",
            "rule.py": "from frabs.table import LIMIT\nGAIN = 2.0\n",
            "table.py": "LIMIT = 1.0\n",
            "loop.py": "from frabs import rule\n\ndef helper():\n    import frabs.plots\n",
            "plots.py": "X = 1\n",
            "tire.py": "from .table import LIMIT\n",
            "sub/__init__.py": "",
            "sub/kernel.py": "from ..rule import GAIN\n",
        },
    )

    def key(name: str) -> str:
        return _jit.source_key(package / name, package)

    def closure(name: str) -> list[str]:
        return [str(p.relative_to(package)) for p in _jit.source_closure(package / name, package)]

    assert closure("loop.py") == ["loop.py", "rule.py", "table.py"]  # not plots (a function's)
    assert closure("tire.py") == ["table.py", "tire.py"]  # relative imports count
    assert closure("sub/kernel.py") == ["rule.py", "sub/kernel.py", "table.py"]
    before = {name: key(name) for name in ("loop.py", "tire.py", "sub/kernel.py")}
    _jit._tree.cache_clear()  # the sources changed under this process
    _jit._bound.cache_clear()
    (package / "rule.py").write_text("from frabs.table import LIMIT\nGAIN = 3.0\n")
    after = {name: key(name) for name in before}
    assert after["loop.py"] != before["loop.py"]
    assert after["sub/kernel.py"] != before["sub/kernel.py"]
    assert after["tire.py"] == before["tire.py"]  # the rule is not the tire's business
    (package / "plots.py").write_text("X = 2\n")
    assert key("loop.py") == after["loop.py"]


def test_a_function_key_follows_what_the_function_can_reach(tmp_path):
    package = _tree(
        tmp_path,
        {
            "__init__.py": "",
            "rule.py": "GAIN = 2.0\n",
            "table.py": "LIMIT = 1.0\n",
            "layout.py": "N = 3\n",
            "other.py": "Y = 1\n",
            "loop.py": (
                "from frabs import rule\n"
                "from frabs.table import LIMIT\n"
                "from frabs.layout import N\n"
                "import frabs.other as other\n"
                "SIZE = N + 1\n"  # the module's own code: every function's
                "def _helper(x):\n    return x * rule.GAIN\n"
                "def drive(x):\n    return _helper(x) + LIMIT\n"
                "def start(x):\n    return x + SIZE\n"
                "def spare(x):\n    return other.Y\n"
                "def outer():\n    def inner():\n        return rule.GAIN\n    return inner\n"
            ),
        },
    )

    def closure(function):
        found = _jit.source_closure(package / "loop.py", package, function)
        return [str(p.relative_to(package)) for p in found]

    assert closure("drive") == ["layout.py", "loop.py", "rule.py", "table.py"]
    assert closure("start") == ["layout.py", "loop.py"]
    assert closure("spare") == ["layout.py", "loop.py", "other.py"]
    whole = ["layout.py", "loop.py", "other.py", "rule.py", "table.py"]
    assert closure(None) == whole
    assert closure("outer.<locals>.inner") == whole  # not top-level: the module's key
    before = {f: _jit.source_key(package / "loop.py", package, f) for f in ("drive", "start")}
    (package / "rule.py").write_text("GAIN = 3.0\n")
    after = {f: _jit.source_key(package / "loop.py", package, f) for f in ("drive", "start")}
    assert after["drive"] != before["drive"]  # reaches the rule through its helper
    assert after["start"] == before["start"]


def test_an_edit_of_a_rule_recompiles_its_controller_and_not_the_loop():
    loop = PACKAGE / "sim" / "loop.py"
    entries = PACKAGE / "sim" / "entries.py"
    peak = PACKAGE / "abs" / "peak.py"
    for function in ("adaptive_entry", "onset_oracle_entry"):  # run the rule: recompile
        assert peak in _jit.source_closure(entries, function=function), function
    # the loop calls its controller by address: no controller's source is in its key
    for function in ("run", "drive", "start", "finish"):
        closure = _jit.source_closure(loop, function=function)
        assert peak not in closure and PACKAGE / "abs" / "guard.py" not in closure, function
    for unaffected in ("vehicle/tire.py", "vehicle/dynamics.py", "estimation/kernels.py"):
        assert peak not in _jit.source_closure(PACKAGE / unaffected), unaffected


def test_numba_cache_dir_moves_the_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    where = _jit.cache_dir(PACKAGE / "vehicle" / "tire.py")
    assert where.parent == tmp_path and where.name.startswith("vehicle.tire-")
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _jit.cache_root() == tmp_path / "xdg" / "frabs" / "numba"
    assert os.environ["XDG_CACHE_HOME"].endswith("xdg")
