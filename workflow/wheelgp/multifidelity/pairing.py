"""Paired datasets: checks that two fidelities simulate the same scenarios, and the run subsets.

Run ``i`` of a low- and a high-fidelity dataset describe the same scenario
(slope, control, soil, terrain) when both come from the same scenario seed:
the multi-fidelity models rely on it only through the split (no run of the
high-fidelity test set may be seen, in either fidelity, in fitting), but a
pair that does not match is almost certainly a configuration mistake, so it
is refused.

* :func:`check_pair_config`: what the configuration alone decides (simulated
  datasets: scenario seed, soil mode, run length, run counts), at parse time;
* :func:`check_paired_runs`: what the data decide (every high-fidelity run id
  has a low-fidelity run of the same id), when the tables are read;
* :func:`low_fidelity_runs`: the low-fidelity training runs, high-fidelity
  test runs removed;
* :func:`nested_run_subsets`: seeded nested subsets of the high-fidelity
  training runs (the x axis of the curve).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np


class PairingError(ValueError):
    """Two datasets configured as a fidelity pair do not describe the same runs."""


def pair_label(low: str, high: str) -> str:
    return f"multifidelity pair (low: {low}, high: {high})"


def check_pair_config(low: str, high: str, datasets: Mapping) -> None:
    """Refuse a pair whose configuration already shows that the runs are not paired.

    Both simulated: the same scenario ``seed``, ``soil_mode`` and ``steps``,
    and at least as many low- as high-fidelity runs (run ids ``run_0000`` ..
    of the high-fidelity dataset must exist in the low-fidelity one). Other
    sources are checked on their tables (:func:`check_paired_runs`).

    Raises
    ------
    PairingError
        naming both datasets and the mismatch.
    """
    label = pair_label(low, high)
    for name in (low, high):
        if name not in datasets:
            known = ", ".join(sorted(datasets))
            raise PairingError(f"{label}: no dataset {name!r} (datasets: {known})")
    if low == high:
        raise PairingError(f"{label}: the low and high fidelity are the same dataset")
    lo, hi = datasets[low].get("simulate"), datasets[high].get("simulate")
    if lo is None or hi is None:
        return
    for key in ("seed", "soil_mode", "steps"):
        if key in lo and key in hi and lo[key] != hi[key]:
            raise PairingError(
                f"{label}: runs are not paired: datasets.{low}.simulate.{key} = {lo[key]!r} but "
                f"datasets.{high}.simulate.{key} = {hi[key]!r} (paired runs share the scenario)"
            )
    if lo.get("fidelity") == hi.get("fidelity"):
        raise PairingError(f"{label}: both datasets simulate the {lo.get('fidelity')!r} fidelity")
    if "runs" in lo and "runs" in hi and hi["runs"] > lo["runs"]:
        raise PairingError(
            f"{label}: runs are not paired: {high} has {hi['runs']} runs but {low} only "
            f"{lo['runs']} (every high-fidelity run needs the low-fidelity run of the same id)"
        )


def check_paired_runs(low: str, high: str, low_runs: Sequence, high_runs: Sequence) -> None:
    """Refuse a pair unless every high-fidelity run id is also a low-fidelity run id."""
    missing = sorted(set(high_runs) - set(low_runs))
    if missing:
        shown = ", ".join(str(r) for r in missing[:5])
        more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
        raise PairingError(
            f"{pair_label(low, high)}: runs are not paired: {len(missing)} run id(s) of {high} "
            f"have no run in {low}: {shown}{more}"
        )


def low_fidelity_runs(low_train_runs: Sequence, high_test_runs: Sequence) -> list:
    """The low-fidelity training runs that may be fitted on: its own training
    runs minus the scenarios of the high-fidelity test runs (a test scenario
    is seen in neither fidelity)."""
    held_out = set(high_test_runs)
    return sorted(r for r in set(low_train_runs) if r not in held_out)


def resolve_sizes(high_runs: Sequence, n_available: int) -> list[int]:
    """Subset sizes from the config list: integers capped at ``n_available``,
    ``"all"`` = every training run; sorted, duplicates removed."""
    sizes = set()
    for value in high_runs:
        sizes.add(n_available if value == "all" else min(int(value), n_available))
    return sorted(sizes)


def nested_run_subsets(
    run_ids: Sequence, sizes: Sequence[int], seed: int, random_state: int = 0
) -> dict[int, list]:
    """``{size: runs}``: the first ``size`` runs of one seeded permutation, so
    that the subsets of one seed are nested (5 runs ⊂ 10 runs ⊂ ...)."""
    ids = np.array(sorted(set(run_ids)), dtype=object)
    order = ids[np.random.default_rng([int(random_state), int(seed)]).permutation(len(ids))]
    return {int(n): sorted(order[: int(n)].tolist()) for n in sizes}
