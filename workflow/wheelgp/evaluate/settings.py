"""Settings of the evaluation stage: defaults, validation, merging.

The config's ``evaluation:`` block is merged over
:data:`DEFAULT_EVALUATION_SETTINGS`; a key that is not listed there is an
error naming the key, so a typo never falls back to a silent default.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping

from wheelgp.gp.runs import NOISE_MODELS

#: Defaults of every evaluation setting.
#:
#: ``train_subsample``
#:     rows of the training split each GP model (basic, found, final) is fitted
#:     on, drawn once with the evaluation seed; GP cost is cubic in this number.
#:     ``None`` uses every training row. The draw is
#:     :func:`wheelgp.gp.fit.subsample_rows`, the search's own, so with the same
#:     size and seed both use the same rows: true for halving and pc_compare
#:     (``subsample`` 600); the greedy methods search on 400 rows, subset_bic
#:     on 300 and compositional on 250, and their kernels are refitted here on
#:     a different, larger draw (docs/search.md, section 2).
#: ``noise``
#:     the residual model of every evaluation GP fit (basic, found, final, the
#:     SE-ARD peer, the inputs comparison, the learning curves), exact and
#:     sparse: ``"white"`` (default), white noise only, the thesis's models, or
#:     ``"run"``, white noise plus the run term of :mod:`wheelgp.gp.runs` (a
#:     per-run offset and a within-run Ornstein-Uhlenbeck drift in the time
#:     step, fitted with the kernel; a new run's predictions carry its prior
#:     variance). White stays the default because the validation runs say so:
#:     on the default study's split the run term drives the fitted white noise
#:     to its lower bound and the sparse GP on every training row that the
#:     study deploys is worse with it on both datasets (docs/run_term.md).
#: ``predict_chunk``
#:     test/validation rows predicted per call (bounds the n_chunk x n_train
#:     cross-covariance in memory).
#: ``validation_subsample``
#:     validation rows that score each tuning candidate (``None``: all).
#: ``criterion``
#:     how the final model's tuning candidate is chosen on the validation split:
#:     ``"validation_rmse"`` or ``"validation_nlpd"`` (lowest wins).
#: ``length_scale_floor``
#:     lower bound of every RBF, Matern and rational-quadratic length scale of
#:     every evaluation GP fit (basic, found, final, the SE-ARD peer, the inputs
#:     comparison, and through the final model's options the learning curves),
#:     in units of the scaled inputs; ``None`` (default): the kernels' own
#:     bounds. On run-structured data a length scale far below the spread
#:     between runs lets ML-II follow each run's own rows (docs/derived_inputs.md,
#:     "Where the SCM-like fit collapses"). Every tuning candidate keeps it.
#: ``basic_ard``
#:     ``False``: the basic kernel ``C * RBF + White`` has one length scale, as
#:     a user would write it; ``True``: one per input dimension.
#: ``tuning``
#:     the final model's search space. Each list holds the values tried for one
#:     fitting option; the *found* model's protocol (0 restarts, the kernel's
#:     own noise bounds, standard scaling, normalised target) is always the
#:     first candidate. ``search: "one_at_a_time"`` varies one option at a time
#:     from that protocol (1 + sum of the extra values candidates);
#:     ``search: "grid"`` tries the full product.
#:
#:     * ``n_restarts``: optimizer restarts from random log-uniform draws
#:       inside the hyperparameter bounds (the best marginal likelihood wins);
#:     * ``noise_floor``: lower bound of every ``WhiteKernel`` noise level, in
#:       units of the standardised target's variance (``None``: the kernel's
#:       own bound). A floor stops the model from interpolating noise, which
#:       is what ruins NLPD and coverage;
#:     * ``input_scaling``: ``"standard"`` (training mean/std), ``"robust"``
#:       (median/IQR), ``"rank_gauss"`` (each input through its training-row
#:       CDF to a standard normal: slip and other sharply nonlinear derived
#:       inputs) or ``"none"``;
#:     * ``normalize_y``: standardise the target before fitting;
#:     * ``search_path``: ``true``: before the options, the final model's *kernel*
#:       is chosen on the validation split among the method's kernel and the
#:       others its search records (``kernel.json``'s ``path``: the
#:       compositional search's SE-ARD and Matern-ARD atoms and its best
#:       kernel at each depth; the thesis methods record none), each fitted
#:       with the found model's protocol. The search
#:       chose on a few hundred rows; the deployed model has every row, and a
#:       structure that helped the few (a second, short-scale term) can lose
#:       there. ``false``: the method's kernel only;
#:     * ``prefer_simpler``: ``true``: of those kernels, the one with the
#:       fewest hyperparameters whose validation ``criterion`` the lowest
#:       does not beat (the by-run 95 % interval of their difference includes
#:       zero), the rule every comparison in the project claims by; the
#:       lowest needs the validation runs' support to add structure.
#:       ``false``: the lowest criterion.
#:
#:     Every candidate is scored as it is deployed: with more training rows
#:     than ``sparse.exact_row_limit``, as the sparse GP on every row that its
#:     exact fit becomes.
#: ``learning_curve``
#:     ``sizes`` of the nested training subsets fitted by exact GPs (capped at
#:     the training rows) and the number of ``seeds`` (independent subset
#:     orders). When the training split has more rows than
#:     ``sparse.exact_row_limit``, the curve goes on with sparse GPs at
#:     ``sparse_sizes`` (those below the training rows) and at every training
#:     row, for the first seed (a sparse point costs seconds, not
#:     milliseconds).
#: ``sparse``
#:     sparse GPs (SGPR, :mod:`wheelgp.sparse`) where exact ones cannot go.
#:     ``exact_row_limit``: with more training rows than this, the basic,
#:     found and final models are refitted on *every* training row as sparse
#:     GPs, started from the exact fits on ``train_subsample`` rows (which
#:     stay in the results as ``basic_exact`` ...); ``null`` never does.
#:     ``inducing``: m, the number of inducing inputs; ``init``: how they are
#:     chosen (``greedy_variance``, ``kmeans`` or ``random``, seeded);
#:     ``optimize_inducing``: also optimise them (m x d more parameters);
#:     ``max_iter``: L-BFGS-B iterations of the bound from that start (each
#:     costs about 1.2 bound evaluations of O(n m^2)). The default 0 keeps the
#:     exact fit's hyperparameters (and input scaling) and adds every row to
#:     the posterior: rows of one run are strongly correlated, and on the
#:     default study's TerRA-/SCM-like splits 10 iterations of ML-II on all
#:     rows raised the bound but worsened test RMSE in 4 of 4 cases (e.g.
#:     TerRA-like, C*RBF(ard)+DotProduct+White, m=256: RMSE 4.46 with 0
#:     iterations, 6.34 with 10; exact on 600 rows 4.61) at 16 more bound
#:     evaluations. ``jitter``: relative jitter on K_mm.
#: ``peers``
#:     the non-GP regressors and the plain GP of the comparison table, each
#:     chosen on the validation split the way the final GP is:
#:     gradient-boosted trees (``hgb_max_iter`` boosting iterations at most,
#:     early-stopped on the validation runs after ``hgb_n_iter_no_change``
#:     iterations without improvement; every combination of the
#:     ``hgb_grid`` lists of ``HistGradientBoostingRegressor`` arguments is
#:     tried and the lowest validation RMSE kept), a ridge regression with
#:     ``alpha`` chosen from ``ridge_alphas`` the same way, the plain SE-ARD
#:     GP ``C * RBF(ARD) + White`` with ``se_ard_restarts`` optimizer
#:     restarts on the GP models' training subsample, and whether trees and
#:     ridge are also fitted on that subsample (``on_subsample``) for a
#:     comparison at equal size.
DEFAULT_EVALUATION_SETTINGS: dict = {
    "train_subsample": 600,
    "predict_chunk": 2000,
    "validation_subsample": None,
    "criterion": "validation_rmse",
    "basic_ard": False,
    "length_scale_floor": None,
    "noise": "white",
    "tuning": {
        "search": "one_at_a_time",
        "n_restarts": [0, 1],
        "noise_floor": [None, 1e-3],
        "input_scaling": ["standard", "rank_gauss"],
        "normalize_y": [True],
        "search_path": True,
        "prefer_simpler": True,
    },
    "learning_curve": {
        "sizes": [20, 50, 100, 200, 400],
        "seeds": 3,
        "sparse_sizes": [2000, 5000],
    },
    "sparse": {
        "exact_row_limit": 2000,
        "inducing": 256,
        "init": "greedy_variance",
        "optimize_inducing": False,
        "max_iter": 0,
        "jitter": 1e-6,
    },
    "peers": {
        "hgb_max_iter": 500,
        "hgb_n_iter_no_change": 10,
        "hgb_grid": {
            "learning_rate": [0.05, 0.1],
            "max_leaf_nodes": [15, 31, 63],
            "min_samples_leaf": [20, 100],
        },
        "ridge_alphas": [0.1, 1.0, 10.0, 100.0],
        "se_ard_restarts": 2,
        "on_subsample": True,
    },
}

#: ``HistGradientBoostingRegressor`` arguments ``peers.hgb_grid`` may vary.
HGB_GRID_KEYS = (
    "learning_rate",
    "max_leaf_nodes",
    "min_samples_leaf",
    "max_depth",
    "l2_regularization",
    "max_features",
)

CRITERIA = ("validation_rmse", "validation_nlpd")
TUNING_SEARCHES = ("one_at_a_time", "grid")
INPUT_SCALINGS = ("standard", "robust", "rank_gauss", "none")
#: ``wheelgp.sparse.INDUCING_INITS``, repeated so that config checks need no sklearn import.
SPARSE_INITS = ("greedy_variance", "kmeans", "random")


#: Settings whose mapping replaces the default as a whole (a grid names its own axes).
WHOLE_MAPPINGS = ("hgb_grid",)


def _merge(defaults: Mapping, given: Mapping, where: str) -> dict:
    merged = copy.deepcopy(dict(defaults))
    for key, value in given.items():
        if key not in defaults:
            known = ", ".join(sorted(defaults))
            raise ValueError(f"evaluation settings: unknown key '{where}{key}' (known: {known})")
        if isinstance(defaults[key], Mapping) and key not in WHOLE_MAPPINGS:
            if not isinstance(value, Mapping):
                raise ValueError(f"evaluation settings: '{where}{key}' must be a mapping")
            merged[key] = _merge(defaults[key], value, f"{where}{key}.")
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def _fail(name: str, expected: str, value) -> None:
    raise ValueError(f"evaluation settings: '{name}' must be {expected}, got {value!r}")


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _is_positive_or_none(value) -> bool:
    return value is None or (_is_number(value) and value > 0)


def _positive_int_or_none(value, name: str) -> None:
    if value is not None and not (_is_int(value) and value >= 1):
        _fail(name, "a positive integer or null", value)


def _positive_int(value, name: str) -> None:
    if not (_is_int(value) and value >= 1):
        _fail(name, "a positive integer", value)


def _boolean(value, name: str) -> None:
    if not isinstance(value, bool):
        _fail(name, "true or false", value)


def _nonempty_list(value, name: str) -> list:
    if not isinstance(value, list | tuple) or len(value) == 0:
        _fail(name, "a non-empty list", value)
    return list(value)


def resolve_settings(settings: Mapping | None = None) -> dict:
    """Merge ``settings`` over the defaults and check every value.

    Raises
    ------
    ValueError
        naming the offending key for an unknown key or an invalid value.
    """
    s = _merge(DEFAULT_EVALUATION_SETTINGS, settings or {}, "")
    _positive_int_or_none(s["train_subsample"], "train_subsample")
    _positive_int_or_none(s["validation_subsample"], "validation_subsample")
    _positive_int(s["predict_chunk"], "predict_chunk")
    if s["criterion"] not in CRITERIA:
        _fail("criterion", f"one of {CRITERIA}", s["criterion"])
    _boolean(s["basic_ard"], "basic_ard")
    if not _is_positive_or_none(s["length_scale_floor"]):
        _fail("length_scale_floor", "a positive number or null", s["length_scale_floor"])
    if s["noise"] not in NOISE_MODELS:
        _fail("noise", f"one of {NOISE_MODELS}", s["noise"])

    tuning = s["tuning"]
    if tuning["search"] not in TUNING_SEARCHES:
        _fail("tuning.search", f"one of {TUNING_SEARCHES}", tuning["search"])
    for value in _nonempty_list(tuning["n_restarts"], "tuning.n_restarts"):
        if not (_is_int(value) and value >= 0):
            _fail("tuning.n_restarts", "a list of integers >= 0", value)
    for value in _nonempty_list(tuning["noise_floor"], "tuning.noise_floor"):
        if not _is_positive_or_none(value):
            _fail("tuning.noise_floor", "a list of positive numbers or nulls", value)
    for value in _nonempty_list(tuning["input_scaling"], "tuning.input_scaling"):
        if value not in INPUT_SCALINGS:
            _fail("tuning.input_scaling", f"a list of {INPUT_SCALINGS}", value)
    for value in _nonempty_list(tuning["normalize_y"], "tuning.normalize_y"):
        _boolean(value, "tuning.normalize_y")
    _boolean(tuning["search_path"], "tuning.search_path")
    _boolean(tuning["prefer_simpler"], "tuning.prefer_simpler")

    curve = s["learning_curve"]
    for value in _nonempty_list(curve["sizes"], "learning_curve.sizes"):
        if not (_is_int(value) and value >= 2):
            _fail("learning_curve.sizes", "a list of integers >= 2", value)
    _positive_int(curve["seeds"], "learning_curve.seeds")
    if not isinstance(curve["sparse_sizes"], list | tuple):
        _fail("learning_curve.sparse_sizes", "a list of integers >= 2", curve["sparse_sizes"])
    for value in curve["sparse_sizes"]:
        if not (_is_int(value) and value >= 2):
            _fail("learning_curve.sparse_sizes", "a list of integers >= 2", value)

    sparse = s["sparse"]
    _positive_int_or_none(sparse["exact_row_limit"], "sparse.exact_row_limit")
    _positive_int(sparse["inducing"], "sparse.inducing")
    if sparse["init"] not in SPARSE_INITS:
        _fail("sparse.init", f"one of {SPARSE_INITS}", sparse["init"])
    _boolean(sparse["optimize_inducing"], "sparse.optimize_inducing")
    if not (_is_int(sparse["max_iter"]) and sparse["max_iter"] >= 0):
        _fail("sparse.max_iter", "an integer >= 0", sparse["max_iter"])
    jitter = sparse["jitter"]
    if not (isinstance(jitter, int | float) and not isinstance(jitter, bool) and jitter >= 0):
        _fail("sparse.jitter", "a number >= 0", jitter)

    peers = s["peers"]
    for key in ("hgb_max_iter", "hgb_n_iter_no_change"):
        _positive_int(peers[key], f"peers.{key}")
    grid = peers["hgb_grid"]
    if not isinstance(grid, Mapping) or not grid:
        _fail("peers.hgb_grid", "a mapping of argument name to a list of values", grid)
    for key, values in grid.items():
        if key not in HGB_GRID_KEYS:
            _fail("peers.hgb_grid", f"keyed by {HGB_GRID_KEYS}", key)
        for value in _nonempty_list(values, f"peers.hgb_grid.{key}"):
            if value is not None and not _is_number(value):
                _fail(f"peers.hgb_grid.{key}", "a list of numbers", value)
    for value in _nonempty_list(peers["ridge_alphas"], "peers.ridge_alphas"):
        if not (_is_number(value) and value >= 0):
            _fail("peers.ridge_alphas", "a list of numbers >= 0", value)
    restarts = peers["se_ard_restarts"]
    if not (_is_int(restarts) and restarts >= 0):
        _fail("peers.se_ard_restarts", "an integer >= 0", restarts)
    _boolean(peers["on_subsample"], "peers.on_subsample")
    return s


def beyond_exact_limit(n_rows: int, settings: Mapping) -> bool:
    """More training rows than ``sparse.exact_row_limit`` (``None``: no limit): the
    GP models, the SE-ARD peer and the learning curve go sparse on every row."""
    limit = settings["sparse"]["exact_row_limit"]
    return limit is not None and n_rows > limit
