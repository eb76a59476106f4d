"""Throughput of the simulator: runs per second and peak memory per fidelity.

``python -m bench.simulate [--terra-runs 256] [--scm-runs 32]``
writes Parquet run files to a temporary folder with 1 and 2 workers and
prints wall time, runs/s (simulation and writing included), runs per CPU
second (what an idle core gives: the machine may be shared) and the peak
resident memory of the parent and of the worker processes. Each
configuration runs in a fresh interpreter so that the peaks are its own.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time


def _one(fidelity: str, n_runs: int, workers: int) -> dict:
    from wheelgp.simulate import write_dataset

    def cpu() -> float:
        own = resource.getrusage(resource.RUSAGE_SELF)
        kids = resource.getrusage(resource.RUSAGE_CHILDREN)
        return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime

    with tempfile.TemporaryDirectory() as tmp:
        cpu0, start = cpu(), time.perf_counter()
        write_dataset(tmp, fidelity=fidelity, n_runs=n_runs, seed=0, workers=workers)
        seconds, cpu_seconds = time.perf_counter() - start, cpu() - cpu0
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    children = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return {
        "fidelity": fidelity,
        "workers": workers,
        "runs": n_runs,
        "seconds": seconds,
        "runs_per_s": n_runs / seconds,
        "runs_per_cpu_s": n_runs / cpu_seconds,
        "peak_rss_mb": own,
        "peak_worker_rss_mb": children if workers > 1 else 0.0,
    }


HEADER = (
    "| fidelity | workers | runs | seconds | runs/s | runs per CPU s "
    "| peak RSS parent MB | peak RSS worker MB |\n"
    "| --- | --- | --- | --- | --- | --- | --- | --- |"
)


#: The repository root, from which ``python -m bench.simulate`` runs its workers.
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.simulate", description=__doc__)
    parser.add_argument("--terra-runs", type=int, default=256)
    parser.add_argument("--scm-runs", type=int, default=32)
    parser.add_argument("--one", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one:
        fidelity, runs, workers = args.one
        print(json.dumps(_one(fidelity, int(runs), int(workers))))
        return 0
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(HEADER)
    for fidelity, runs in (("terra", args.terra_runs), ("scm", args.scm_runs)):
        for workers in (1, 2):
            module = "bench.simulate"
            cmd = [sys.executable, "-m", module, "--one", fidelity, str(runs), str(workers)]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout
            r = json.loads(out.strip().splitlines()[-1])
            print(
                f"| {r['fidelity']} | {r['workers']} | {r['runs']} | {r['seconds']:.2f} "
                f"| {r['runs_per_s']:.1f} | {r['runs_per_cpu_s']:.1f} | {r['peak_rss_mb']:.0f} "
                f"| {r['peak_worker_rss_mb']:.0f} |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
