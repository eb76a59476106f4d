"""Batch simulation and raw-run files in the ingest contract (docs/architecture.md section 3).

``simulate_runs`` returns results in memory; ``write_dataset`` writes one
file per run, ``run_0000.parquet`` ..., each atomically. Runs are simulated
in batches (vectorised over the runs of a batch); with ``workers > 1``
batches go to worker processes, each pinned to one BLAS thread. Every run
depends only on ``(seed, run id, soil_mode, fidelity, n_steps)``, never on
the batching or the number of workers.
"""

from __future__ import annotations

import logging
import multiprocessing
import re
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from wheelgp.contract import (
    DEFAULT_ROWS_PER_RUN,
    HEIGHT_MAP_COLUMNS,
    HEIGHT_MAP_LIST_COLUMN,
    HEIGHT_MAP_SIZE,
    KINEMATIC_COLUMNS,
)
from wheelgp.io import atomic_path, write_csv
from wheelgp.simulate.scenario import SOIL_MODES, TESTBED, Scenarios, sample_scenarios
from wheelgp.simulate.scm import simulate_scm
from wheelgp.simulate.terra import simulate_terra
from wheelgp.simulate.trajectory import kinematics_array, terrain_height_maps

FIDELITIES = ("terra", "scm")
FORMATS = ("parquet", "csv")
#: Runs per vectorised batch: large for the cheap one-point model, small for
#: the grid model so that a batch's node arrays stay in cache.
BATCH_SIZE = {"terra": 128, "scm": 16}
MAX_STEPS = 301
_RUN_FILE = re.compile(r"run_\d{4,}\.(parquet|csv)")

logger = logging.getLogger(__name__)


@dataclass
class SimulationResult:
    """Runs simulated in memory.

    ``kinematics``: ``(n_runs, n_steps, 18)`` float64 in ``KINEMATIC_COLUMNS``
    order; ``height_maps``: ``(n_runs, n_steps, 4096)`` float32 or ``None`` when
    not requested; ``scenarios``: the drawn :class:`Scenarios` (terrain included);
    ``wheel_x``: absolute wheel position along the strip, ``(n_runs, n_steps)``.
    """

    fidelity: str
    seed: int
    soil_mode: str
    run_ids: np.ndarray
    kinematics: np.ndarray
    height_maps: np.ndarray | None
    scenarios: Scenarios
    wheel_x: np.ndarray

    def height_map(self, index: int) -> np.ndarray:
        """The ``(n_steps, 4096)`` float32 surfaces of the ``index``-th run.

        TerRA-like surfaces are the undeformed terrain, so they can be cut out
        of the strip on demand when ``height_maps`` was not kept.
        """
        if self.height_maps is not None:
            return self.height_maps[index]
        if self.fidelity != "terra":
            raise ValueError("simulate: SCM-like height maps exist only if kept (height_maps=True)")
        return terrain_height_maps(self.scenarios.terrain[index], self.wheel_x[index])

    def frame(self, index: int) -> pd.DataFrame:
        """The kinematic columns of the ``index``-th run as a DataFrame."""
        return pd.DataFrame(self.kinematics[index], columns=list(KINEMATIC_COLUMNS))

    def table(self) -> pd.DataFrame:
        """All runs' kinematic rows stacked, with ``run_id`` and ``step`` columns first."""
        n_runs, n_steps, _ = self.kinematics.shape
        df = pd.DataFrame(
            self.kinematics.reshape(-1, len(KINEMATIC_COLUMNS)), columns=KINEMATIC_COLUMNS
        )
        df.insert(0, "step", np.tile(np.arange(n_steps), n_runs))
        df.insert(0, "run_id", np.repeat(self.run_ids, n_steps))
        return df


def _check(fidelity: str, soil_mode: str, n_steps: int) -> None:
    if fidelity not in FIDELITIES:
        raise ValueError(f"simulate: fidelity {fidelity!r} is not one of {FIDELITIES}")
    if soil_mode not in SOIL_MODES:
        raise ValueError(f"simulate: soil_mode {soil_mode!r} is not one of {SOIL_MODES}")
    if not 2 <= int(n_steps) <= MAX_STEPS:
        raise ValueError(
            f"simulate: n_steps must be in [2, {MAX_STEPS}], got {n_steps} "
            "(the 0.75 m terrain strip holds about 1 s of travel at full speed)"
        )


def simulate_batch(
    fidelity: str,
    seed: int,
    run_ids: Sequence[int],
    soil_mode: str = "narrow",
    n_steps: int = DEFAULT_ROWS_PER_RUN,
    height_maps: bool = True,
) -> SimulationResult:
    """Simulate ``run_ids`` in one vectorised batch."""
    _check(fidelity, soil_mode, n_steps)
    scen = sample_scenarios(seed, run_ids, soil_mode)
    duration = (n_steps - 1) * TESTBED.dt_out
    if fidelity == "terra":
        traj = simulate_terra(scen, n_steps)
        maps = None
        if height_maps:
            maps = np.stack(
                [terrain_height_maps(scen.terrain[i], traj.x[i]) for i in range(len(scen))]
            )
    else:
        traj = simulate_scm(scen, n_steps)
        maps = traj.height_maps if height_maps else None
    return SimulationResult(
        fidelity=fidelity,
        seed=int(seed),
        soil_mode=soil_mode,
        run_ids=np.asarray(run_ids, dtype=np.int64),
        kinematics=kinematics_array(traj, scen, TESTBED, duration),
        height_maps=maps,
        scenarios=scen,
        wheel_x=traj.x,
    )


def batch_count(fidelity: str, n_runs: int) -> int:
    """Batches :func:`write_dataset` splits ``n_runs`` runs of ``fidelity`` into: more
    worker processes than this would have nothing to do."""
    return len(_batches(range(int(n_runs)), BATCH_SIZE[fidelity]))


def _batches(run_ids: Sequence[int], size: int) -> list[list[int]]:
    ids = [int(i) for i in run_ids]
    return [ids[k : k + size] for k in range(0, len(ids), size)]


def _pool(workers: int) -> ProcessPoolExecutor:
    # fork, not spawn: a spawned child re-executes the parent's main script,
    # which for a Snakemake `script:` job would rerun the whole job.
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_pin_blas)


def _pin_blas() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def _concat(results: list[SimulationResult]) -> SimulationResult:
    first = results[0]
    scen_fields = {}
    for name in first.scenarios.__dataclass_fields__:
        values = [getattr(r.scenarios, name) for r in results]
        if name == "soil_mode":
            scen_fields[name] = values[0]
        elif name == "terrain_parameters":
            scen_fields[name] = [p for v in values for p in v]
        else:
            scen_fields[name] = np.concatenate(values)
    maps = None
    if first.height_maps is not None:
        maps = np.concatenate([r.height_maps for r in results])
    return SimulationResult(
        fidelity=first.fidelity,
        seed=first.seed,
        soil_mode=first.soil_mode,
        run_ids=np.concatenate([r.run_ids for r in results]),
        kinematics=np.concatenate([r.kinematics for r in results]),
        height_maps=maps,
        scenarios=Scenarios(**scen_fields),
        wheel_x=np.concatenate([r.wheel_x for r in results]),
    )


def simulate_runs(
    *,
    fidelity: str,
    seed: int,
    n_runs: int | None = None,
    run_ids: Sequence[int] | None = None,
    soil_mode: str = "narrow",
    n_steps: int = DEFAULT_ROWS_PER_RUN,
    height_maps: bool = True,
    workers: int = 1,
    batch_size: int | None = None,
) -> SimulationResult:
    """Simulate runs ``0 .. n_runs - 1`` (or the given ``run_ids``) in memory.

    Parameters
    ----------
    fidelity : {"terra", "scm"}
    seed : int
        Study seed; run ``i``'s scenario is a function of ``(seed, i, soil_mode)``.
    height_maps : bool
        Also return the ``(n_runs, n_steps, 4096)`` float32 surfaces
        (~2.5 MB per run).
    workers : int
        Worker processes for the batches (1: in this process).
    """
    if run_ids is None:
        if n_runs is None or int(n_runs) < 1:
            raise ValueError(f"simulate: n_runs must be >= 1, got {n_runs}")
        run_ids = range(int(n_runs))
    _check(fidelity, soil_mode, n_steps)
    batches = _batches(run_ids, batch_size or BATCH_SIZE[fidelity])
    args = [(fidelity, seed, ids, soil_mode, n_steps, height_maps) for ids in batches]
    if workers > 1 and len(batches) > 1:
        with _pool(min(workers, len(batches))) as pool:
            results = list(pool.map(simulate_batch, *zip(*args, strict=True)))
    else:
        results = [simulate_batch(*a) for a in args]
    return _concat(results)


def run_file_name(run_id: int, fmt: str = "parquet") -> str:
    """``run_0042.parquet``: the run id is the file stem."""
    return f"run_{int(run_id):04d}.{fmt}"


def run_table(kinematics: np.ndarray, height_map: np.ndarray) -> pa.Table:
    """Arrow table of one run: 18 float64 columns and a 4096-float32 fixed-size list."""
    columns = {name: pa.array(kinematics[:, j]) for j, name in enumerate(KINEMATIC_COLUMNS)}
    values = pa.array(np.ascontiguousarray(height_map, dtype=np.float32).ravel())
    columns[HEIGHT_MAP_LIST_COLUMN] = pa.FixedSizeListArray.from_arrays(values, HEIGHT_MAP_SIZE)
    return pa.table(columns)


def write_run(path: Path, kinematics: np.ndarray, height_map: np.ndarray, fmt: str) -> None:
    """Write one run file atomically (a killed writer leaves no complete-looking file)."""
    if fmt == "parquet":
        table = run_table(kinematics, height_map)
        with atomic_path(path) as tmp:
            # Dictionary encoding of 600k distinct floats costs 3x the write time for nothing.
            pq.write_table(table, tmp, use_dictionary=False)
    elif fmt == "csv":
        df = pd.concat(
            [
                pd.DataFrame(kinematics, columns=list(KINEMATIC_COLUMNS)),
                pd.DataFrame(height_map.astype(np.float32), columns=list(HEIGHT_MAP_COLUMNS)),
            ],
            axis=1,
        )
        write_csv(df, path)
    else:
        raise ValueError(f"simulate: format {fmt!r} is not one of {FORMATS}")


def _simulate_and_write(
    out_dir: Path,
    fidelity: str,
    seed: int,
    run_ids: list[int],
    soil_mode: str,
    n_steps: int,
    fmt: str,
) -> list[Path]:
    # TerRA-like maps are cut out run by run: a 128-run batch of them would take 300 MB.
    keep = fidelity != "terra"
    result = simulate_batch(fidelity, seed, run_ids, soil_mode, n_steps, height_maps=keep)
    paths = []
    for i, run_id in enumerate(result.run_ids):
        path = out_dir / run_file_name(run_id, fmt)
        write_run(path, result.kinematics[i], result.height_map(i), fmt)
        paths.append(path)
    return paths


def _logger(log) -> Callable[[str], None]:
    if log is None:
        return logger.info
    if hasattr(log, "info"):
        return log.info
    return log


def write_dataset(
    out_dir,
    *,
    fidelity: str,
    n_runs: int,
    seed: int,
    soil_mode: str = "narrow",
    fmt: str = "parquet",
    n_steps: int = DEFAULT_ROWS_PER_RUN,
    workers: int = 1,
    log=None,
) -> list[Path]:
    """Simulate ``n_runs`` runs and write ``out_dir/run_{i:04d}.{fmt}``.

    Parquet files hold the 18 kinematic columns (float64, contract order) and
    one ``height_map`` column of 4096 float32 per row; CSV files hold the 18
    columns and ``hm_0000 .. hm_4095``. Run files of an earlier, larger study
    left in ``out_dir`` are removed so that a folder glob sees this dataset
    only. ``log`` is a ``logging.Logger`` or a callable taking a string.
    Returns the written paths in run order.
    """
    _check(fidelity, soil_mode, n_steps)
    if fmt not in FORMATS:
        raise ValueError(f"simulate: format {fmt!r} is not one of {FORMATS}")
    if int(n_runs) < 1:
        raise ValueError(f"simulate: n_runs must be >= 1, got {n_runs}")
    if int(workers) < 1:
        raise ValueError(f"simulate: workers must be >= 1, got {workers}")
    info = _logger(log)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    wanted = {run_file_name(i, fmt) for i in range(int(n_runs))}
    for stale in sorted(out_dir.iterdir()):
        if _RUN_FILE.fullmatch(stale.name) and stale.name not in wanted:
            info(f"simulate: removing stale run file {stale}")
            stale.unlink()
    batches = _batches(range(int(n_runs)), BATCH_SIZE[fidelity])
    info(
        f"simulate: {n_runs} {fidelity} runs, seed {seed}, soil {soil_mode}, {n_steps} rows, "
        f"{len(batches)} batches on {workers} worker(s) -> {out_dir}"
    )
    args = [(out_dir, fidelity, int(seed), ids, soil_mode, int(n_steps), fmt) for ids in batches]
    paths: list[Path] = []
    if workers > 1 and len(batches) > 1:
        with _pool(min(int(workers), len(batches))) as pool:
            for done in pool.map(_simulate_and_write, *zip(*args, strict=True)):
                paths.extend(done)
                info(f"simulate: wrote {len(paths)}/{n_runs}")
    else:
        for a in args:
            paths.extend(_simulate_and_write(*a))
            info(f"simulate: wrote {len(paths)}/{n_runs}")
    return paths
