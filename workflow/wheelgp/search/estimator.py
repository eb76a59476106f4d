"""KernelSearchRegressor: any search method as an sklearn regressor."""

from __future__ import annotations

import warnings

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils.validation import check_is_fitted, validate_data

from wheelgp.gp import FastGaussianProcessRegressor
from wheelgp.gp.fit import subsample_rows


class KernelSearchRegressor(RegressorMixin, BaseEstimator):
    """Gaussian-process regressor whose kernel is chosen by a kernel-search method.

    ``fit`` runs :func:`wheelgp.search.search` on the training rows (with a
    validation set: ``X_val``/``y_val`` if given, else a seeded
    ``validation_fraction`` of the rows), then keeps a GP with the chosen
    kernel for prediction. Inputs are standardised with the search's scaler;
    the target is normalised (``normalize_y=True``).

    Parameters
    ----------
    method : str, default="greedy_bic"
        One of :data:`wheelgp.search.METHODS`.
    settings : dict or None
        Overrides of ``DEFAULT_SETTINGS[method]``.
    validation_fraction : float, default=0.2
        Share of the rows held out for validation when no ``X_val`` is given.
    refit : bool, default=False
        False: predict with the chosen kernel's hyperparameters, conditioning on
        the search's training rows (at most ``settings["subsample"]``).
        True: re-optimise the hyperparameters (from the found values) on all
        training rows — cubic in their number.
    random_state : int, default=0

    Attributes
    ----------
    kernel_ : sklearn Kernel
        The chosen kernel with fitted hyperparameters.
    expression_ : KernelExpr
    trace_ : pandas.DataFrame
        One row per candidate the search tried.
    search_info_ : dict
    gpr_ : FastGaussianProcessRegressor
    """

    def __init__(
        self,
        method="greedy_bic",
        settings=None,
        validation_fraction=0.2,
        refit=False,
        random_state=0,
    ):
        self.method = method
        self.settings = settings
        self.validation_fraction = validation_fraction
        self.refit = refit
        self.random_state = random_state

    def fit(self, X, y, X_val=None, y_val=None):
        from wheelgp.search.api import search, standardise_inputs

        X, y = validate_data(self, X, y, y_numeric=True)
        if X_val is None:
            rng = np.random.default_rng(self.random_state)
            order = rng.permutation(len(X))
            n_val = max(1, int(round(self.validation_fraction * len(X))))
            if n_val >= len(X):
                raise ValueError(f"n_samples={len(X)}: validation_fraction leaves no training rows")
            val, train = np.sort(order[:n_val]), np.sort(order[n_val:])
            X_tr, y_tr, X_val, y_val = X[train], y[train], X[val], y[val]
        else:
            X_tr, y_tr = X, y
        result = search(self.method, X_tr, y_tr, X_val, y_val, self.settings, self.random_state)
        if result.kernel is None:
            raise RuntimeError(
                f"{self.method}: every candidate failed; see trace_ ({result.info.get('fallback')})"
            )
        self.expression_ = result.kernel
        self.trace_ = result.trace
        self.search_info_ = result.info
        rows = np.arange(len(X_tr))
        if not self.refit:
            # the search's own subsample: the same function, size and seed
            rows = subsample_rows(
                len(X_tr), result.info["n_train_used"], result.info["subsample_seed"]
            )
        Xs = standardise_inputs(X_tr[rows], result.info)
        alpha = result.info["chosen_alpha"]
        self.gpr_ = FastGaussianProcessRegressor(
            result.kernel.to_sklearn(),
            alpha=alpha,
            normalize_y=True,
            optimizer="fmin_l_bfgs_b" if self.refit else None,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.gpr_.fit(Xs, y_tr[rows])
        self.kernel_ = self.gpr_.kernel_
        return self

    def predict(self, X, return_std=False, return_cov=False):
        from wheelgp.search.api import standardise_inputs

        check_is_fitted(self, "gpr_")
        X = validate_data(self, X, reset=False)
        return self.gpr_.predict(
            standardise_inputs(X, self.search_info_), return_std=return_std, return_cov=return_cov
        )
