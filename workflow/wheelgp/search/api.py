"""One entry point for every kernel-search method: :func:`search`."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import pandas as pd

from wheelgp.kernels import Base, KernelExpr
from wheelgp.search import compositional, greedy, halving, pc_compare
from wheelgp.search.candidates import candidate_seed, fit_candidate
from wheelgp.search.data import INPUT_TRANSFORMS, SearchData, prepare_data
from wheelgp.search.runner import CandidateRunner, make_logger
from wheelgp.search.selection import criterion_value
from wheelgp.search.settings import resolve_settings
from wheelgp.search.terms import summand, with_white

#: ``run(data, settings, runner, random_state) -> (chosen candidate, kernel, info)``
RunMethod = Callable[[SearchData, dict, CandidateRunner, int], tuple]


@dataclass(frozen=True)
class MethodSpec:
    """A registered search method.

    Attributes
    ----------
    name : str
        the name :func:`search` and the config use.
    defaults : dict
        every setting the method accepts, with its default.
    run : callable
        ``run(data, settings, runner, random_state)`` returning the chosen
        candidate's number, its fitted kernel and a dict of info entries; it
        fits and traces every candidate through ``runner``'s public API.
    criterion : str
        the trace column the runner logs (``bic``/``aic``).
    """

    name: str
    defaults: dict
    run: RunMethod
    criterion: str = "bic"


_SPECS = (
    MethodSpec("halving", halving.DEFAULTS, halving.run),
    MethodSpec("pc_compare", pc_compare.DEFAULTS, pc_compare.run),
    MethodSpec("greedy_bic", greedy.DEFAULTS, partial(greedy.run_backward, criterion="bic")),
    MethodSpec("greedy_aic", greedy.DEFAULTS, partial(greedy.run_backward, criterion="aic"), "aic"),
    MethodSpec(
        "subset_bic",
        # pairs make a round about four times as many fits: fewer rows keep it in budget
        {**greedy.DEFAULTS, "max_subset": 2, "subsample": 300},
        partial(greedy.run_backward, criterion="bic"),
    ),
    MethodSpec(
        "forward_bic",
        {k: v for k, v in greedy.DEFAULTS.items() if k not in ("start_restarts", "max_subset")}
        | {"restarts": 0},
        partial(greedy.run_forward, criterion="bic"),
    ),
    MethodSpec("compositional", compositional.DEFAULTS, compositional.run),
)
_METHODS: dict[str, MethodSpec] = {spec.name: spec for spec in _SPECS}

#: What a search falls back to when no candidate fits: the kernel without a search.
BASIC_KERNEL = with_white([summand("RBF")])

#: The probe of ``input_transform: auto``: the plain SE-ARD GP ``C * RBF(ard) + White``.
TRANSFORM_PROBE = with_white([Base("Constant") * Base("RBF", ard=True)])

#: Method names accepted by :func:`search` (and the pipeline's config).
METHODS: tuple[str, ...] = tuple(_METHODS)

#: Every setting of every method with its default (a fresh copy per access is
#: not needed: :func:`search` never mutates these).
DEFAULT_SETTINGS: dict[str, dict] = {m: dict(spec.defaults) for m, spec in _METHODS.items()}


@dataclass
class SearchResult:
    """The outcome of one search.

    Attributes
    ----------
    kernel : KernelExpr
        The chosen kernel with its fitted hyperparameters (inputs through
        ``transformer``: standardised by ``info["x_mean"]``/``info["x_scale"]``
        or rank-Gauss, ``info["input_transform"]``; target normalised).
    trace : pandas.DataFrame
        One row per candidate (see ``wheelgp.search.runner.TRACE_COLUMNS``);
        all columns are deterministic except ``fit_seconds``.
    info : dict
        method, settings, subsample size and seed, criterion, chosen expression,
        fallback notes, wall seconds. ``fell_back`` is True when the method chose
        nothing and the search took the best candidate that did fit or, failing
        that, the basic kernel (``fallback`` says which and why); the kernel is
        never None.
    """

    kernel: KernelExpr | None
    trace: pd.DataFrame
    info: dict = field(default_factory=dict)
    #: the input transform fitted on the search's subsample (``transform(X)``)
    transformer: object | None = None


def method_settings(method: str, settings: dict | None = None) -> dict:
    """``method``'s defaults overridden by ``settings``, checked (an unknown method or
    setting is an error naming it)."""
    if method not in _METHODS:
        raise ValueError(f"unknown search method {method!r}; known: {', '.join(METHODS)}")
    return resolve_settings(method, _METHODS[method].defaults, settings)


def search(
    method: str,
    X_train,
    y_train,
    X_val,
    y_val,
    settings: dict | None = None,
    random_state: int = 0,
    log=None,
    groups_val=None,
) -> SearchResult:
    """Choose a GP kernel for (X_train, y_train) with ``method``.

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.
    X_train : array-like of shape (n_train, n_features)
    y_train : array-like of shape (n_train,)
    X_val : array-like of shape (n_val, n_features)
    y_val : array-like of shape (n_val,)
        Validation rows score candidates (validation RMSE) and, for halving,
        decide validity; the test set is never seen here.
    settings : dict, optional
        Overrides of ``DEFAULT_SETTINGS[method]``; an unknown key raises
        ValueError naming the key and the method.
    random_state : int
        Seeds the training subsample, halving's half and bootstrap, and every
        optimiser restart: the same inputs give the same trace and kernel.
    log : None, callable or logging.Logger
        Receives one line per candidate (expression, score, seconds).
    groups_val : array-like of shape (n_val,), optional
        A label per validation row: the simulation run it belongs to. Rows of one
        run are correlated, so the compositional search's validation veto clusters
        its paired test by these labels (``wheelgp.evaluate.compare.paired_evidence``); None
        treats the rows as independent.

    Notes
    -----
    The search uses a seeded subsample of ``settings["subsample"]`` training
    rows, transforms X by ``settings["input_transform"]`` fitted on that
    subsample (``standard``: its mean and standard deviation; ``rank_gauss``:
    each column through its empirical CDF to a standard normal; ``auto``: the
    one of the two whose probe, the SE-ARD GP ``C * RBF(ard) + White`` fitted
    on the subsample, has the lower validation NLPD, ties to ``standard``;
    the probes are not candidates, their scores are in
    ``info["input_transform_probe"]``), and fits every GP with
    ``normalize_y=True`` (likelihoods and BIC/AIC are for the normalised
    target; validation RMSE is in the target's units).
    """
    cfg = method_settings(method, settings)
    spec = _METHODS[method]
    t0 = time.perf_counter()
    data, probe = _search_data(
        method, X_train, y_train, X_val, y_val, cfg, random_state, log, groups_val
    )
    with CandidateRunner(method, data, cfg, random_state, log, spec.criterion) as runner:
        chosen, kernel, extra = spec.run(data, cfg, runner, random_state)
        fell_back = chosen is None
        if fell_back:
            chosen, kernel, note = _fall_back(runner, spec.criterion)
            extra = {**extra, "fallback": f"{extra.get('fallback') or 'no kernel chosen'}; {note}"}
            runner.log(f"[{method}] fallback: {extra['fallback']}")
    runner.mark_chosen(chosen)
    trace = runner.trace()
    info = {
        "method": method,
        "settings": cfg,
        "random_state": int(random_state),
        **_data_info(data, probe, random_state),
        "n_candidates": int((trace["status"] != "scored").sum()),
        "n_failed": int((trace["status"] == "failed").sum()),
        "chosen_expression": None if kernel is None else str(kernel),
        "chosen_candidate": None if chosen is None else int(chosen),
        "fallback": None,
        **extra,
        "fell_back": fell_back,
        "wall_seconds": time.perf_counter() - t0,
    }
    if chosen is not None:  # always: a failed search falls back (see _fall_back)
        row = trace.loc[chosen]
        info["chosen_val_rmse"] = float(row["val_rmse"])
        info["chosen_bic"] = float(row["bic"])
        info["chosen_log_marginal_likelihood"] = float(row["log_marginal_likelihood"])
        # the diagonal jitter the chosen kernel needed: evaluation starts from it
        info["chosen_alpha"] = float(row["alpha"])
    runner.log(
        f"[{method}] chose {info['chosen_expression']} after {info['n_candidates']} candidates "
        f"({info['n_failed']} failed) in {info['wall_seconds']:.1f} s"
    )
    return SearchResult(kernel, trace, info, data.transformer)


def _search_data(method, X_train, y_train, X_val, y_val, cfg, random_state, log, groups_val):
    """The search's data (subsample, input transform) and, for ``auto``, the probes."""
    transform = cfg["input_transform"]
    if transform == "auto":
        return choose_transform(
            X_train, y_train, X_val, y_val, cfg, random_state, make_logger(log), method, groups_val
        )
    arrays = (X_train, y_train, X_val, y_val)
    data = prepare_data(*arrays, int(cfg["subsample"]), random_state, transform, groups_val)
    return data, None


def _data_info(data: SearchData, probe, random_state) -> dict:
    """What ``info`` records of the search's data: rows, inputs and their transform."""
    groups = data.val_groups
    return {
        "subsample_seed": int(random_state),
        "n_train_given": int(data.n_train_given),
        "n_train_used": int(data.n),
        "n_val": int(len(data.y_val)),
        "n_val_groups": None if groups is None else int(len(np.unique(groups))),
        "n_features": int(data.n_features),
        "input_transform": data.input_transform,
        "input_transform_probe": probe,
        "x_mean": [float(v) for v in data.x_mean],
        "x_scale": [float(v) for v in data.x_scale],
        "normalize_y": True,
    }


def kernel_record(result: SearchResult) -> dict:
    """What ``kernel.json`` holds: the chosen kernel's JSON, the diagonal jitter it
    needed (``alpha``), the input transform its hyperparameters refer to and, for a
    method that records one (compositional: ``info["path_candidates"]``), its
    ``path``: its fitted ARD atoms and the incumbent of each depth, simplest first,
    each with its own ``alpha``. Evaluation starts from these."""
    record = {
        **result.kernel.to_json(),
        "alpha": result.info["chosen_alpha"],
        "input_transform": result.info["input_transform"],
    }
    candidates = result.info.get("path_candidates")
    if candidates:
        record["path"] = [
            {
                **json.loads(result.trace.loc[c, "kernel_json"]),
                "alpha": float(result.trace.loc[c, "alpha"]),
            }
            for c in candidates
        ]
    return record


def choose_transform(
    X_train,
    y_train,
    X_val,
    y_val,
    cfg: dict,
    random_state: int,
    log=None,
    method: str = "",
    groups_val=None,
) -> tuple[SearchData, dict]:
    """``input_transform: auto``: the transform whose SE-ARD probe predicts validation best.

    Each of :data:`~wheelgp.search.data.INPUT_TRANSFORMS` is fitted on the
    search's subsample, :data:`TRANSFORM_PROBE` is fitted on it from its
    default start (no restarts: two fits of about a second on 600 rows; the
    method's ``max_iter`` and jitter) and scored on the
    validation rows; the lowest validation NLPD wins (ties and failures:
    ``standard``). No test row is involved. Returns ``(data, probe)``: the
    search data under the chosen transform, and ``probe`` mapping each
    transform to its ``val_nlpd``, ``val_rmse``, ``bic``, ``status`` and
    ``fit_seconds``.
    """
    log = log or (lambda line: None)
    probe, prepared = {}, {}
    arrays = (X_train, y_train, X_val, y_val)
    for transform in INPUT_TRANSFORMS:
        data = prepared[transform] = prepare_data(
            *arrays, int(cfg["subsample"]), random_state, transform, groups_val
        )
        res = fit_candidate(
            TRANSFORM_PROBE,
            data.X,
            data.y,
            data.X_val,
            data.y_val,
            restarts=0,
            seed=candidate_seed(random_state, TRANSFORM_PROBE.canonical().key, "transform"),
            max_iter=int(cfg["max_iter"]),
            jitter=list(cfg["jitter"]),
            blas_threads=int(cfg["blas_threads"]),
        )
        row = res.row
        probe[transform] = {
            "val_nlpd": float(row["val_nlpd"]),
            "val_rmse": float(row["val_rmse"]),
            "bic": float(row["bic"]),
            "status": row["status"],
            "fit_seconds": float(row["fit_seconds"]),
        }
        log(
            f"[{method}] input transform probe {transform}: val_nlpd={row['val_nlpd']:.4g} "
            f"val_rmse={row['val_rmse']:.4g} ({row['fit_seconds']:.1f} s) {row['status']}"
        )
    chosen = lowest_transform({t: p["val_nlpd"] for t, p in probe.items()})
    log(f"[{method}] input transform: {chosen} (auto, lowest validation NLPD of the probe)")
    return prepared[chosen], probe


def lowest_transform(scores: dict[str, float]) -> str:
    """The transform with the lowest finite score (validation NLPD); ties go to the
    earlier of :data:`~wheelgp.search.data.INPUT_TRANSFORMS`, and ``standard`` wins
    when none scored."""
    finite = {t: v for t, v in scores.items() if np.isfinite(v)}
    return min(finite, key=lambda t: (finite[t], INPUT_TRANSFORMS.index(t)), default="standard")


def transform_inputs(X, result: SearchResult) -> np.ndarray:
    """Raw inputs in the units of a search's kernel: through its fitted input transform."""
    X = np.asarray(X, dtype=float)
    if result.transformer is None or result.info.get("input_transform", "standard") == "standard":
        return standardise_inputs(X, result.info)
    return result.transformer.transform(X)


def _fall_back(runner: CandidateRunner, criterion: str) -> tuple[int, KernelExpr, str]:
    """When a method chose nothing: the best candidate that did fit, else the basic kernel.

    A search never aborts the study: if no candidate fitted, the basic kernel
    ``C * RBF + White`` is fitted as one more candidate (and returned with its
    starting hyperparameters if even that fails; evaluation refits it anyway).
    """
    fitted = [row for row in runner.rows if row["status"] == "ok"]
    if fitted:
        row = min(fitted, key=lambda r: (criterion_value(r, criterion), r["candidate"]))
        kernel = KernelExpr.from_json(json.loads(row["kernel_json"]))
        return row["candidate"], kernel, f"chose the best candidate that did fit (by {criterion})"
    step = max((int(row["step"]) for row in runner.rows), default=0) + 1
    (result,) = runner.fit([BASIC_KERNEL], step=step)
    note = "no candidate fitted; chose the basic kernel C * RBF + White"
    if result.row["status"] != "ok":
        note += " with its starting hyperparameters (it did not fit either)"
    return result.row["candidate"], result.expr, note


def standardise_inputs(X, info: dict) -> np.ndarray:
    """Apply a search's input standardisation (``info["x_mean"]``, ``info["x_scale"]``).

    Only for a search with the standard transform; a rank-Gauss search's
    units need its fitted transformer (:func:`transform_inputs`).
    """
    if info.get("input_transform", "standard") != "standard":
        raise ValueError(
            f"standardise_inputs: this search used input_transform "
            f"{info['input_transform']!r}; use transform_inputs(X, result)"
        )
    X = np.asarray(X, dtype=float)
    return (X - np.asarray(info["x_mean"])) / np.asarray(info["x_scale"])
