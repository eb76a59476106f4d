"""Simulation cost: seconds per run of each fidelity, and the cost of a curve point.

The simulate job measures its own cost (:class:`SimulationClock`): the CPU
seconds of the job and of its worker processes, divided by the runs
written (simulation and file writing, one core's work per run, so the
number does not depend on how many workers shared it), beside the wall
time. For datasets that are not simulated the config's
``multifidelity.cost_per_run`` gives the seconds per run.

These are timings: they differ between reruns and machines, so they live in
``cost.json`` / ``cost.parquet`` files and never in a result table's
columns. A curve point's cost is ``n_high * c_high`` for the
single-fidelity models and ``n_high * c_high + n_low * c_low`` for the
models that also use the low-fidelity runs.
"""

from __future__ import annotations

import resource
import time
from collections.abc import Mapping

import pandas as pd


def _cpu_seconds() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


class SimulationClock:
    """Started on creation; :meth:`cost` reads the wall and CPU time since then."""

    def __init__(self):
        self._wall, self._cpu = time.perf_counter(), _cpu_seconds()

    def cost(self, fidelity: str, n_runs: int, workers: int) -> dict:
        """JSON-ready cost record of ``n_runs`` runs simulated since creation."""
        wall = time.perf_counter() - self._wall
        cpu = _cpu_seconds() - self._cpu
        return {
            "fidelity": fidelity,
            "runs": int(n_runs),
            "workers": int(workers),
            "wall_seconds": wall,
            "cpu_seconds": cpu,
            "seconds_per_run": cpu / max(int(n_runs), 1),
            "measure": "CPU seconds (job and worker processes) per run written",
        }


def seconds_per_run(name: str, measured: Mapping | None, configured: Mapping) -> float:
    """The cost of one run of dataset ``name``: the config's value if given, else measured."""
    if name in configured:
        return float(configured[name])
    if measured is None:
        raise ValueError(
            f"multifidelity: no cost for dataset {name!r}: set multifidelity.cost_per_run.{name}"
        )
    return float(measured["seconds_per_run"])


def point_costs(per_run: pd.DataFrame, low_seconds: float, high_seconds: float) -> pd.DataFrame:
    """Total simulation seconds of every (model, n_high_runs) point of a curve."""
    points = per_run.groupby(["model", "n_high_runs"], sort=True)["n_low_runs"].first()
    out = points.reset_index()
    out["low_seconds_per_run"] = low_seconds
    out["high_seconds_per_run"] = high_seconds
    out["simulation_seconds"] = out["n_high_runs"] * high_seconds + out["n_low_runs"] * low_seconds
    return out
