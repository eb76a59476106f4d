"""Is A better than B over runs? The project's one home for by-run comparisons.

Rows of one simulation run are near copies of their neighbours, so the unit of
evidence is the run (the *group*), never the row. Two tools, one per use:

* :func:`paired_evidence`: the mean of per-row (or per-run) paired differences
  with its cluster-robust standard error and a design-effect-discounted sum. A
  quick test, for decisions made many times inside a fit: the compositional
  search's validation veto (:func:`wheelgp.search.compositional.worse_on_validation`),
  and the feature selection's choice among alternatives (per-run CV errors, one value
  per run: :func:`wheelgp.features.select.choose_alternatives`).
* :func:`bootstrap_weights` and :func:`percentile_interval`: the by-run
  bootstrap, whole runs resampled with replacement, every model of a comparison
  on the same run weights. The rule every claim of the project is made by (a
  difference counts only when its 95 % interval excludes zero):
  :class:`wheelgp.evaluate.intervals.RunBootstrap` (the evaluation's tables and
  the final model's ``prefer_simpler``), the multi-fidelity curve
  (:mod:`wheelgp.multifidelity.intervals`) and, with every validation row its
  own run (the thesis's Algorithm 1), halving's RMSE interval
  (:func:`wheelgp.search.halving.bootstrap_rmse_interval`).

On top of the bootstrap, :func:`choose_on_validation` is the one rule that chooses
a final kernel among several from their validation predictions: the lowest
validation criterion, or (``prefer_simpler``) the simplest option the lowest does
not beat (:func:`simplest_not_beaten`). The pipeline's final model
(:func:`wheelgp.evaluate.evaluate.choose_kernel`) and the estimator's path choice
(``KernelSearchRegressor``) both choose by it; each fits and deploys its options.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wheelgp.evaluate.metrics import nlpd, rmse

#: Resamples of the default bootstrap (the Monte-Carlo error of a 2.5 % quantile
#: at 2000 resamples is about 0.4 percentage points of probability).
N_RESAMPLES = 2000
#: Two-sided probability of every interval.
INTERVAL_LEVEL = 0.95
#: Fewest test runs that give an interval (one run has no between-run spread).
MIN_RUNS = 2


def paired_evidence(diff: np.ndarray, groups=None) -> tuple[float, float, float]:
    """``(mean, standard error, effective sum)`` of per-row differences ``diff``.

    Without ``groups``: the sample mean, its standard error ``s / sqrt(n)`` and the
    plain sum. With ``groups`` (a label per row): the standard error is the
    cluster-robust one, ``sqrt(G / (G − 1) · Σ_g (Σ_{i∈g} (d_i − mean))²) / n`` over
    the G groups, and the sum is discounted by Kish's design effect (the ratio of
    the clustered to the independent-rows variance of the mean, at least 1): rows of
    one simulation run are near copies of their neighbours, and counting each as
    independent evidence makes every small difference look decisive. Singleton
    groups give the independent-rows figures exactly; so does a single group
    (one validation run), where there is no spread between groups to measure.
    """
    diff = np.asarray(diff, dtype=float)
    n = len(diff)
    mean = float(diff.mean())
    iid_se = float(diff.std(ddof=1) / np.sqrt(n))
    if groups is None:
        return mean, iid_se, float(diff.sum())
    _, codes = np.unique(np.asarray(groups), return_inverse=True)
    n_groups = int(codes.max()) + 1
    if n_groups < 2:
        return mean, iid_se, float(diff.sum())
    sums = np.bincount(codes, weights=diff - mean, minlength=n_groups)
    se = float(np.sqrt(n_groups / (n_groups - 1) * np.sum(sums**2)) / n)
    design_effect = max(1.0, (se / iid_se) ** 2) if iid_se > 0 else 1.0
    return mean, se, float(diff.sum()) / design_effect


def bootstrap_weights(n_runs: int, n_resamples: int = N_RESAMPLES, seed: int = 0) -> np.ndarray:
    """How often each run is drawn in each resample: ints of shape ``(n_resamples, n_runs)``.

    Each row is a multinomial draw of ``n_runs`` runs with equal probability,
    i.e. ``n_runs`` draws with replacement.
    """
    if n_runs < 1:
        raise ValueError("intervals: no runs to resample")
    rng = np.random.default_rng(seed)
    return rng.multinomial(n_runs, np.full(n_runs, 1.0 / n_runs), size=n_resamples)


def percentile_interval(
    samples: np.ndarray, n_runs: int, level: float = INTERVAL_LEVEL
) -> tuple[float, float]:
    """Percentile interval of bootstrap ``samples`` of ``n_runs`` resampled runs.

    NaN when any sample is NaN (a failed fit) or with fewer than
    :data:`MIN_RUNS` runs (every resample is the same run: a zero-width
    interval would claim a certainty the data do not give).
    """
    samples = np.asarray(samples, dtype=float)
    if n_runs < MIN_RUNS or np.any(np.isnan(samples)):
        return float("nan"), float("nan")
    tail = (1.0 - level) / 2.0
    low, high = np.quantile(samples, [tail, 1.0 - tail])
    return float(low), float(high)


#: The validation criteria :func:`choose_on_validation` chooses by.
CRITERIA = ("validation_rmse", "validation_nlpd")


def lowest(scores: Sequence[float]) -> int:
    """Index of the lowest score (the first of ties; 0 when every score is NaN)."""
    scores = np.asarray(scores, dtype=float)
    return 0 if np.all(np.isnan(scores)) else int(np.nanargmin(scores))


def choose_on_validation(
    predictions: Sequence,
    sizes: Sequence[int],
    y,
    groups=None,
    criterion: str = "validation_rmse",
    prefer_simpler: bool = True,
) -> tuple[int, list[dict]]:
    """The chosen option among several, from their predictions of the validation rows.

    ``predictions``: each option's ``(mean, std)`` of the validation rows ``y``
    (None for a failed option); ``sizes``: their hyperparameter counts; ``groups``:
    the run of each validation row (None: every row its own). The option with the
    lowest ``criterion`` (one of :data:`CRITERIA`) wins, the first of ties (so the
    first option, the caller's own kernel, wins unless another is better, and wins
    when every option failed). With ``prefer_simpler`` and more than one option,
    the option with the fewest hyperparameters that the lowest does not beat wins
    instead (:func:`simplest_not_beaten`).

    Returns ``(index, one trace row per option)``: each row's ``validation_rmse``
    and ``validation_nlpd`` (NaN for a failed option) and, where
    ``prefer_simpler`` decided, ``beaten_by_lowest``.
    """
    if criterion not in CRITERIA:
        raise ValueError(f"criterion must be one of {CRITERIA}, not {criterion!r}")
    if len(predictions) != len(sizes):
        raise ValueError(f"{len(predictions)} predictions for {len(sizes)} option sizes")
    rows = []
    for prediction in predictions:
        if prediction is None:
            rows.append({"validation_rmse": float("nan"), "validation_nlpd": float("nan")})
        else:
            mean, std = prediction
            rows.append({"validation_rmse": rmse(y, mean), "validation_nlpd": nlpd(y, mean, std)})
    index = lowest([row[criterion] for row in rows])
    if prefer_simpler and len(predictions) > 1:
        metric = criterion.removeprefix("validation_")
        index, beaten = simplest_not_beaten(index, predictions, sizes, y, groups, metric)
        for row, flag in zip(rows, beaten, strict=True):
            row["beaten_by_lowest"] = flag
    return index, rows


def simplest_not_beaten(
    best: int, predictions: Sequence, sizes: Sequence[int], y, groups, metric: str
) -> tuple[int, list[bool]]:
    """The option with the fewest hyperparameters that option ``best`` does not beat.

    ``best`` beats an option when the by-run 95 % bootstrap interval of the
    paired difference in ``metric`` (option − best, :class:`RunBootstrap` over
    ``groups``, the validation rows' runs; every row its own run without them)
    lies wholly above zero: the claim rule of every comparison in the project.
    An option the validation rows cannot tell from the best costs the deployed
    model nothing on them, and fewer hyperparameters fitted on a few hundred
    rows are less to get wrong on the rest. With fewer than two validation runs
    the intervals are undefined and nothing is beaten: the simplest option wins.
    Ties in size go to the lower ``metric``, then to the earlier option. A failed
    option (prediction None) is never chosen. Returns ``(index, beaten per option)``.

    The rule of :func:`choose_on_validation` with ``prefer_simpler``.
    """
    from wheelgp.evaluate.intervals import RunBootstrap

    groups = np.arange(len(y)) if groups is None else np.asarray(groups)
    boot = RunBootstrap(y, groups)
    scored = [i for i, p in enumerate(predictions) if p is not None]
    for i in scored:
        boot.add(str(i), *predictions[i])
    beaten = [i != best for i in range(len(predictions))]
    for i in scored:
        if i != best:
            difference = boot.difference(str(i), str(best)).set_index("metric")
            beaten[i] = bool(difference.loc[metric, "low"] > 0)
    level = [i for i in scored if not beaten[i]] or [best]
    points = {i: boot.points[str(i)][metric] for i in scored}
    return min(level, key=lambda i: (sizes[i], points.get(i, np.inf), i)), beaten
