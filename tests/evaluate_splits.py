"""Small synthetic train/validation/test splits for the evaluation tests (not a test module)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from threadpoolctl import threadpool_limits

FEATURES = ["velocity_x", "gravity_x", "coordinate_z"]
TARGET = "force_x"


def split_frame(n: int, seed: int, noise: float = 0.1) -> pd.DataFrame:
    """``force_x = 2 sin(velocity_x) + gravity_x + noise``; coordinate_z is irrelevant."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, len(FEATURES)))
    frame = pd.DataFrame(X, columns=FEATURES)
    frame[TARGET] = 2.0 * np.sin(X[:, 0]) + X[:, 1] + noise * rng.normal(size=n)
    frame.insert(0, "step", np.arange(n) % 10)
    frame.insert(0, "run_id", [f"run_{i // 10:04d}" for i in range(n)])
    return frame


def splits(n_train: int = 120, n_validation: int = 60, n_test: int = 50):
    return split_frame(n_train, 1), split_frame(n_validation, 2), split_frame(n_test, 3)


#: Settings that keep every GP fit in the tests to a few milliseconds.
FAST_SETTINGS = {
    "train_subsample": 60,
    "tuning": {"n_restarts": [0, 1], "noise_floor": [None, 1e-2]},
    "learning_curve": {"sizes": [10, 30, 60], "seeds": 2},
    "peers": {"hgb_max_iter": 30},
}


@pytest.fixture(scope="module", autouse=True)
def one_blas_thread():
    """Tiny GP fits (BLAS) and boosted trees (OpenMP) with two threads on a busy 2-core
    machine run up to 30x slower (spinning threads); the pipeline's evaluation jobs run with
    one thread, and so do these tests."""
    with threadpool_limits(limits=1):
        yield
