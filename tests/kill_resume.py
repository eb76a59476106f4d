"""Kill -9 the smoke study at several points, resume it as docs/usage.md says, compare.

    python tests/kill_resume.py [--kills 3 10 15]

A fresh copy of the repository runs the smoke study; the whole process group
(Snakemake and its running jobs) gets SIGKILL half a second after the 3rd finished
job; it is resumed with

    snakemake --unlock --configfile config/smoke.yaml
    snakemake -j2 --rerun-incomplete --configfile config/smoke.yaml

and killed again after 10 more finished jobs, resumed, killed after 15 more, and
resumed to the end. The results must then equal an uninterrupted run's (contents of
every Parquet, JSON, CSV and Markdown result, timing files and columns left out), and
no temporary file of an interrupted write or incomplete marker may be left. Exits
non-zero on any difference. Costs about two smoke runs.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from workflow_run import SNAKEMAKE, TIMING, copy_repo  # noqa: E402

SMOKE = ("--configfile", "config/smoke.yaml")
#: Wall-clock outputs: never compared.
TIMING_FILES = ("benchmarks.", "times_")


def result_contents(root: Path) -> dict[str, object]:
    contents = {}
    for path in sorted((root / "results").rglob("*")):
        name = str(path.relative_to(root))
        if not path.is_file() or any(t in path.name for t in TIMING_FILES):
            continue
        if path.suffix == ".parquet":
            frame = pd.read_parquet(path)
            contents[name] = frame[[c for c in frame.columns if not TIMING.search(c)]]
        elif path.suffix == ".csv":
            frame = pd.read_csv(path)
            contents[name] = frame[[c for c in frame.columns if not TIMING.search(c)]]
        elif path.suffix == ".json":
            data = json.loads(path.read_text())
            contents[name] = (
                {k: v for k, v in data.items() if not TIMING.search(k)}
                if isinstance(data, dict)
                else data
            )
        elif path.suffix == ".md":
            contents[name] = path.read_text()
    return contents


def differences(a: dict, b: dict) -> list[str]:
    diffs = [f"only in one run: {n}" for n in sorted(set(a) ^ set(b))]
    for name in sorted(set(a) & set(b)):
        x, y = a[name], b[name]
        if isinstance(x, pd.DataFrame):
            try:
                pd.testing.assert_frame_equal(x, y, check_exact=False, rtol=1e-9)
            except AssertionError:
                diffs.append(f"differs: {name}")
        elif x != y:
            diffs.append(f"differs: {name}")
    return diffs


def leftovers(root: Path) -> list[str]:
    """Temporary files of interrupted writes, and Snakemake's incomplete markers."""
    found = [str(p.relative_to(root)) for p in root.rglob(".*.tmp")]
    incomplete = root / ".snakemake" / "incomplete"
    if incomplete.is_dir():
        found += [str(p.relative_to(root)) for p in incomplete.rglob("*") if p.is_file()]
    return sorted(found)


def run_and_kill(workdir: Path, command: list[str], after_jobs: int) -> tuple[int, float]:
    """Run ``command``; SIGKILL its process group after ``after_jobs`` finished jobs."""
    start = time.perf_counter()
    process = subprocess.Popen(
        [*SNAKEMAKE, *command],
        cwd=workdir,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    finished = 0
    for line in process.stderr:
        if line.startswith("Finished jobid"):
            finished += 1
            if finished >= after_jobs:
                time.sleep(0.5)  # into the next job's writes
                break
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    return finished, time.perf_counter() - start


def snakemake(workdir: Path, *args: str) -> None:
    subprocess.run([*SNAKEMAKE, *args], cwd=workdir, check=True, capture_output=True)


RESUME = ["-j2", "--rerun-incomplete", *SMOKE]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--kills",
        type=int,
        nargs="+",
        default=[3, 10, 15],
        help="jobs each (resumed) run finishes before it is killed",
    )
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="kill_resume_") as tmp:
        reference = copy_repo(Path(tmp) / "reference")
        start = time.perf_counter()
        snakemake(reference, "-j2", *SMOKE)
        print(f"uninterrupted smoke run: {time.perf_counter() - start:.0f} s", flush=True)
        expected = result_contents(reference)

        workdir = copy_repo(Path(tmp) / "killed")
        start = time.perf_counter()
        for i, after in enumerate(args.kills):
            if i:
                snakemake(workdir, "--unlock", *SMOKE)
            command = RESUME if i else ["-j2", *SMOKE]
            finished, seconds = run_and_kill(workdir, command, after)
            print(
                f"kill -9 #{i + 1} after {finished} more finished jobs ({seconds:.0f} s):"
                f" {len(leftovers(workdir))} temporary or incomplete file(s) left by it",
                flush=True,
            )
        snakemake(workdir, "--unlock", *SMOKE)
        snakemake(workdir, *RESUME)
        print(f"killed {len(args.kills)} times and resumed: {time.perf_counter() - start:.0f} s")
        diffs = differences(expected, result_contents(workdir))
        left = leftovers(workdir)
        print(
            f"{len(expected)} result files compared: {len(diffs)} differ;"
            f" {len(left)} temporary or incomplete file(s) left over"
        )
        for line in diffs[:10] + left[:10]:
            print(f"    {line}")
    return 1 if diffs or left else 0


if __name__ == "__main__":
    raise SystemExit(main())
