"""The docs as a test reads them: every snippet runs, every name they use exists.

Pages: README.md and every ``docs/**/*.md``.

**Blocks.** Every fenced block says what it is: ``python`` and ``sh`` blocks run (below);
a ``toml`` block parses, and one whose first line is ``# NAME.toml: ...`` is written as
that file for the page's later blocks; ``c`` and ``text`` blocks (a synopsis, an output,
a diagram) are shown as they are. An HTML comment on the line before a block changes
how it runs:

- ``<!-- docs-test: slow -->``: a long run; it runs with ``-m slow`` (as written), the
  page's other blocks in the normal suite (with :data:`SMALL` settings);
  ``<!-- docs-test: slow, needs X -->``: and only where the package ``X`` is installed
  (one frabs does not depend on);
- ``<!-- docs-test: run by tests/test_readme.py -->``: that test runs it (the file must
  exist and name the page);
- ``<!-- docs-test: ci -->``: the CI runs it (``.ci/run`` runs the README's Test block).

A marked block may keep a bare fence (the README's install commands, which ``.ci/run``
reads): it is a sh block.

**Running.** A page's blocks run in order in a directory of their own that starts with
what a reader is assumed to have (:func:`workspace`): four nets ``m-ROAD`` (and
``models/ROAD``), their training drives ``train-ROAD.parquet``, the friction-aware ABS on
the test drive ``drive.parquet``, training drives as MDF4 (``dry.mf4``, ``wet.mf4``,
``logger.mf4``, read through ``map.toml``), a logger's own file ``drive.mf4`` (the
channel names and units of the map in docs/scenarios.md), a CAN logger's raw bus log
``log.MF4`` with its ``gnss.dbc`` (tests/data/mdf) and the authors' logs at
``../shared/data/authors``. bash expands a sh block (loops, variables) into commands:
``frabs ...`` runs in this process; ``python``, ``cc`` and ``dask`` run as programs (a
``dask`` server in the background, ``HEAD`` the local host); ``pip install X`` checks
that ``X`` is installed (the test extra has it: nothing is downloaded).

**Names.** In code (spans and blocks): every ``frabs COMMAND`` is a command and every
``--option`` after it one of that command's; every other ``--option`` is one of some
command, or of the script or module named before it (its argparse options); every
repository path (``frabs/...``, ``docs/...``, ``tests/...``, ``benchmarks/...`` and
paths inside the package as ``sim/loop.py``) exists. Everywhere: every dotted
``frabs.x.y`` name imports (a module, or an attribute of one), every relative link
exists.

**Numbers.** A paragraph or table that quotes a measured time (µs, stops/s, steps per
second, times real time, a run's duration or load) says when it was measured (a date,
``YYYY-MM-DD``), unless the time is a target, a budget or the paper's.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import re
import shlex
import shutil
import socket
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

from cli_helpers import run_cli

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
PACKAGE = SRC / "frabs"
AUTHORS = REPO.parents[0] / "shared" / "data" / "authors"
MDF_DATA = REPO / "tests" / "data" / "mdf"
LANGUAGES = {"python", "sh", "toml", "c", "text"}
MARKER = re.compile(r"^<!-- docs-test: (.+?) -->$")
#: Small settings of the normal suite: per command, (option, value) set on its line.
SMALL = {
    "train": (("--epochs", "2"),),
    "grid-search": (("--epochs", "2"),),
    "campaign": (("--scenarios", "2"),),
    "bench": (("--steps", "20"), ("--passes", "1")),
}
#: Small settings of python blocks: (pattern, replacement) on the code, in every run (a
#: policy trained for 2 million steps takes hours; the snippet runs the same calls).
PYTHON_SMALL = ((r"total_timesteps=[\d_]+", "total_timesteps=256"),)
#: Options of other programs the docs name (not frabs's): where they belong.
FOREIGN_OPTIONS = {
    "--system-site-packages": "python -m venv",
    "--port": "dask scheduler",
    "--nthreads": "dask worker",
    "--help": "every command",
    "--addon": "cppcheck",
    "--std": "cppcheck",
}


def pages() -> list[Path]:
    return [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]


def _page_id(path: Path) -> str:
    return path.relative_to(REPO).as_posix()


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # of the opening fence, 1-based
    language: str
    text: str
    marker: str  # "", "slow", "ci" or "run by tests/..."

    @property
    def where(self) -> str:
        return f"{_page_id(self.page)}:{self.line}"


FENCE = re.compile(r"^```(\w*)\n(.*?)^```$", re.S | re.M)


def blocks(page: Path, text: str | None = None) -> list[Block]:
    text = page.read_text(encoding="utf-8") if text is None else text
    out = []
    for match in FENCE.finditer(text):
        before = text[: match.start()].rstrip("\n").splitlines()
        found = MARKER.match(before[-1].strip()) if before else None
        line = text[: match.start()].count("\n") + 1
        marker = found.group(1) if found else ""
        # the README's install commands keep the bare fence .ci/run reads: a marked bare
        # block is a sh block
        language = match.group(1) or ("sh" if marker else "")
        out.append(Block(page, line, language, match.group(2), marker))
    return out


def prose(text: str) -> str:
    """The page without its fenced blocks (each replaced by as many empty lines)."""
    return FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), text)


# ---------------------------------------------------------------- blocks
def test_every_block_says_what_it_is():
    bad = [
        f"{b.where}: ```{b.language}"
        for page in pages()
        for b in blocks(page)
        if b.language not in LANGUAGES
    ]
    assert not bad, f"blocks without one of {sorted(LANGUAGES)}: " + ", ".join(bad)


def test_markers_name_what_runs_the_block():
    bad = []
    for page in pages():
        for b in blocks(page):
            if b.marker in ("", "ci") or _slow(b):
                continue
            test = b.marker.removeprefix("run by ")
            path = REPO / test
            if b.marker == test or not path.is_file() or page.name not in path.read_text():
                bad.append(f"{b.where}: {b.marker}")
    assert not bad, "markers that name no test that runs the block: " + ", ".join(bad)


def test_the_ci_runs_the_readme_test_block():
    (test_block,) = [b for b in blocks(REPO / "README.md") if b.marker == "ci"]
    ci = (REPO / ".ci" / "run").read_text()
    program = re.search(r"cmd=\$\(awk '(.+?)' README.md\)", ci).group(1)
    done = subprocess.run(
        ["awk", program, "README.md"], cwd=REPO, capture_output=True, text=True, check=True
    )
    assert done.stdout == test_block.text and 'bash -c "$cmd"' in ci


def test_toml_blocks_parse():
    bad = []
    for page in pages():
        for b in blocks(page):
            if b.language == "toml":
                try:
                    tomllib.loads(b.text)
                except tomllib.TOMLDecodeError as exc:
                    bad.append(f"{b.where}: {exc}")
    assert not bad, "toml blocks that do not parse: " + "; ".join(bad)


# ---------------------------------------------------------------- running
def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _commands(text: str, env: dict[str, str]) -> list[list[str]]:
    """The commands a sh block runs, expanded by bash (its loops and variables)."""
    stubs = "".join(
        f"{name}() {{ printf '%q ' {name} \"$@\"; echo; }}\n"
        for name in ("frabs", "python", "cc", "pip", "dask")
    )
    done = subprocess.run(
        ["bash", "-e", "-c", stubs + text],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return [shlex.split(line) for line in done.stdout.splitlines() if line.strip()]


def _small(argv: list[str]) -> list[str]:
    """``frabs`` arguments with :data:`SMALL`'s settings."""
    argv = list(argv)
    for option, value in SMALL.get(argv[0], ()):
        if option in argv:
            argv[argv.index(option) + 1] = value
        else:
            argv += [option, value]
    return argv


class _Page:
    """Runs one page's blocks in its directory."""

    def __init__(self, page: Path, where: Path, capsys, monkeypatch, small: bool):
        self.page, self.where, self.capsys, self.small = page, where, capsys, small
        self.servers: list[subprocess.Popen] = []
        self.port = str(_free_port())
        monkeypatch.chdir(where)
        self.env = dict(os.environ, PYTHONPATH=str(SRC))

    def run(self, block: Block) -> None:
        if block.language == "toml":
            first = block.text.splitlines()[0]
            named = re.match(r"# ([\w.-]+\.toml)\b", first)
            if named:
                (self.where / named.group(1)).write_text(block.text)
        elif block.language == "python":
            for needed in re.findall(r"needs (\w+)", block.marker):
                pytest.importorskip(needed, reason=f"{block.where} needs {needed}")
            text = block.text
            for pattern, small in PYTHON_SMALL:
                text = re.sub(pattern, small, text)
            code = compile(text, block.where, "exec")
            exec(code, {"__name__": "__docs__"})  # the page's own example
        elif block.language == "sh":
            text = block.text.replace("HEAD:8786", f"127.0.0.1:{self.port}")
            text = text.replace("--port 8786", f"--port {self.port}")
            for argv in _commands(text, self.env):
                self._command(argv, block)

    def _command(self, argv: list[str], block: Block) -> None:
        what = f"{block.where}: {shlex.join(argv)}"
        if argv[0] == "frabs":
            args = _small(argv[1:]) if self.small else argv[1:]
            code, out, err = run_cli(self.capsys, *args)
            assert code == 0, f"{what}\n{err}"
            assert out.strip() and "Traceback" not in err, what
        elif argv[0] == "pip":
            assert argv[1] == "install", what
            names = iter(argv[2:])
            for name in names:
                if name in ("-c", "--constraint", "-r", "--requirement"):
                    next(names, None)  # the option's file, not a package
                    continue
                if name.startswith("-"):
                    continue
                base = name.split("[")[0]  # '.[train,mdf]': this package with extras
                module = "frabs" if base in (".", "-e") else base.replace("-", "_")
                assert importlib.util.find_spec(module) is not None, f"{what}: not installed"
        elif argv[0] == "dask":
            self.servers.append(
                subprocess.Popen([shutil.which("dask") or "dask", *argv[1:]], env=self.env)
            )
            time.sleep(3.0 if argv[1] == "scheduler" else 5.0)
        else:
            if argv[0] == "python":
                argv = [sys.executable, *argv[1:]]
                if len(argv) > 1 and argv[1].startswith("benchmarks/"):
                    argv[1] = str(REPO / argv[1])
            done = subprocess.run(argv, capture_output=True, text=True, env=self.env)
            assert done.returncode == 0, f"{what}\n{done.stderr[-3000:]}"

    def close(self) -> None:
        for server in self.servers:
            server.terminate()
            server.wait(timeout=30)


def _slow(block: Block) -> bool:
    return block.marker.split(",")[0] == "slow"


def _runnable(block: Block) -> bool:
    return block.language in ("python", "sh", "toml") and not block.marker.startswith("run by")


def _run_page(page: Path, root: Path, capsys, monkeypatch, *, slow: bool) -> int:
    where = root / "work" / page.stem
    shutil.copytree(root / "base", where, symlinks=True, dirs_exist_ok=True)
    todo = [b for b in blocks(page) if _runnable(b) and b.marker != "ci"]
    if not slow:
        todo = [b for b in todo if not _slow(b)]
    runner = _Page(page, where, capsys, monkeypatch, small=not slow)
    left_out = []
    try:
        for block in todo:
            if "shared/data/authors" in block.text and not AUTHORS.is_dir():
                left_out.append(block.where)
                continue
            runner.run(block)
    finally:
        runner.close()
    if left_out:
        pytest.skip(f"the authors' logs are not here: {', '.join(left_out)} not run")
    return sum(b.language != "toml" for b in todo)


def _pages_with(slow: bool) -> list[Path]:
    out = []
    for page in pages():
        runs = [b for b in blocks(page) if b.language in ("python", "sh") and _runnable(b)]
        runs = [b for b in runs if b.marker != "ci"]
        if any(_slow(b) for b in runs) if slow else any(not _slow(b) for b in runs):
            out.append(page)
    return out


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """The directory every page starts from (the module notes); returns the root whose
    ``base`` holds it, beside ``shared/data/authors``."""
    pytest.importorskip("torch", reason="the pages' nets are trained")
    pytest.importorskip("asammdf", reason="the pages read MDF4 logs")
    root = tmp_path_factory.mktemp("docs")
    base = root / "base"
    base.mkdir()
    if AUTHORS.is_dir():  # ../shared/data/authors from a page's directory
        (root / "work" / "shared" / "data").mkdir(parents=True)
        (root / "work" / "shared" / "data" / "authors").symlink_to(AUTHORS)
    here = os.getcwd()
    os.chdir(base)
    try:
        _prepare(base)
    finally:
        os.chdir(here)
    return root


def _cli(*argv: str) -> None:
    from frabs.cli import main

    try:
        main(list(argv))
    except SystemExit as exc:
        assert exc.code == 0, argv


def _prepare(base: Path) -> None:
    """Nets, drives and logs of :func:`workspace` (small settings: 2 epochs)."""
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        for road in ("dry", "wet", "snow", "ice"):
            _cli(
                "simulate",
                "--scenario",
                "training",
                "--road",
                road,
                "--out",
                f"train-{road}.parquet",
            )
            _cli(
                "train",
                "--data",
                f"train-{road}.parquet",
                "--road",
                road,
                "--out",
                f"m-{road}",
                "--epochs",
                "2",
            )
            shutil.copytree(base / f"m-{road}", base / "models" / road)
        nets = ["m-dry", "m-wet", "m-snow", "m-ice"]
        _cli(
            "simulate",
            "--scenario",
            "test",
            "--abs",
            "adaptive",
            "--models",
            *nets,
            "--out",
            "drive.parquet",
        )
        for road in ("dry", "wet"):
            _cli("simulate", "--scenario", "training", "--road", road, "--out", f"{road}.mf4")
    shutil.copy(base / "dry.mf4", base / "logger.mf4")
    columns = ("speed", "acc", "brake_pedal", "gas_pedal", "motor_torque")
    (base / "map.toml").write_text(
        "[channels]\n" + "".join(f'{c} = {{ channel = "{c}" }}\n' for c in columns)
    )
    _logger_file(base / "train-dry.parquet", base / "drive.mf4")
    shutil.copy(MDF_DATA / "css_gnss_2F6913DB_00000001-63BEF5CD.MF4", base / "log.MF4")
    shutil.copy(MDF_DATA / "css_gnss.dbc", base / "gnss.dbc")


def _logger_file(source: Path, out: Path) -> None:
    """``source`` as a logger records it: the channels and units of docs/scenarios.md's
    ``map.toml``, the values converted to them (pint, frabs.units)."""
    import asammdf

    from frabs.telemetry import read_telemetry
    from frabs.telemetry_schema import column_unit
    from frabs.units import factor

    (block,) = [
        b for b in blocks(REPO / "docs" / "scenarios.md") if b.text.startswith("# map.toml:")
    ]
    frame = read_telemetry(source).frame
    time_s = frame["time"].to_numpy()
    signals = [
        asammdf.Signal(
            frame[column].to_numpy() / factor(entry["unit"], column_unit(column)),
            time_s,
            name=entry["channel"],
            unit=entry["unit"],
        )
        for column, entry in tomllib.loads(block.text)["channels"].items()
    ]
    with asammdf.MDF(version="4.10") as mdf:
        mdf.append(signals, comment="a logger's file")
        mdf.save(out, overwrite=True)


@pytest.mark.parametrize("page", _pages_with(slow=False), ids=_page_id)
def test_snippets_run(page, workspace, capsys, monkeypatch):
    assert _run_page(page, workspace, capsys, monkeypatch, slow=False) > 0


@pytest.mark.slow
@pytest.mark.parametrize("page", _pages_with(slow=True), ids=_page_id)
def test_snippets_run_as_written(page, workspace, capsys, monkeypatch):
    shutil.rmtree(workspace / "work" / page.stem, ignore_errors=True)
    assert _run_page(page, workspace, capsys, monkeypatch, slow=True) > 0


# ---------------------------------------------------------------- names
def _cli_options() -> dict[str, set[str]]:
    """Command -> its options (``--flag`` and ``--no-flag``)."""
    from typer.main import get_command

    import frabs.cli

    group = get_command(frabs.cli.app)
    out = {
        name: {o for p in cmd.params for o in (*p.opts, *p.secondary_opts) if o.startswith("--")}
        for name, cmd in group.commands.items()
    }
    out[""] = {"--version", "--help"}
    return out


def _script_options(source: Path) -> set[str]:
    """The ``--options`` a script's or module's argparse declares."""
    text = source.read_text() if source.is_file() else ""
    return set(re.findall(r"add_argument\(\s*\"(--[a-z][a-z0-9-]*)\"", text))


def _code_lines(text: str, *, python: bool = False) -> list[tuple[int, str, str]]:
    """(line, code, its paragraph) for every line of a sh or text block (python blocks too
    with ``python``) and every code span of the prose (one broken over two lines too); a
    span that is Python (``from ...``, ``import ...``) only with ``python``."""
    languages = ("sh", "text", "python") if python else ("sh", "text")
    out = []
    for b in blocks(Path("x"), text):
        if b.language in languages:
            joined = b.text.replace("\\\n", " ")
            out += [(b.line + k + 1, line, line) for k, line in enumerate(joined.splitlines())]
    for first, chunk in _chunks(text):
        for match in re.finditer(r"`([^`]+)`", chunk.replace("\n", " ")):
            span = match.group(1)
            if python or not re.match(r"(from|import) ", span):
                out.append((first + chunk[: match.start()].count("\n"), span, chunk))
    return out


OPTION = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*\*?(?![\w-])")


def _all_script_options() -> set[str]:
    """Every option a benchmark's or a frabs module's argparse declares."""
    scripts = [*(REPO / "benchmarks").glob("*.py"), *PACKAGE.rglob("*.py")]
    return set().union(*(_script_options(path) for path in scripts))


def _known(option: str, allowed: set[str]) -> bool:
    """An option of ``allowed``; ``--plant-*`` stands for every option it begins."""
    if option.endswith("*"):
        return any(o.startswith(option[:-1]) for o in allowed)
    return option in allowed


def option_problems(text: str, commands: dict[str, set[str]]) -> list[str]:
    """Commands and options of a page's code that frabs (or the script named) lacks."""
    every = set().union(*commands.values()) | _all_script_options() | set(FOREIGN_OPTIONS)
    problems = []
    for line, code, _ in _code_lines(text):
        code = code.split(" #")[0]
        for part in re.split(r"[;|&]+|\$\(|\bdo\b", code):
            tokens = part.split()
            if not tokens:
                continue
            scope = None
            for i, token in enumerate(tokens):
                if token == "frabs" and i + 1 < len(tokens):
                    word = tokens[i + 1]
                    if re.fullmatch(r"[a-z][a-z-]*", word):
                        if word not in commands:
                            problems.append(f"{line}: frabs {word}: no such command")
                        scope = commands.get(word, set())
                    break
                if token == "python" and i + 1 < len(tokens):
                    target = (
                        tokens[i + 2]
                        if tokens[i + 1] == "-m" and i + 2 < len(tokens)
                        else tokens[i + 1]
                    )
                    if target.startswith("frabs.") or target.startswith("benchmarks/"):
                        path = (
                            REPO / target
                            if target.startswith("benchmarks/")
                            else SRC / (target.replace(".", "/") + ".py")
                        )
                        scope = _script_options(path) | {"--help"}
                    else:
                        scope = set(OPTION.findall(part))  # another program's options
                    break
                if token in ("dask", "pip", "cc", "git", "gcc", "ruff"):
                    scope = set(OPTION.findall(part))
                    break
            for option in OPTION.findall(part):
                allowed = scope if scope is not None else every
                if not _known(option, allowed):
                    where = "" if scope is None else " of that command"
                    problems.append(f"{line}: {option}: no such option{where}")
    return sorted(set(problems))


def module_problems(text: str) -> list[str]:
    """Dotted ``frabs.x.y`` names that import neither as a module nor as an attribute."""
    problems = []
    for name in sorted(
        set(re.findall(r"\bfrabs(?:\.[A-Za-z_][A-Za-z0-9_]*)+", prose(text) + text))
    ):
        if not _resolves(name):
            problems.append(f"{name}: no such module or attribute")
    return problems


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        module_name = ".".join(parts[:k])
        try:
            obj = importlib.import_module(module_name)
        except ModuleNotFoundError:
            continue
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


#: A repository path: from the top (frabs/ for src/frabs/) or inside the package, naming a
#: file (with its extension), a folder (a trailing /) or a glob.
PATH = re.compile(
    r"(?<![\w./-])((?:frabs|src|docs|tests|benchmarks|\.ci)/[\w./*-]*|[a-z_0-9]+/[\w/*-]*\.py)"
)
#: Words of a line that names a path of another repository.
ELSEWHERE = re.compile(r"github|nnodely-applications|repository", re.I)


def _exists(path: Path) -> bool:
    """A file, a glob that matches one, or a folder that holds more than bytecode."""
    found = list(path.parent.glob(path.name)) if "*" in path.name else [path]
    return any(
        p.is_file() or (p.is_dir() and any("__pycache__" not in q.parts for q in p.rglob("*")))
        for p in found
    )


def path_problems(text: str, page: Path, *, links_only: bool = False) -> list[str]:
    """Repository paths in code (not with ``links_only``), and relative links, that do not
    exist."""
    problems = []
    subpackages = {p.name for p in PACKAGE.iterdir() if p.is_dir()}
    for line, code, context in [] if links_only else _code_lines(text):
        for found in PATH.findall(code):
            path = found.rstrip(".,:;)")
            last = path.rsplit("/", 1)[-1]
            if not (path.endswith("/") or "." in last or "*" in last):
                continue  # an environment id (frabs/EmergencyStop-v0), not a path
            first = path.split("/")[0]
            if first == "frabs":
                candidates = [SRC / path]
            elif first in ("src", "docs", "tests", "benchmarks", ".ci"):
                candidates = [REPO / path]
            elif first in subpackages and not ELSEWHERE.search(context):
                candidates = [PACKAGE / path]
            else:
                continue  # another place (a run's output, a user's file)
            if not any(_exists(c) for c in candidates):
                problems.append(f"{line}: {path}: no such file")
    for target in re.findall(r"\]\(([^)\s]+)\)", prose(text)):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        if not (page.parent / target.split("#")[0]).exists():
            problems.append(f"link {target}: no such file")
    return sorted(set(problems))


def _history(page: Path) -> bool:
    """docs/notes/ records what was measured and tried: its names are as they were then."""
    return page.parent.name == "notes"


@pytest.mark.parametrize("page", pages(), ids=_page_id)
def test_every_name_exists(page):
    text = page.read_text(encoding="utf-8")
    problems = path_problems(text, page, links_only=_history(page))
    if not _history(page):
        problems += option_problems(text, _cli_options()) + module_problems(text)
    assert not problems, f"{_page_id(page)}: " + "; ".join(problems)


def test_the_name_checks_fail_on_a_renamed_module_and_a_removed_option():
    commands = _cli_options()
    text = (
        "Run `frabs campaign --spec smoke --no-such-option` with `--scenarios 2`.\n"
        "See `frabs.campaign.engine.run_campaign` and `frabs.campaign.no_such_module`, "
        "`frabs/campaign/no_such.py` and `frabs no-such-command`.\n"
    )
    assert option_problems(text, commands) == [
        "1: --no-such-option: no such option of that command",
        "2: frabs no-such-command: no such command",
    ]
    assert module_problems(text) == ["frabs.campaign.no_such_module: no such module or attribute"]
    assert path_problems(text, REPO / "README.md") == ["2: frabs/campaign/no_such.py: no such file"]


# ---------------------------------------------------------------- numbers
TIMING = re.compile(
    r"\d\s?(µs|us)\b|stops/s|steps per second|\d\s?[x×] real time|load of \d"
    r"|\d min\b|\d minutes\b"
)
DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")
#: A time in a sentence that names one of these is not a measurement of frabs.
NOT_MEASURED = re.compile(r"paper|target|budget|asks|limit", re.I)


def _chunks(text: str) -> list[tuple[int, str]]:
    """(first line, text) of every paragraph; a table with the paragraph before it."""
    out: list[tuple[int, str]] = []
    lines = prose(text).splitlines()
    start, current = 0, []
    for number, line in enumerate([*lines, ""], start=1):
        if line.strip():
            if not current:
                start = number
            current.append(line)
            continue
        if current:
            chunk = "\n".join(current)
            if chunk.lstrip().startswith("|") and out:
                out[-1] = (out[-1][0], out[-1][1] + "\n" + chunk)
            else:
                out.append((start, chunk))
            current = []
    return out


def undated_timings(text: str) -> list[str]:
    found = []
    for line, chunk in _chunks(text):
        if DATE.search(chunk):
            continue
        sentences = re.split(r"(?<=[.!?])\s|\n\|", chunk)
        measured = [s for s in sentences if TIMING.search(s) and not NOT_MEASURED.search(s)]
        if measured:
            found.append(f"{line}: {measured[0].strip()[:80]}")
    return found


@pytest.mark.parametrize("page", pages(), ids=_page_id)
def test_measured_times_carry_their_date(page):
    found = undated_timings(page.read_text(encoding="utf-8"))
    assert not found, f"{_page_id(page)}: times without the date they were measured: " + "; ".join(
        found
    )


def test_the_date_check_finds_an_undated_time():
    assert undated_timings("The step takes 2.7 µs on this machine.\n")
    assert not undated_timings("The step takes 2.7 µs (2026-12-20).\n")
    assert not undated_timings("The paper quotes 20 µs for one net.\n")
