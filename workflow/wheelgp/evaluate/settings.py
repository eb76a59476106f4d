"""Settings of the evaluation stage: defaults and merging.

The config's ``evaluate.settings`` block is merged over
:data:`DEFAULT_EVALUATION_SETTINGS` and checked against the study schema's
``evaluation_settings`` (``workflow/schemas/config.schema.yaml``, which declares
every key's type, bounds and default): a typo or a bad value is an error naming
the key, never a silent default.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping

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
#: ``validation_variance``
#:     ``True`` (default): the deployed final model of every method and the
#:     SE-ARD peer add to every predictive variance the variance v >= 0 that
#:     maximises their validation runs' log likelihood
#:     (:func:`wheelgp.evaluate.models.fit_validation_variance`): what a new
#:     run adds beyond the fit's own variance, which the training runs' rows
#:     cannot show (a GP fitted to them learns their residual within those
#:     runs). v is 0 where the intervals already cover the validation runs;
#:     the mean never changes; the posterior a surrogate exports carries v in
#:     its new-run variance. The basic and found models and the ``*_exact``
#:     fits keep their own variance. ``False``: every model's own (what the
#:     fit alone says about its uncertainty, e.g. to study the fit itself).
#: ``predict_chunk``
#:     test/validation rows predicted per call (bounds the n_chunk x n_train
#:     cross-covariance in memory).
#: ``criterion``
#:     how the final model's tuning candidate is chosen on the validation split:
#:     ``"validation_rmse"`` or ``"validation_nlpd"`` (lowest wins).
#: ``tuning``
#:     the final model's search space. Each list holds the values tried for one
#:     fitting option; the *found* model's protocol (0 restarts, the kernel's
#:     own noise bounds, standard scaling, normalised target) is always the
#:     first candidate; the others vary one option at a time from that protocol
#:     (1 + sum of the extra values candidates).
#:
#:     * ``n_restarts``: optimizer restarts from random log-uniform draws
#:       inside the hyperparameter bounds (the best marginal likelihood wins);
#:     * ``noise_floor``: lower bound of every ``WhiteKernel`` noise level, in
#:       units of the standardised target's variance (``None``: the kernel's
#:       own bound). A floor stops the model from interpolating noise, which
#:       is what ruins NLPD and coverage;
#:     * ``input_scaling``: ``"standard"`` (training mean/std) or ``"rank_gauss"``
#:       (each input through its training-row CDF to a standard normal: slip and
#:       other sharply nonlinear derived inputs);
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
#:     ``inducing``: m, the number of inducing inputs (chosen by greedy
#:     variance, a pivoted Cholesky); ``optimize_inducing``: also optimise
#:     them (m x d more parameters); ``max_iter``: L-BFGS-B iterations of the
#:     bound on every row from the exact start (each costs about 1.2 bound
#:     evaluations of O(n m^2); where the start's white noise lies below the
#:     Nystrom residual of the inducing inputs, the optimiser starts from that
#:     residual, :class:`wheelgp.sparse.SparseGPRegressor` says why); 0 keeps
#:     the exact fit's hyperparameters (and input scaling) and adds every row
#:     to the posterior. ``jitter``: relative jitter on K_mm.
#:     ``inducing_choices`` and ``max_iter_choices``: other values of m and of
#:     the iterations for the final model's and the SE-ARD peer's sparse GP,
#:     varied one at a time from ``inducing`` and ``max_iter``; each option is
#:     a refit on every row, scored by its validation NLPD whatever
#:     ``criterion`` says (both move the predictive variance as much as the
#:     mean): with ``tuning.prefer_simpler`` the fewest iterations that the
#:     lowest does not beat by the by-run 95 % interval, then the lowest NLPD
#:     (so m competes on NLPD, iterations must beat; else: the lowest). The
#:     basic and found models and the tuning keep ``inducing`` and
#:     ``max_iter``. A larger m brings the sparse posterior towards the exact
#:     one on every row, which helps some data and not others (``python -m
#:     bench.run_term ... --inducing``), and costs O(n m^2) to fit and O(m^2)
#:     a predicted row. Iterations move the
#:     hyperparameters from the subsample's ML-II fit, whose white noise
#:     collapses where rows come in runs, to what the bound on every row
#:     supports: a larger white noise and longer length scales. The default
#:     ``[10]`` adds ten iterations as the option, chosen per model and split
#:     (``python -m bench.run_term results/<study>/<dataset>/repeat_<r> --rows
#:     all --sparse-iter 0,10,30 --noise white`` prints the paired differences;
#:     ``[]``: the exact fit's hyperparameters always).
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
    "criterion": "validation_rmse",
    "noise": "white",
    "validation_variance": True,
    "tuning": {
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
        "inducing_choices": [],
        "optimize_inducing": False,
        "max_iter": 0,
        "max_iter_choices": [10],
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


def resolve_settings(settings: Mapping | None = None) -> dict:
    """Merge ``settings`` over the defaults and check every value against the schema.

    Raises
    ------
    ValueError
        naming the offending key for an unknown key or an invalid value.
    """
    from wheelgp.config import ConfigError, check_settings

    merged = _merge(DEFAULT_EVALUATION_SETTINGS, settings or {}, "")
    try:
        check_settings("evaluation_settings", merged, "evaluation settings")
    except ConfigError as error:
        raise ValueError(str(error)) from None
    return merged


def beyond_exact_limit(n_rows: int, settings: Mapping) -> bool:
    """More training rows than ``sparse.exact_row_limit`` (``None``: no limit): the
    GP models, the SE-ARD peer and the learning curve go sparse on every row."""
    limit = settings["sparse"]["exact_row_limit"]
    return limit is not None and n_rows > limit
