"""numba settings shared by every frabs kernel: where compiled kernels are cached, and
the lines said while they compile.

numba's own on-disk cache checks only the source file of each function, so a kernel
that inlines constants or calls kernels of another module (the state and parameter
indices, the tire model) could be loaded stale after that other module changed. frabs
therefore keys the cache of each kernel by a digest of its module's source and of the
frabs modules the kernel can reach (:func:`source_key`): those its body, the module's
functions it calls and the module's own top-level code name, and everything those
import, transitively. An edit of one rule recompiles the kernels that can call it, and
loads the others from the cache (the loop's start and finish do not run the controller:
an edit of the ABS leaves them cached).

The directory is ``$NUMBA_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/frabs/numba``
(``~/.cache/frabs/numba``), with one folder per kernel and digest
(``sim.loop.start-<digest>``). Every module that defines kernels imports this module before
its first ``@numba.njit(cache=True)`` (a package's ``__init__`` does it for its modules).
"""

from __future__ import annotations

import ast
import contextlib
import functools
import hashlib
import os
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import numba
from numba.core import event
from numba.core.caching import UserProvidedCacheLocator

_PACKAGE = Path(__file__).resolve().parent


def _module_files(name: str, package: Path) -> list[Path]:
    """The source files of the frabs module ``name`` (``frabs.a.b``) that exist."""
    parts = name.split(".")[1:]
    base = package.joinpath(*parts)
    found = [base.with_suffix(".py"), base / "__init__.py"] if parts else [base / "__init__.py"]
    return [path for path in found if path.is_file()]


def _module_level(tree: ast.Module) -> Iterator[ast.AST]:
    """The nodes that run when the module is imported (not the bodies of its functions,
    whose imports bind no global a kernel could read)."""
    todo: list[ast.AST] = [tree]
    while todo:
        node = todo.pop()
        yield node
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            todo.extend(ast.iter_child_nodes(node))


@functools.cache
def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_bytes(), filename=str(path))


@functools.cache
def _bound(path: Path, package: Path) -> dict[str, frozenset[Path]]:
    """The names the module at ``path`` binds by its module-level imports of frabs
    modules, each with the source files of the module it comes from."""
    here = ["frabs", *path.relative_to(package).with_suffix("").parts]
    bound: dict[str, set[Path]] = {}

    def bind(name: str, module: str) -> None:
        if module == "frabs" or module.startswith("frabs."):
            bound.setdefault(name, set()).update(_module_files(module, package))

    for node in _module_level(_tree(path)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                bind(alias.asname or alias.name.split(".")[0], alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the package that holds this module
                up = here[: len(here) - node.level]
                module = ".".join(up + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for alias in node.names:
                sub = f"{module}.{alias.name}"
                # ``from frabs.abs import peak``: peak, not abs/__init__
                bind(alias.asname or alias.name, sub if _module_files(sub, package) else module)
    return {name: frozenset(files - {path}) for name, files in bound.items()}


def _imports(path: Path, package: Path) -> frozenset[Path]:
    """The frabs source files the module at ``path`` imports when it is imported."""
    return frozenset().union(*_bound(path, package).values())


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


@functools.cache
def _used_names(path: Path, name: str) -> frozenset[str] | None:
    """The global names the top-level function ``name`` of the module at ``path`` may
    read: those in its body and in the bodies of the module's functions it names,
    transitively, and those the module's own top-level code reads (its constants, records
    and decorators are built from them). None if ``name`` is no top-level function."""
    tree = _tree(path)
    functions = {
        node.name: node
        for node in tree.body
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
    }
    if name not in functions:
        return None
    used = {"*"}  # whatever ``from frabs.x import *`` binds: it names nothing to follow
    for node in tree.body:  # the module's top-level code, less its imports and functions
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for part in (*node.decorator_list, *node.args.defaults, *node.args.kw_defaults):
                if part is not None:
                    used |= _names(part)
        elif not isinstance(node, (ast.Import, ast.ImportFrom)):
            used |= _names(node)
    todo, seen = [name], set()
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        found = _names(functions[current])
        used |= found
        todo.extend(found & functions.keys())
    return frozenset(used)


def source_closure(path: Path, package: Path = _PACKAGE, function: str | None = None) -> list[Path]:
    """``path`` and every frabs source file it imports, transitively, sorted; with
    ``function`` (a top-level function's name), only the imports that function can reach
    (:func:`_used_names`), then everything those modules import."""
    path = Path(path).resolve()
    seen: set[Path] = set()
    todo = [path]
    names = _used_names(path, function) if function else None
    if names is not None:
        seen.add(path)
        bound = _bound(path, package)
        todo = [file for name in names & bound.keys() for file in bound[name]]
    while todo:
        current = todo.pop()
        if current not in seen:
            seen.add(current)
            todo.extend(_imports(current, package))
    return sorted(seen)


def source_key(path: Path, package: Path = _PACKAGE, function: str | None = None) -> str:
    """Digest of the sources the kernels of the module at ``path`` (or its top-level
    ``function`` alone) may depend on: its own and those of :func:`source_closure`."""
    digest = hashlib.sha256()
    for source in source_closure(path, package, function):
        digest.update(str(source.relative_to(package)).encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()[:16]


def cache_root() -> Path:
    """Where compiled kernels are cached (``$NUMBA_CACHE_DIR`` wins)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "frabs" / "numba"


@functools.cache
def _kernel_key(path: Path, function: str | None) -> str:
    """:func:`source_key` of a module of this package or one of its functions, once per
    process (a hundred kernels ask; the sources of a running process do not change)."""
    return source_key(path, function=function)


def cache_dir(path: Path, function: str | None = None) -> Path:
    """The folder that holds the compiled kernels of the frabs module at ``path``, or of
    its top-level ``function`` alone (a nested function's: the module's)."""
    path = Path(path).resolve()
    module = ".".join(path.relative_to(_PACKAGE).with_suffix("").parts)
    if function is not None and _used_names(path, function) is not None:
        return cache_root() / f"{module}.{function}-{_kernel_key(path, function)}"
    return cache_root() / f"{module}-{_kernel_key(path, None)}"


class SourceTreeLocator(UserProvidedCacheLocator):
    """numba's cache locator for the kernels of frabs's own modules (:func:`cache_dir`);
    other functions fall through to numba's own locators."""

    def __init__(self, py_func, py_file) -> None:
        super().__init__(py_func, py_file)
        self._cache_path = str(cache_dir(Path(py_file), py_func.__qualname__))

    @classmethod
    def from_function(cls, py_func, py_file):
        path = Path(py_file).resolve()
        if not path.is_file() or _PACKAGE not in path.parents:
            return None
        locator = cls(py_func, py_file)
        try:
            locator.ensure_cache_path()
        except OSError:  # a read-only home: numba's own locators may find a place
            return None
        return locator


_NUMBA_LOCATORS = (
    "UserProvidedCacheLocator",
    "InTreeCacheLocator",
    "UserWideCacheLocator",
    "IPythonCacheLocator",
    "ZipCacheLocator",
)
if hasattr(numba.config, "CACHE_LOCATOR_CLASSES"):  # the setting, where this numba has it
    if not numba.config.CACHE_LOCATOR_CLASSES:  # a user's own list wins
        numba.config.CACHE_LOCATOR_CLASSES = ",".join(
            [f"{__name__}.{SourceTreeLocator.__name__}", *_NUMBA_LOCATORS]
        )
else:  # pragma: no cover - older numba: its list of locators, first place
    from numba.core import caching

    _impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl
    if SourceTreeLocator not in _impl._locator_classes:
        _impl._locator_classes.insert(0, SourceTreeLocator)


class _CompileListener(event.Listener):
    """Calls ``started`` when numba starts compiling a function and ``finished`` when it
    is done (never for a cache load: numba fires ``numba:compile`` only after the cache
    missed)."""

    def __init__(self, started, finished) -> None:
        self.started = started
        self.finished = finished

    def on_start(self, ev) -> None:
        self.started()

    def on_end(self, ev) -> None:
        self.finished()


@contextlib.contextmanager
def compile_notice(what: str, *, enabled: bool = True) -> Iterator[None]:
    """Lines on stderr while kernels compile inside the block (:class:`frabs.progress.
    CompileNotice`): when, and only when, something compiles. A warm cache prints nothing.
    """
    from frabs.progress import LINE_EVERY_S, CompileNotice, progress_mode

    if not enabled or progress_mode() == "off":
        yield
        return
    notice = CompileNotice(what, sys.stderr)
    stop = threading.Event()

    def ticker() -> None:  # one kernel can compile for a minute: lines go on meanwhile
        while not stop.wait(LINE_EVERY_S / 3):
            notice.tick()

    thread = threading.Thread(target=ticker, name="frabs-compile", daemon=True)
    thread.start()
    try:
        listener = _CompileListener(notice.kernel_started, notice.kernel_finished)
        with event.install_listener("numba:compile", listener):
            yield
    finally:
        stop.set()
        thread.join()
        notice.close()
