"""KernelSearchRegressor: any search method as an sklearn regressor."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils.validation import check_is_fitted, validate_data

from wheelgp.gp import FastGaussianProcessRegressor
from wheelgp.gp.fit import subsample_rows
from wheelgp.kernels import KernelExpr

#: The validation criterion of ``choose_path`` (the pipeline's final model chooses by
#: ``evaluate.settings.criterion``, validation RMSE in the shipped studies).
PATH_CRITERION = "validation_nlpd"


class KernelSearchRegressor(RegressorMixin, BaseEstimator):
    """Gaussian-process regressor whose kernel is chosen by a kernel-search method.

    ``fit`` runs :func:`wheelgp.search.search` (with a validation set:
    ``X_val``/``y_val`` if given, else a seeded ``validation_fraction`` of the
    rows or, with ``groups``, of the groups: whole simulation runs held out),
    then fits a GP with the chosen kernel on *every* row it was given
    (training and validation rows, up to ``max_rows``): the search's subsample
    only limits the candidate fits. For a method that records a *path*
    (compositional: its ARD atoms, among them the plain SE-ARD kernel, and the
    incumbent of each depth), ``choose_path`` first scores each path kernel on
    held-out predictions and chooses among them by the pipeline's rule
    (:func:`wheelgp.evaluate.compare.choose_on_validation`): the lowest NLPD
    (:data:`PATH_CRITERION`) or, with ``prefer_simpler``, the kernel with the
    fewest hyperparameters that the lowest does not beat by the by-run 95 %
    bootstrap interval (rows, or with ``groups`` whole groups, as the runs).
    The search chose by BIC on its subsample, where a term can help that the
    rows it left out do not confirm. Inputs go through the search's fitted
    input transform (``settings["input_transform"]``); the target is
    normalised (``normalize_y=True``).

    Without ``X_val``, the held-out predictions of the estimator's two choices
    (the input transform of ``input_transform: "auto"``, the default, and the
    path kernel) are ``cv_folds``-fold cross-validated over every row: each
    option, refitted on the other folds, predicts each fold, and the pooled
    predictions of all rows are scored. The search itself still runs on its
    held-out share (its BIC, starts and validation veto). With ``X_val``, both
    choices are made on it: the path kernels refitted on every training row.

    Parameters
    ----------
    method : str, default="compositional"
        One of :data:`wheelgp.search.METHODS`. The default is the project's
        strongest search: on the two real series of ``bench.real`` it
        extrapolates best, and on the two tables its error is within 1 % of
        greedy_bic's. The thesis's methods (``halving``, ``pc_compare``,
        ``greedy_bic``) are faster: greedy_bic by 1.2 to 30 times there.
    settings : dict or None
        Overrides of ``DEFAULT_SETTINGS[method]``.
    validation_fraction : float, default=0.2
        Share of the rows held out for the search's validation scores when no
        ``X_val`` is given (they rejoin the rows of the final model).
    refit : bool, default=True
        True: re-optimise the hyperparameters by ML-II on the final model's rows,
        starting from the values the search found and from ``n_restarts`` random
        values, the highest marginal likelihood kept. False: keep the search's
        values (the posterior still conditions on every row).
    n_restarts : int, default=2
        Random starts of the final refit beside the search's values (the plain
        GP's protocol in ``bench.real``): on several inputs the likelihood has
        local optima, and one start from values fitted on fewer rows can stay in
        one. Each costs one more fit on the final rows; the choices before it
        refit from the search's values only.
    max_rows : int, default=3000
        The final model's rows: all of them up to ``max_rows`` (exact GP regression
        is cubic in their number), else a seeded subsample of ``max_rows``. The same
        cap holds for the training rows of ``choose_path``'s fits.
    choose_path : bool, default=True
        Choose the final kernel among the search's path on the validation rows
        (above); the searched kernel wins ties. False: the searched kernel.
    prefer_simpler : bool, default=False
        ``choose_path`` by the pipeline's ``tuning.prefer_simpler`` rule: the
        simplest path kernel the lowest validation NLPD does not beat by the
        by-group 95 % interval. Off by default, unlike the pipeline, whose
        validation split holds whole runs: a held-out share of a few dozen random
        rows gives intervals so wide that the simplest kernel nearly always stays
        (ridge regression on scikit-learn's diabetes table), and random rows
        measure interpolation only, not a structure that matters beyond the
        training rows (a cycle to extrapolate). On with ``groups`` that are real
        units (runs, subjects, sites) of enough of them.
    cv_folds : int or None, default=5
        Folds of the choices above (seeded; of rows, or of whole ``groups``). One
        held-out share of a few dozen random rows cannot tell near-ties apart: on
        scikit-learn's diabetes table (``bench.real``) it chose among the path's
        atoms and the input transforms by differences its noise makes, and the
        search ended behind the plain SE-ARD GP it contains. The folds cost
        ``cv_folds`` fits per option instead of one. None: both choices on the
        held-out share (for rows so many that ``cv_folds`` exact fits per option
        cost too much).
    random_state : int, default=0

    Attributes
    ----------
    kernel_ : sklearn Kernel
        The chosen kernel with fitted hyperparameters.
    expression_ : KernelExpr
        The final model's kernel structure and the values its fit started from.
    transform_trace_ : pandas.DataFrame or None
        The cross-validated choice of ``input_transform: "auto"``: each
        ``transform``, its pooled ``validation_nlpd`` and ``validation_rmse``, and
        which was ``chosen``; None where the folds made no such choice (an
        explicit transform, ``X_val`` or ``cv_folds=None``: the search's probe,
        ``search_info_["input_transform_probe"]``, chose).
    path_trace_ : pandas.DataFrame or None
        ``choose_path``'s options (``candidate``: the search trace's row, the
        searched kernel first; ``expression``; ``hyperparameters``), their
        ``validation_rmse`` and ``validation_nlpd`` (pooled over the folds; NaN
        where a refit failed),
        with ``prefer_simpler`` whether the lowest beats each (``beaten_by_lowest``),
        and which was ``chosen``; None where the method records no path or
        ``choose_path`` is off.
    trace_ : pandas.DataFrame
        One row per candidate the search tried.
    search_info_ : dict
    search_result_ : SearchResult
        The search's result (its ``transformer`` maps new inputs to the kernel's units).
    n_rows_final_ : int
        Rows the final GP conditions on.
    gpr_ : FastGaussianProcessRegressor
    """

    def __init__(
        self,
        method="compositional",
        settings=None,
        validation_fraction=0.2,
        refit=True,
        max_rows=3000,
        choose_path=True,
        prefer_simpler=False,
        cv_folds=5,
        n_restarts=2,
        random_state=0,
    ):
        self.method = method
        self.settings = settings
        self.validation_fraction = validation_fraction
        self.refit = refit
        self.max_rows = max_rows
        self.choose_path = choose_path
        self.prefer_simpler = prefer_simpler
        self.cv_folds = cv_folds
        self.n_restarts = n_restarts
        self.random_state = random_state

    def fit(self, X, y, X_val=None, y_val=None, groups=None, groups_val=None):
        """Search a kernel and fit the final GP.

        ``groups`` (a label per row of ``X``, e.g. its simulation run): without
        ``X_val``, the held-out rows and the folds of ``cv_folds`` are whole groups,
        and the search's validation veto treats the rows of one group as correlated.
        ``groups_val``: the labels of ``X_val``'s rows, for the same purpose.
        """
        from wheelgp.search.api import method_settings, search, transform_inputs

        X, y = validate_data(self, X, y, y_numeric=True)
        if groups is not None:
            groups = np.asarray(groups).ravel()
            if len(groups) != len(X):
                raise ValueError(f"groups has {len(groups)} labels for {len(X)} rows")
        folds = None
        if X_val is None:
            if groups_val is not None:
                raise ValueError(
                    "groups_val labels the rows of X_val, and no X_val was given; "
                    "without X_val, pass groups (the labels of X's rows)"
                )
            val = self._held_out(len(X), groups)
            train = np.setdiff1d(np.arange(len(X)), val)
            X_tr, y_tr, X_val, y_val = X[train], y[train], X[val], y[val]
            groups_val = None if groups is None else groups[val]
            X_all, y_all = X, y
            if self.cv_folds is not None:
                folds = self._folds(len(X), groups)
        else:
            X_val = validate_data(self, X_val, reset=False)
            y_val = np.asarray(y_val, dtype=float).ravel()
            if groups_val is not None:
                groups_val = np.asarray(groups_val).ravel()
                if len(groups_val) != len(X_val):
                    raise ValueError(
                        f"groups_val has {len(groups_val)} labels for {len(X_val)} rows"
                    )
            X_tr, y_tr = X, y
            X_all, y_all = np.vstack([X, X_val]), np.concatenate([y, y_val])
        settings, cfg = dict(self.settings or {}), method_settings(self.method, self.settings)
        self.transform_trace_ = None
        if folds is not None and cfg["input_transform"] == "auto":
            self.transform_trace_ = self._cv_transforms(X, y, folds, groups, cfg)
            chosen = self.transform_trace_.loc[self.transform_trace_["chosen"], "transform"]
            settings["input_transform"] = str(chosen.iloc[0])
        result = search(
            self.method,
            X_tr,
            y_tr,
            X_val,
            y_val,
            settings,
            self.random_state,
            groups_val=groups_val,
        )
        if result.kernel is None:
            raise RuntimeError(
                f"{self.method}: every candidate failed; see trace_ ({result.info.get('fallback')})"
            )
        self.trace_ = result.trace
        self.search_info_ = result.info
        self.search_result_ = result
        self.expression_, alpha = result.kernel, result.info["chosen_alpha"]
        self.path_trace_ = None
        path = self._path(result)
        if len(path) > 1:
            if folds is None:
                rows = subsample_rows(len(X_tr), int(self.max_rows), self.random_state)
                parts = [(X_tr[rows], y_tr[rows], X_val, np.arange(len(y_val)))]
                scored, scored_groups = y_val, groups_val
            else:
                parts = [self._fold(X, y, train, test) for train, test in folds]
                scored, scored_groups = y, groups
            self.path_trace_ = self._path_scores(path, result, parts, scored, scored_groups)
            best = self.path_trace_.loc[self.path_trace_["chosen"]].iloc[0]
            chosen = result.trace.loc[int(best["candidate"])]
            self.expression_ = KernelExpr.from_json(json.loads(chosen["kernel_json"]))
            alpha = float(chosen["alpha"])
        rows = subsample_rows(len(X_all), int(self.max_rows), self.random_state)
        self.n_rows_final_ = len(rows)
        self.gpr_ = self._gp(self.expression_, alpha, self.refit)
        if self.refit:
            self.gpr_.set_params(
                n_restarts_optimizer=int(self.n_restarts), random_state=self.random_state
            )
        self._fit_quietly(self.gpr_, transform_inputs(X_all[rows], result), y_all[rows])
        self.kernel_ = self.gpr_.kernel_
        return self

    def _fold(self, X, y, train, test):
        """One fold as ``_path_scores`` takes it: its (capped) fitting rows and its rows."""
        train = train[subsample_rows(len(train), int(self.max_rows), self.random_state)]
        return X[train], y[train], X[test], test

    def _cv_transforms(self, X, y, folds, groups, cfg) -> pd.DataFrame:
        """``input_transform: auto`` on ``folds``: each transform's SE-ARD probe
        (:func:`wheelgp.search.api.choose_transform`) fitted on the other folds
        predicts each fold; the lowest pooled NLPD wins by the probe's own rule
        (:func:`wheelgp.search.api.lowest_transform`)."""
        from wheelgp.search.api import choose_transform, lowest_transform

        totals: dict[str, list[float]] = {}
        for train, test in folds:
            _, probe = choose_transform(
                X[train],
                y[train],
                X[test],
                y[test],
                cfg,
                self.random_state,
                groups_val=None if groups is None else groups[test],
            )
            for transform, row in probe.items():
                total = totals.setdefault(transform, [0.0, 0.0])
                total[0] += len(test) * row["val_nlpd"]
                total[1] += len(test) * row["val_rmse"] ** 2
        nlpd = {transform: total[0] / len(y) for transform, total in totals.items()}
        chosen = lowest_transform(nlpd)
        return pd.DataFrame(
            {
                "transform": list(totals),
                "validation_nlpd": list(nlpd.values()),
                "validation_rmse": [np.sqrt(total[1] / len(y)) for total in totals.values()],
                "chosen": [transform == chosen for transform in totals],
            }
        )

    def _path(self, result) -> list[int]:
        """Trace rows of ``choose_path``'s options: the searched kernel, then its path."""
        chosen = int(result.info["chosen_candidate"])
        path = result.info.get("path_candidates") or ()
        if not self.choose_path:
            return [chosen]
        return [chosen, *(int(c) for c in path if int(c) != chosen)]

    def _path_scores(self, path, result, parts, y, groups) -> pd.DataFrame:
        """Each path kernel refitted by ML-II on each part's fitting rows, predicting
        that part's rows of ``y`` (``parts``: ``[(X_fit, y_fit, X_pred, rows)]``, the
        held-out share or the folds); the choice on the pooled predictions is
        :func:`wheelgp.evaluate.compare.choose_on_validation`'s, the pipeline's rule,
        on :data:`PATH_CRITERION` and ``prefer_simpler`` (``groups``: ``y``'s)."""
        from wheelgp.evaluate.compare import choose_on_validation
        from wheelgp.search.api import transform_inputs

        parts = [
            (transform_inputs(X_fit, result), y_fit, transform_inputs(X_pred, result), rows)
            for X_fit, y_fit, X_pred, rows in parts
        ]
        rows, predictions = [], []
        for candidate in path:
            expr = KernelExpr.from_json(json.loads(result.trace.loc[candidate, "kernel_json"]))
            alpha = float(result.trace.loc[candidate, "alpha"])
            mean, std = np.full(len(y), np.nan), np.full(len(y), np.nan)
            try:
                for X_fit, y_fit, X_pred, scored in parts:
                    gpr = self._gp(expr, alpha, refit=True)
                    self._fit_quietly(gpr, X_fit, y_fit)
                    mean[scored], std[scored] = gpr.predict(X_pred, return_std=True)
                predictions.append((mean, np.maximum(std, 1e-12)))
            except (np.linalg.LinAlgError, ValueError):  # a path kernel that fails is skipped
                predictions.append(None)
            rows.append(
                {
                    "candidate": int(candidate),
                    "expression": str(expr),
                    "hyperparameters": int(expr.to_sklearn().n_dims),
                }
            )
        sizes = [row["hyperparameters"] for row in rows]
        index, scores = choose_on_validation(
            predictions, sizes, y, groups, PATH_CRITERION, bool(self.prefer_simpler)
        )
        frame = pd.DataFrame([{**row, **score} for row, score in zip(rows, scores, strict=True)])
        frame["chosen"] = np.arange(len(frame)) == index
        return frame

    @staticmethod
    def _gp(expr, alpha, refit):
        return FastGaussianProcessRegressor(
            expr.to_sklearn(),
            alpha=alpha,
            normalize_y=True,
            optimizer="fmin_l_bfgs_b" if refit else None,
        )

    @staticmethod
    def _fit_quietly(gpr, X, y):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gpr.fit(X, y)

    def _shuffled_labels(self, n: int, groups) -> np.ndarray:
        """The units the held-out share and the folds are drawn from, in seeded order:
        the rows, or the groups."""
        labels = np.arange(n) if groups is None else np.unique(groups)
        return labels[np.random.default_rng(self.random_state).permutation(len(labels))]

    @staticmethod
    def _rows_of(units: np.ndarray, groups) -> np.ndarray:
        """Sorted rows of some of :meth:`_shuffled_labels`'s units."""
        return np.sort(units) if groups is None else np.flatnonzero(np.isin(groups, units))

    def _held_out(self, n: int, groups) -> np.ndarray:
        """Sorted rows of the seeded validation share: rows, or whole groups."""
        labels = self._shuffled_labels(n, groups)
        n_val = max(1, int(round(self.validation_fraction * len(labels))))
        if n_val >= len(labels):
            what = "n_samples" if groups is None else "groups"
            raise ValueError(f"{what}={len(labels)}: validation_fraction leaves no training rows")
        return self._rows_of(labels[:n_val], groups)

    def _folds(self, n: int, groups) -> list[tuple[np.ndarray, np.ndarray]]:
        """``cv_folds`` seeded folds ``[(fitting rows, scored rows)]``: of rows, or of
        whole groups (as many folds as groups where there are fewer)."""
        if int(self.cv_folds) < 2:
            raise ValueError(f"cv_folds must be at least 2 or None, not {self.cv_folds!r}")
        labels = self._shuffled_labels(n, groups)
        out = []
        for part in np.array_split(labels, min(int(self.cv_folds), len(labels))):
            scored = self._rows_of(part, groups)
            out.append((np.setdiff1d(np.arange(n), scored), scored))
        return out

    def predict(self, X, return_std=False, return_cov=False):
        from wheelgp.search.api import transform_inputs

        check_is_fitted(self, "gpr_")
        X = validate_data(self, X, reset=False)
        return self.gpr_.predict(
            transform_inputs(X, self.search_result_), return_std=return_std, return_cov=return_cov
        )
