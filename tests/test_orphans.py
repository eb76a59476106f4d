"""Orphans: a job does not start while another writer of its outputs lives, and search
workers end with the process that started them."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from conftest import LIBRARY

from wheelgp.joblock import WriterAlive, acquire, job_lock, process_start, release

HOLD = textwrap.dedent(
    """
    import sys, time
    from wheelgp.logs import log_to
    log_to(sys.argv[1], "orphan")
    print("locked", flush=True)
    time.sleep(3600)
    """
)


def start_holder(log: Path) -> subprocess.Popen:
    """A process that starts like a rule script (``log_to``) and keeps running."""
    log.parent.mkdir(parents=True, exist_ok=True)
    process = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(log)],
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(LIBRARY)},
    )
    assert process.stdout.readline().strip() == "locked"
    return process


def test_a_job_refuses_to_start_while_its_writer_lives_and_takes_a_stale_lock(tmp_path):
    log = tmp_path / "logs" / "search" / "scm.log"
    holder = start_holder(log)
    lock = log.with_name("scm.log.lock")
    try:
        assert lock.read_text().split()[0] == str(holder.pid)
        with pytest.raises(WriterAlive, match=rf"another process \(pid {holder.pid}\) is still"):
            job_lock(log)
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert lock.exists()  # killed: the lock stays, with a dead pid
    assert job_lock(log) == lock  # stale, taken over
    assert lock.read_text().split()[0] == str(os.getpid())
    release(lock)
    assert not lock.exists()


def test_the_lock_goes_when_its_process_exits_and_a_reused_pid_is_not_its_writer(tmp_path):
    log = tmp_path / "job.log"
    done = subprocess.run(
        [sys.executable, "-c", HOLD.replace("time.sleep(3600)", ""), str(log)],
        env={**os.environ, "PYTHONPATH": str(LIBRARY)},
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0 and not (tmp_path / "job.log.lock").exists()
    # this process's pid with another start time: a pid reused after the writer died
    lock = tmp_path / "other.lock"
    lock.write_text(f"{os.getpid() + 0} 1\n".replace(str(os.getpid()), str(os.getppid())))
    assert process_start(os.getppid()) != "1"
    assert acquire(lock) == lock


WORKERS = textwrap.dedent(
    """
    import os, sys, time
    from joblib import Parallel, delayed
    from wheelgp.search import runner

    def work(folder):  # what runner._worker_task does, with a long task for a candidate fit
        runner.exit_with_parent()
        open(os.path.join(folder, str(os.getpid())), "w").close()
        time.sleep(120)

    Parallel(n_jobs=2, backend="loky")(delayed(work)(sys.argv[1]) for _ in range(2))
    """
)


def alive(pid: int) -> bool:
    return process_start(pid) is not None and "Z" not in _state(pid)


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return "X"


def survivors(pids: list[int], seconds: float = 15) -> list[int]:
    """Those of ``pids`` still alive after up to ``seconds``; each is then killed."""
    deadline = time.monotonic() + seconds
    while any(alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = [p for p in pids if alive(p)]
    for p in left:
        os.kill(p, signal.SIGKILL)
    return left


def test_search_workers_end_soon_after_their_parent_is_killed(tmp_path):
    parent = subprocess.Popen(
        [sys.executable, "-c", WORKERS, str(tmp_path)],
        env={**os.environ, "PYTHONPATH": str(LIBRARY)},
    )
    deadline = time.monotonic() + 300  # worker start-up imports the library: slow when busy
    while len(list(tmp_path.iterdir())) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
    workers = [int(p.name) for p in tmp_path.iterdir()]
    assert len(workers) == 2 and all(alive(w) for w in workers)
    parent.send_signal(signal.SIGKILL)
    parent.wait()
    assert survivors(workers) == [], "workers kept running after their parent was killed"


@pytest.mark.slow
def test_a_resumed_job_refuses_to_start_beside_its_orphan(tmp_path):
    """An orphan of a killed Snakemake still writes a job's outputs: the resumed job stops."""
    from workflow_run import copy_repo, snakemake

    workdir = copy_repo(tmp_path / "repo")
    log = workdir / "results" / "smoke" / "logs" / "simulate" / "terra.log"
    orphan = start_holder(log)
    try:
        result = snakemake(
            workdir,
            "results/smoke/terra/simulate/cost.json",
            "--configfile",
            "config/smoke.yaml",
            check=False,
        )
    finally:
        orphan.send_signal(signal.SIGKILL)
        orphan.wait()
    output = result.stdout + result.stderr
    assert result.returncode != 0
    line = f"another process (pid {orphan.pid}) is still writing this job's outputs"
    assert any(
        line in row and not row.startswith(("Traceback", " ")) for row in output.splitlines()
    )
    assert not (workdir / "results" / "smoke" / "terra" / "simulate" / "cost.json").exists()
    # the orphan gone, the same command runs the job
    snakemake(
        workdir, "results/smoke/terra/simulate/cost.json", "--configfile", "config/smoke.yaml"
    )
    assert (workdir / "results" / "smoke" / "terra" / "simulate" / "cost.json").is_file()


def children(pid: int) -> list[int]:
    """Live processes whose parent is ``pid`` (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            found.append(int(stat.parent.name))
    return found


def cpu_seconds(pid: int) -> float:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


SEARCH = textwrap.dedent(
    """
    import numpy as np
    from wheelgp.search import KernelSearchRegressor

    rng = np.random.default_rng(0)
    X = rng.normal(size=(1500, 6))
    y = np.sin(X[:, 0]) * X[:, 1] + 0.1 * rng.normal(size=1500)
    # the default search fits its candidates in the two workers from its first seconds on,
    # for about half a minute on a fast machine: they are seen well into their fits
    settings = {"n_jobs": 2, "subsample": 400, "input_transform": "standard"}
    KernelSearchRegressor(settings=settings).fit(X, y)
    """
)


@pytest.mark.slow
def test_kernel_search_workers_end_soon_after_the_regressor_process_is_killed():
    """KernelSearchRegressor(n_jobs=2) killed with -9: its loky workers stop fitting."""
    parent = subprocess.Popen(
        [sys.executable, "-c", SEARCH], env={**os.environ, "PYTHONPATH": str(LIBRARY)}
    )
    try:
        deadline = time.monotonic() + 300
        workers = []
        # two workers, each well into its candidate fits (past the imports)
        while time.monotonic() < deadline and parent.poll() is None:
            workers = children(parent.pid)
            if len(workers) >= 2 and sum(cpu_seconds(w) > 4 for w in workers) >= 2:
                break
            time.sleep(0.5)
        assert parent.poll() is None, "the search ended before its workers were seen"
        busy = [w for w in workers if cpu_seconds(w) > 4]
        assert len(busy) >= 2, workers
    finally:
        parent.send_signal(signal.SIGKILL)
        parent.wait()
    left = survivors(busy)
    assert left == [], "search workers kept fitting after the regressor's process was killed"


@pytest.mark.slow
def test_kill_9_of_snakemake_alone_leaves_an_orphan_the_resume_will_not_run_beside(tmp_path):
    """kill -9 of the Snakemake process only (its job runs on): the resume, as docs/usage.md
    gives it, refuses the job while that orphan lives, and finishes it once the orphan ends."""
    from workflow_run import SNAKEMAKE, copy_repo, snakemake

    workdir = copy_repo(tmp_path / "repo")
    study = ("--configfile", "config/smoke.yaml")
    target = "results/smoke/scm/simulate/cost.json"
    lock = workdir / "results" / "smoke" / "logs" / "simulate" / "scm.log.lock"
    with open(tmp_path / "first.out", "w") as out:
        first = subprocess.Popen(
            [*SNAKEMAKE, "-j1", target, *study],
            cwd=workdir,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    orphan = None
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline and first.poll() is None:
            text = lock.read_text() if lock.exists() else ""
            if text.strip():
                orphan = int(text.split()[0])
                break
            time.sleep(0.02)
        assert orphan is not None, (tmp_path / "first.out").read_text()[-3000:]
        os.kill(orphan, signal.SIGSTOP)  # the orphan lives (stopped) as long as the test needs
        os.kill(first.pid, signal.SIGKILL)  # Snakemake alone, not its process group
        first.wait()
        assert alive(orphan) and orphan != first.pid

        snakemake(workdir, "--unlock", *study)
        resumed = snakemake(workdir, "--rerun-incomplete", target, *study, check=False)
        output = resumed.stdout + resumed.stderr
        assert resumed.returncode != 0, output[-3000:]
        line = f"another process (pid {orphan}) is still writing this job's outputs"
        rows = [row for row in output.splitlines() if line in row]
        assert rows and not any(row.startswith(("Traceback", " ")) for row in rows), output
        assert "Traceback" not in output
        assert alive(orphan)
    finally:
        if orphan is not None:
            os.kill(orphan, signal.SIGCONT)
    deadline = time.monotonic() + 300
    while alive(orphan) and time.monotonic() < deadline:  # the orphan finishes its job
        time.sleep(0.2)
    assert not alive(orphan)
    snakemake(workdir, "--unlock", *study)
    snakemake(workdir, "--rerun-incomplete", target, *study)
    assert (workdir / target).is_file()
    dry = snakemake(workdir, "-n", target, *study)
    assert "Nothing to be done" in dry.stdout + dry.stderr
