"""Campaign runs: serial, local-parallel and Dask give the same rows; a SIGKILLed run resumes
with every row exactly once."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from frabs.campaign import spec as spec_module
from frabs.campaign.engine import CampaignInputs, run_campaign
from frabs.campaign.execution import Execution
from frabs.campaign.runner import COLUMNS, NONDETERMINISTIC
from frabs.campaign.store import parts_dir, read_fingerprint
from frabs.errors import FrabsError

MODES = ("dry", "snow", "oracle")
SPEC = spec_module.load("smoke").with_scenarios(6).with_modes(MODES)


def _same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    cols = [c for c in COLUMNS if c not in NONDETERMINISTIC]
    left = a[cols].reset_index(drop=True)
    right = b[cols].reset_index(drop=True)
    left["event_distances_m"] = left["event_distances_m"].map(list)
    right["event_distances_m"] = right["event_distances_m"].map(list)
    pd.testing.assert_frame_equal(left, right, check_exact=True)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial") / "r.parquet"
    return run_campaign(SPEC, out, CampaignInputs(), Execution(workers=1, progress=False))


def test_serial_rows_and_file(serial):
    frame = serial.frame
    assert serial.rows == len(frame) == 6 * len(MODES)
    assert list(frame.columns) == list(COLUMNS)
    assert list(frame["mode"][:3]) == list(MODES)  # sorted by scenario, then mode order
    assert frame["index"].is_monotonic_increasing
    assert not parts_dir(serial.out).exists()
    on_disk = pd.read_parquet(serial.out)
    _same(on_disk, frame)
    assert read_fingerprint(serial.out)["modes"] == list(MODES)
    assert frame["stopped"].all() and (frame["distance_m"] > 0).all()
    assert ((frame["eps"] > 0.1) & (frame["eps"] < 1.3)).all()
    fixed = frame[frame["mode"] != "oracle"]
    assert (fixed["switches"] == 0).all()
    # the summary comes with the rows
    assert set(serial.summary["modes"]) == set(MODES)


def test_local_parallel_and_threads_match_serial(serial, tmp_path):
    parallel = run_campaign(
        SPEC, tmp_path / "p.parquet", CampaignInputs(), Execution(workers=2, progress=False)
    )
    _same(parallel.frame, serial.frame)
    threaded = run_campaign(
        SPEC,
        tmp_path / "t.parquet",
        CampaignInputs(),
        Execution(workers=1, threads=3, progress=False),
    )
    _same(threaded.frame, serial.frame)


def test_a_callers_worker_processes_give_the_same_rows(serial, tmp_path):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=2, mp_context=context) as executor:
        pooled = run_campaign(
            SPEC,
            tmp_path / "e.parquet",
            CampaignInputs(),
            Execution(workers=2, progress=False, executor=executor),
        )
        assert executor.submit(abs, -3).result() == 3  # the caller's processes keep running
    _same(pooled.frame, serial.frame)


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.fixture
def dask_cluster(tmp_path):
    """A real scheduler and two workers (separate processes) on loopback."""
    pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    from dask.distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "dask"]
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False")
    logs = contextlib.ExitStack()
    procs = [
        subprocess.Popen(
            [*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            stdout=subprocess.DEVNULL,
            stderr=logs.enter_context((tmp_path / "scheduler.log").open("w")),
            env=env,
        )
    ]
    try:
        for i in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        *dask,
                        "worker",
                        address,
                        "--host",
                        "127.0.0.1",
                        "--nthreads",
                        "1",
                        "--no-nanny",
                        "--no-dashboard",
                        "--death-timeout",
                        "60",
                        "--local-directory",
                        str(tmp_path / f"w{i}"),
                    ],
                    stdout=subprocess.DEVNULL,
                    stderr=logs.enter_context((tmp_path / f"worker{i}.log").open("w")),
                    env=env,
                )
            )
        deadline = time.monotonic() + 60
        while True:  # the scheduler needs a moment to listen
            try:
                client = Client(address, timeout="5s")
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        try:
            client.wait_for_workers(2, timeout=60)
            assert len(client.scheduler_info()["workers"]) == 2
        finally:
            client.close()
        yield address
    finally:
        for proc in reversed(procs):  # workers first; they hold no state worth a clean exit
            proc.terminate()
            try:
                proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        logs.close()


def test_dask_cluster_matches_serial(serial, dask_cluster, tmp_path):
    result = run_campaign(
        SPEC,
        tmp_path / "d.parquet",
        CampaignInputs(),
        Execution(scheduler=dask_cluster, progress=False),
    )
    _same(result.frame, serial.frame)


def test_dask_errors_are_one_line(tmp_path):
    pytest.importorskip("dask.distributed", reason="dask[distributed] is not installed")
    with pytest.raises(FrabsError, match="expected tcp://HOST:PORT"):
        run_campaign(
            SPEC, tmp_path / "x.parquet", CampaignInputs(), Execution(scheduler="localhost:8786")
        )
    with pytest.raises(FrabsError, match="--workers is for local runs"):
        run_campaign(
            SPEC,
            tmp_path / "x.parquet",
            CampaignInputs(),
            Execution(scheduler="tcp://127.0.0.1:1", workers=2),
        )
    assert not parts_dir(tmp_path / "x.parquet").exists()


def _cli(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "frabs", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def test_sigkill_halfway_then_resume_has_every_row_once(tmp_path):
    import psutil

    spec = spec_module.load("smoke").with_modes(MODES)  # 20 stops x 3 modes
    out = tmp_path / "k.parquet"
    args = ["campaign", "--spec", "smoke", "--modes", ",".join(MODES), "--out", str(out)]
    proc = _cli(*args, "--workers", "2", "--chunk-rows", "3", "--json")
    parts = parts_dir(out)
    deadline = time.monotonic() + 120
    while len(list(parts.glob("chunk-*.parquet"))) < 3:
        assert proc.poll() is None, proc.stderr.read()
        assert time.monotonic() < deadline, "no chunks written"
        time.sleep(0.02)
    children = psutil.Process(proc.pid).children(recursive=True)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    proc.stdout.close()
    proc.stderr.close()
    written = len(list(parts.glob("chunk-*.parquet")))
    assert 3 <= written and not out.exists()
    for child in children:  # the workers notice and end
        try:
            child.wait(timeout=10)
        except psutil.NoSuchProcess:
            pass
    assert not any(c.is_running() and c.status() != psutil.STATUS_ZOMBIE for c in children)
    # without --resume: a one-line error, nothing touched
    again = _cli(*args, "--workers", "1", "--json")
    stdout, stderr = again.communicate(timeout=120)
    assert again.returncode == 2 and stdout == ""
    assert "add --resume" in stderr and stderr.count("\n") == 1
    resumed = _cli(*args, "--workers", "1", "--resume", "--json")
    stdout, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr
    payload = json.loads(stdout)
    assert payload["rows"] == 60 and 0 < payload["ran"] < 60
    frame = pd.read_parquet(out)
    assert len(frame) == 60
    assert not frame.duplicated(["scenario_id", "mode"]).any()
    assert not parts.exists()
    reference = run_campaign(
        spec, tmp_path / "ref.parquet", CampaignInputs(), Execution(workers=1, progress=False)
    )
    _same(frame, reference.frame)


def test_resume_with_other_options_is_refused(tmp_path):
    out = tmp_path / "r.parquet"
    small = spec_module.load("smoke").with_scenarios(2).with_modes(("snow",))
    parts = parts_dir(out)
    parts.mkdir()
    (parts / "manifest.json").write_text(json.dumps({"modes": ["dry"]}))
    with pytest.raises(FrabsError, match="started with other campaign options"):
        run_campaign(
            small, out, CampaignInputs(), Execution(workers=1, progress=False), resume=True
        )
    # a finished campaign resumes to itself without running anything
    (parts / "manifest.json").unlink()
    parts.rmdir()
    first = run_campaign(small, out, CampaignInputs(), Execution(workers=1, progress=False))
    again = run_campaign(
        small, out, CampaignInputs(), Execution(workers=1, progress=False), resume=True
    )
    assert again.ran == 0 and again.rows == first.rows == 2


def test_bad_campaign_options(tmp_path):
    with pytest.raises(FrabsError, match="campaign results are a .parquet file"):
        run_campaign(SPEC, tmp_path / "r.csv")
    with pytest.raises(FrabsError, match="--workers must be in 1.."):
        run_campaign(SPEC, tmp_path / "r.parquet", CampaignInputs(), Execution(workers=0))
    adaptive = SPEC.with_modes(("dry", "adaptive"))
    with pytest.raises(FrabsError, match="mode 'adaptive' needs the trained road models"):
        run_campaign(adaptive, tmp_path / "r.parquet")
    with pytest.raises(FrabsError, match="--models is for a friction-aware mode"):
        run_campaign(SPEC, tmp_path / "r.parquet", CampaignInputs(models=[Path("m")]))
    assert not list(tmp_path.iterdir())  # nothing half-written
