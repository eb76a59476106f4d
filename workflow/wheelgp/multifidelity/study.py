"""The multi-fidelity curve of one (low, high) dataset pair.

For each seed, the high-fidelity training runs are put in a seeded order and
the first ``n`` of them (``n`` in ``high_runs``) train every model: nested
subsets. The low fidelity always gets all of its training runs except the
scenarios of the high-fidelity test runs. Every model is scored on every
high-fidelity test run; the result is a per-run table that
:func:`wheelgp.multifidelity.intervals.curve_table` turns into the curve with
by-run bootstrap intervals.

Models (:data:`MODELS`):

* ``single_gp``: the high-fidelity GP alone, with the high-fidelity search
  kernel (the reference of every difference);
* ``ar1``, ``nargp``: :mod:`wheelgp.multifidelity.models`;
* ``hgb``: the evaluation's tuned gradient-boosted trees
  (:func:`wheelgp.evaluate.peers.fit_peer`: every point of
  ``peers.hgb_grid``, each early-stopped on the high-fidelity validation
  runs, the lowest validation RMSE kept, its predictive std that RMSE) on the
  same high-fidelity runs;
* ``hgb_with_low``: the same, with the low-fidelity GP's prediction as an
  extra input (a tree-based multi-fidelity peer).

GP models are fitted on a seeded subsample of ``train_subsample`` rows of the
chosen runs (exact GPs are cubic in the rows); the trees see every row. No
function here reads a test run before every model of a point is fitted.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from wheelgp.contract import RUN_ID
from wheelgp.evaluate.intervals import run_index, run_sums, statistic_names
from wheelgp.evaluate.metrics import INTERVAL_PROBABILITY
from wheelgp.evaluate.models import design_matrix
from wheelgp.evaluate.peers import fit_peer, predict_peer
from wheelgp.evaluate.settings import resolve_settings
from wheelgp.gp.fit import PROTOCOL, fit_gp, predict_gp, subsample_rows
from wheelgp.gp.runs import RowRuns, take_rows
from wheelgp.multifidelity.intervals import PER_RUN_COLUMNS, SUM_COLUMNS
from wheelgp.multifidelity.models import AR1, NARGP, LowFidelityGP, as_expr, augment
from wheelgp.multifidelity.pairing import (
    PairingError,
    check_paired_runs,
    low_fidelity_runs,
    nested_run_subsets,
    pair_label,
    resolve_sizes,
)

#: Models of the curve, in table order; ``single_gp`` is the reference.
MODELS = ("single_gp", "ar1", "nargp", "hgb", "hgb_with_low")
#: Models that use the low-fidelity runs (their cost includes them).
USES_LOW = ("ar1", "nargp", "hgb_with_low")
#: Defaults of the curve settings (the config's ``multifidelity`` block).
DEFAULT_CURVE_SETTINGS = {
    "models": list(MODELS),
    "high_runs": [5, 10, 20],
    "seeds": 2,
    "seed": 0,
    "train_subsample": 300,
    "nargp_samples": 16,
    "rho": "constant",
    "n_restarts": 0,
    "noise": "white",
}


@dataclass
class Fidelity:
    """One dataset of the pair: its splits (the low fidelity needs ``train`` only),
    feature columns, target, search kernel and the ids of all its runs."""

    name: str
    train: pd.DataFrame
    features: Sequence[str]
    target: str
    kernel: object
    run_ids: Sequence
    validation: pd.DataFrame | None = None
    test: pd.DataFrame | None = None


def per_run_scores(
    run_ids: np.ndarray, y: np.ndarray, mean: np.ndarray, std: np.ndarray
) -> pd.DataFrame:
    """Per test run: rows, sum of squared errors, sum of NLPD terms, rows in the 95 % interval.

    The sums are :func:`wheelgp.evaluate.intervals.run_sums`'; NaN predictions
    (a failed fit) give NaN sums.
    """
    runs, index = run_index(run_ids)
    sums = run_sums(y, mean, std, index, len(runs), (INTERVAL_PROBABILITY,))
    names = statistic_names((INTERVAL_PROBABILITY,))
    frame = pd.DataFrame({RUN_ID: runs})
    for name, column in SUM_COLUMNS.items():
        frame[column] = sums[:, names.index(name)]
    frame["n_rows"] = frame["n_rows"].astype(int)
    return frame


def _low_features_of(high_table: pd.DataFrame, low: Fidelity, high: Fidelity, split: str):
    missing = [c for c in low.features if c not in high_table.columns]
    if missing:
        raise PairingError(
            f"{pair_label(low.name, high.name)}: the low-fidelity GP's input(s) {missing} are "
            f"not columns of the {high.name} {split} split (its features: {list(high.features)})"
        )
    return high_table[list(low.features)].to_numpy(dtype=float)


def _fit_model(name, kernel, s, config, random_state, gp_data, tree_data, validation, peers):
    """Fit model ``name`` of one point: GPs on ``gp_data`` (subsampled rows, ``(X, y, m,
    runs)``, runs the rows' :class:`~wheelgp.gp.runs.RowRuns` for ``noise: run``), trees
    on ``tree_data`` (every row of the runs) tuned on ``validation``, each ``(X, y, m)``.
    ``peers``: the resolved evaluation settings the trees are tuned with."""
    X, y, m, runs = gp_data
    if name == "single_gp":
        return fit_gp(as_expr(kernel), X, y, config, random_state, runs=runs)
    if name == "ar1":
        return AR1(kernel, s["rho"], config, random_state).fit(X, y, m, runs)
    if name == "nargp":
        return NARGP(kernel, s["nargp_samples"], config, random_state).fit(X, y, m, runs)
    (X_all, y_all, m_all), (X_val, y_val, m_val) = tree_data, validation
    if name == "hgb_with_low":
        X_all, X_val = augment(X_all, m_all), augment(X_val, m_val)
    # one OpenMP thread: the stage's job has one core, and HGB's thread pool on a busy
    # machine spins far longer than it computes
    with threadpool_limits(limits=1):
        return fit_peer("hgb", X_all, y_all, X_val, y_val, peers, random_state)


def multifidelity_curve(
    low: Fidelity,
    high: Fidelity,
    settings: Mapping | None = None,
    random_state: int = 0,
    log=None,
    evaluation: Mapping | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, dict]:
    """Fit and score every model at every (seed, number of high-fidelity runs).

    ``settings`` are the curve's (:data:`DEFAULT_CURVE_SETTINGS`); ``evaluation``
    the evaluation stage's settings (``evaluate.settings``), whose ``peers``
    tune the trees exactly as the evaluation's ``hgb`` peer is tuned, on the
    high-fidelity validation runs.

    Steps: the low-fidelity GP (:func:`_fit_low_fidelity`), its prediction on
    every high-fidelity split (:func:`_high_fidelity_arrays`), every model at
    every point (:func:`_score_point`), the tables (:func:`_curve_tables`).

    Returns
    -------
    per_run : DataFrame with :data:`~wheelgp.multifidelity.intervals.PER_RUN_COLUMNS`
        plus ``n_low_runs``; deterministic.
    rho : DataFrame ``seed, n_high_runs, rho, rho_std`` of every AR1 fit.
    timings : DataFrame ``model, n_high_runs, seed, fit_seconds, predict_seconds``.
    fitted : dict, JSON-ready: low-fidelity GP, kernels, run counts.
    """
    s = {**DEFAULT_CURVE_SETTINGS, **(settings or {})}
    unknown = [m for m in s["models"] if m not in MODELS]
    if unknown:
        raise ValueError(f"multifidelity: unknown model(s) {unknown} (known: {', '.join(MODELS)})")
    info = log or (lambda message: None)
    evaluation = resolve_settings(evaluation)
    check_paired_runs(low.name, high.name, low.run_ids, high.run_ids)
    config = replace(PROTOCOL, n_restarts=int(s["n_restarts"]), noise=s["noise"])

    low_fit = _fit_low_fidelity(low, high, s, config, random_state, info)
    arrays = _high_fidelity_arrays(low, high, low_fit.gp, config)
    sizes = resolve_sizes(s["high_runs"], len(set(arrays.train_runs)))
    scores, rho_rows, timing_rows = [], [], []
    for seed in range(int(s["seeds"])):
        subsets = nested_run_subsets(arrays.train_runs, sizes, seed, random_state)
        for size, runs in subsets.items():
            point = _score_point(
                high.kernel, s, config, random_state, evaluation, arrays, runs, size, seed
            )
            scores += point[0]
            rho_rows += point[1]
            timing_rows += point[2]
            info(f"seed {seed}, {size} {high.name} runs: done")
    per_run, rho, timings = _curve_tables(scores, rho_rows, timing_rows, low_fit)
    fitted = {
        "low": low.name,
        "high": high.name,
        "low_kernel": str(low_fit.gp.model.kernel_),
        "high_kernel": str(as_expr(high.kernel)),
        "low_gp": low_fit.gp.model.summary(),
        "n_low_runs": len(low_fit.runs),
        "n_low_rows": low_fit.n_rows,
        "n_high_train_runs": len(set(arrays.train_runs)),
        "high_test_runs": [str(r) for r in low_fit.test_runs],
        "sizes": sizes,
        "settings": s,
        "tree_peers": evaluation["peers"],
    }
    return per_run, rho, timings, fitted


@dataclass
class _LowFit:
    """The low-fidelity GP of a curve, the runs it was fitted on and its cost."""

    gp: LowFidelityGP
    runs: list
    test_runs: list
    n_rows: int
    seconds: float


@dataclass
class _HighArrays:
    """The high-fidelity splits as arrays, each row with the low-fidelity GP's
    prediction (``m_*``; ``v_te``: its variance on the test rows; ``train_rows``: the
    run and step of each training row, for ``noise: run``)."""

    train_rows: RowRuns | None
    train_runs: np.ndarray
    X_tr: np.ndarray
    y_tr: np.ndarray
    m_tr: np.ndarray
    X_val: np.ndarray
    y_val: np.ndarray
    m_val: np.ndarray
    test_ids: np.ndarray
    X_te: np.ndarray
    y_te: np.ndarray
    m_te: np.ndarray
    v_te: np.ndarray


def _fit_low_fidelity(low, high, s, config, random_state, info) -> _LowFit:
    """The low-fidelity GP on a ``train_subsample`` of every low-fidelity training run
    but the scenarios of the high-fidelity test runs."""
    test_runs = sorted(high.test[RUN_ID].unique())
    low_runs = low_fidelity_runs(low.train[RUN_ID].unique(), test_runs)
    low_rows = low.train[low.train[RUN_ID].isin(low_runs)].reset_index(drop=True)
    X_low, y_low = design_matrix(low_rows, low.features, low.target, f"{low.name} train")
    picked = subsample_rows(len(y_low), s["train_subsample"], random_state)
    runs = _row_runs(low_rows, config)
    start = time.perf_counter()
    low_gp = LowFidelityGP.fit(
        low.kernel,
        X_low[picked],
        y_low[picked],
        config,
        random_state,
        take_rows(runs, picked),
    )
    info(f"low fidelity {low.name}: {len(low_runs)} runs, GP on {len(picked)} rows")
    return _LowFit(low_gp, low_runs, test_runs, int(len(picked)), time.perf_counter() - start)


def _row_runs(table: pd.DataFrame, config) -> RowRuns | None:
    """The run and step of every row of ``table`` when the fits model runs (``noise: run``)."""
    return RowRuns.from_frame(table) if config.noise == "run" else None


def _high_fidelity_arrays(low, high, low_gp, config) -> _HighArrays:
    """Every high-fidelity split with the low-fidelity GP's prediction on its rows."""
    splits = {}
    for split in ("train", "validation", "test"):
        table = getattr(high, split)
        X, y = design_matrix(table, high.features, high.target, f"{high.name} {split}")
        mean, var = low_gp.predict(_low_features_of(table, low, high, split))
        splits[split] = (table[RUN_ID].to_numpy(), X, y, mean, var)
    train_runs, X_tr, y_tr, m_tr, _ = splits["train"]
    _, X_val, y_val, m_val, _ = splits["validation"]
    test_ids, X_te, y_te, m_te, v_te = splits["test"]
    return _HighArrays(
        _row_runs(high.train, config),
        train_runs,
        X_tr,
        y_tr,
        m_tr,
        X_val,
        y_val,
        m_val,
        test_ids,
        X_te,
        y_te,
        m_te,
        v_te,
    )


def _score_point(kernel, s, config, random_state, evaluation, a: _HighArrays, runs, size, seed):
    """Every model of one point (the high-fidelity training ``runs``), fitted, then
    scored on the test runs: ``(per-run frames, AR1 rho rows, timing rows)``."""
    rows = np.flatnonzero(np.isin(a.train_runs, runs))
    gp_rows = rows[subsample_rows(len(rows), s["train_subsample"], [random_state, seed])]
    gp_runs = take_rows(a.train_rows, gp_rows)
    gp_data = (a.X_tr[gp_rows], a.y_tr[gp_rows], a.m_tr[gp_rows], gp_runs)
    tree_data = (a.X_tr[rows], a.y_tr[rows], a.m_tr[rows])
    scores, rho_rows, timing_rows = [], [], []
    for name in s["models"]:
        start = time.perf_counter()
        try:
            model = _fit_model(
                name,
                kernel,
                s,
                config,
                random_state,
                gp_data,
                tree_data,
                (a.X_val, a.y_val, a.m_val),
                evaluation,
            )
            status = "ok"
            if name == "single_gp" and not model.ok:
                status = model.status
        except (RuntimeError, np.linalg.LinAlgError, ValueError) as error:
            model, status = None, f"failed: {error}"
        fit_seconds = time.perf_counter() - start
        # the test runs are read only here, after the point's model is fitted
        start = time.perf_counter()
        mean, std = _predict_model(name, model, status, a)
        frame = per_run_scores(a.test_ids, a.y_te, mean, std)
        frame.insert(0, "model", name)
        frame.insert(1, "n_high_runs", size)
        frame.insert(2, "seed", seed)
        frame.insert(4, "status", status)
        scores.append(frame)
        timing_rows.append(
            {
                "model": name,
                "n_high_runs": size,
                "seed": seed,
                "fit_seconds": fit_seconds,
                "predict_seconds": time.perf_counter() - start,
            }
        )
        if name == "ar1" and status == "ok":
            rho, rho_std = model.rho_posterior()
            rho_rows.append(
                {
                    "seed": seed,
                    "n_high_runs": size,
                    "rho": float(rho[0]),
                    "rho_std": float(rho_std[0]),
                }
            )
    return scores, rho_rows, timing_rows


def _predict_model(name, model, status, a: _HighArrays):
    """Model ``name``'s predictive mean and std on the test rows (NaN when it failed)."""
    if status != "ok":
        nan = np.full(len(a.y_te), np.nan)
        return nan, nan
    if name == "single_gp":
        return predict_gp(model, a.X_te)
    if name in ("ar1", "nargp"):
        return model.predict(a.X_te, a.m_te, a.v_te)
    if name == "hgb":
        return predict_peer(model, a.X_te)
    return predict_peer(model, augment(a.X_te, a.m_te))


def _curve_tables(scores, rho_rows, timing_rows, low_fit: _LowFit):
    """The per-run, rho and timing tables of the curve, in table order."""
    per_run = pd.concat(scores, ignore_index=True)[list(PER_RUN_COLUMNS)]
    per_run["n_low_runs"] = np.where(per_run["model"].isin(USES_LOW), len(low_fit.runs), 0)
    order = {m: i for i, m in enumerate(MODELS)}
    per_run = per_run.sort_values(
        ["model", "n_high_runs", "seed", RUN_ID],
        key=lambda c: c.map(order) if c.name == "model" else c,
    ).reset_index(drop=True)
    rho = pd.DataFrame(rho_rows, columns=["seed", "n_high_runs", "rho", "rho_std"])
    timings = pd.DataFrame(timing_rows)
    timings.loc[len(timings)] = {
        "model": "low_fidelity_gp",
        "n_high_runs": 0,
        "seed": -1,
        "fit_seconds": low_fit.seconds,
        "predict_seconds": float("nan"),
    }
    return per_run, rho, timings


def choose_kernel_method(val_rmse: Mapping[str, float]) -> str:
    """The search method whose chosen kernel has the lowest validation RMSE
    (``info.json``'s ``chosen_val_rmse``); ties go to the first name in order."""
    scored = {m: float(v) for m, v in val_rmse.items() if v is not None and np.isfinite(v)}
    if not scored:
        raise ValueError(f"multifidelity: no search method has a validation RMSE ({val_rmse})")
    return min(sorted(scored), key=lambda m: scored[m])
