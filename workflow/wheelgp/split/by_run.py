"""Split by run: every time step of a run lands in the same set.

Rows of one run are strongly autocorrelated (151 steps of one trajectory),
so a row-wise split would leak the test set into training. The thesis takes
70 % of runs for training, 20 % for validation and 10 % for the test set.

Repeated splits (``split.repeats: K``) draw K such assignments: repeat 0 uses
the configured seed itself, so a study with one repeat is the thesis's single
split, and repeat r > 0 a seed derived from it by :func:`repeat_seed`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from wheelgp.contract import RUN_ID
from wheelgp.errors import WheelgpError

SPLITS = ("train", "validation", "test")


class SplitError(WheelgpError):
    """Too few runs for the split (the message names the dataset where it is known)."""


def split_counts(n_runs: int, fractions: dict[str, float], where: str = "") -> dict[str, int]:
    """Runs per set, exact to the run: largest-remainder rounding, each set >= 1 run.

    ``where`` (a dataset or config key) is named in the error.
    """
    if n_runs < len(SPLITS):
        at = f" {where}:" if where else ""
        raise SplitError(
            f"split:{at} {n_runs} run(s); a {'/'.join(f'{fractions[s]:.0%}' for s in SPLITS)}"
            f" split by run needs at least {len(SPLITS)}"
        )
    quotas = np.array([fractions[s] * n_runs for s in SPLITS])
    counts = np.maximum(np.floor(quotas).astype(int), 1)
    order = np.argsort(-(quotas - np.floor(quotas)), kind="stable")
    i = 0
    while counts.sum() < n_runs:
        counts[order[i % len(SPLITS)]] += 1
        i += 1
    while counts.sum() > n_runs:  # only when the >= 1 floor pushed a small set up
        j = int(np.argmax(np.where(counts > 1, counts - quotas, -np.inf)))
        counts[j] -= 1
    return dict(zip(SPLITS, (int(c) for c in counts), strict=True))


def repeat_seed(seed: int, repeat: int) -> int:
    """The permutation seed of split repeat ``repeat``: ``seed`` itself for repeat 0.

    Repeats r > 0 take the first 32-bit word of ``numpy.random.SeedSequence(seed,
    spawn_key=(r,))``, which numpy documents as stable across versions; the seeds
    of different repeats are therefore distinct and independent of how many
    repeats a study asks for.
    """
    if repeat < 0:
        raise SplitError(f"split: repeat must be >= 0, got {repeat}")
    if repeat == 0:
        return int(seed)
    state = np.random.SeedSequence(int(seed), spawn_key=(int(repeat),)).generate_state(1)
    return int(state[0])


def split_by_run(run_ids, fractions: dict[str, float], seed: int, where: str = "") -> pd.DataFrame:
    """Table ``run_id -> split`` sorted by run id; a seeded permutation of the sorted ids.

    Sorting first makes the assignment independent of file-discovery order.
    """
    ids = np.array(sorted(set(run_ids)), dtype=object)
    counts = split_counts(len(ids), fractions, where)
    permuted = ids[np.random.default_rng(seed).permutation(len(ids))]
    labels = np.repeat(SPLITS, [counts[s] for s in SPLITS])
    table = pd.DataFrame({RUN_ID: permuted, "split": labels})
    return table.sort_values(RUN_ID, kind="stable").reset_index(drop=True)
