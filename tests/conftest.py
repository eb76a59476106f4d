"""Shared fixtures: run files in the data contract, written by the tests themselves."""

# ruff: noqa: E402 (the thread settings come before numpy is imported)

from __future__ import annotations

import os

from wheelgp.threads import one_thread_per_job

# One numerical thread per test process, set before numpy loads its BLAS: pytest runs three
# worker processes on two cores, beside the Snakemake jobs of the end-to-end tests, and BLAS or
# OpenMP threads that wait for a core spin. The workflow does the same for its jobs; a value
# exported in the environment wins.
one_thread_per_job()

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import wheelgp
from wheelgp.contract import (
    HEIGHT_MAP_COLUMNS,
    HEIGHT_MAP_LIST_COLUMN,
    HEIGHT_MAP_SIZE,
    KINEMATIC_COLUMNS,
)

REPO = Path(__file__).resolve().parents[1]
LIBRARY = REPO / "workflow"
if Path(wheelgp.__file__).resolve().parent != LIBRARY / "wheelgp":
    raise pytest.UsageError(
        f"wheelgp is imported from {Path(wheelgp.__file__).parent}, not from this checkout's"
        f" {LIBRARY / 'wheelgp'}: uninstall it (pip uninstall wheelgp) or run pytest here"
    )
# The Snakemake runs of the tests (subprocesses) import it from here too.
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(LIBRARY), *[p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]]
)


def run_frame(rows: int = 151, seed: int = 0) -> tuple[pd.DataFrame, np.ndarray]:
    """Kinematics (18 float columns) and height maps (rows x 4096 float32) of a fake run."""
    rng = np.random.default_rng(seed)
    kinematics = pd.DataFrame(
        rng.normal(size=(rows, len(KINEMATIC_COLUMNS))), columns=KINEMATIC_COLUMNS
    )
    height_map = rng.normal(scale=1e-3, size=(rows, HEIGHT_MAP_SIZE)).astype(np.float32)
    return kinematics, height_map


def write_run(path: Path, kinematics: pd.DataFrame, height_map: np.ndarray) -> Path:
    """Write a run in the layout its suffix implies (CSV: hm_ columns; Parquet: list column)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".csv":
        hm = pd.DataFrame(height_map, columns=HEIGHT_MAP_COLUMNS)
        pd.concat([kinematics, hm], axis=1).to_csv(path, index=False)
    else:
        table = pa.Table.from_pandas(kinematics, preserve_index=False).append_column(
            HEIGHT_MAP_LIST_COLUMN,
            pa.FixedSizeListArray.from_arrays(pa.array(height_map.reshape(-1)), HEIGHT_MAP_SIZE),
        )
        pq.write_table(table, path)
    return path


@pytest.fixture
def run_folder(tmp_path):
    """A folder of 6 valid Parquet runs, run_0000 ... run_0005."""
    folder = tmp_path / "runs"
    for i in range(6):
        write_run(folder / f"run_{i:04d}.parquet", *run_frame(seed=i))
    return folder
