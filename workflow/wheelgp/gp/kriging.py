r"""Universal kriging: a GP with a linear mean of unknown coefficients under a flat prior.

The model is

.. math:: y = H\beta + f + \varepsilon, \qquad f \sim GP(0, k_\theta),

with ``H`` (n × p) a regression basis evaluated at the inputs and a flat
(improper, "diffuse") prior on :math:`\beta`. Integrating :math:`\beta` out
gives the generalized least-squares estimate and its covariance,

.. math::
    \hat\beta = (H^\top K^{-1} H)^{-1} H^\top K^{-1} y, \qquad
    \mathrm{Cov}[\beta \mid y] = A^{-1}, \quad A = H^\top K^{-1} H,

and the kernel hyperparameters :math:`\theta` are fitted by maximising the
restricted (REML) likelihood, the likelihood of the contrasts of ``y`` that
do not depend on :math:`\beta`:

.. math::
    \ell_R(\theta) = -\tfrac12 y^\top P y - \tfrac12 \log|K| - \tfrac12 \log|A|
        - \tfrac{n-p}{2}\log 2\pi, \qquad
    P = K^{-1} - K^{-1} H A^{-1} H^\top K^{-1},

.. math::
    \frac{\partial \ell_R}{\partial \theta_j}
        = \tfrac12 \sum_{ik} \big((Py)(Py)^\top - P\big)_{ik}
          \frac{\partial K_{ik}}{\partial \theta_j}.

This is the limit of a Gaussian prior :math:`\beta \sim N(0, c\,I)` as
:math:`c \to \infty` (up to the constant :math:`-\tfrac p2 \log c`), so unlike
a prior whose scale is itself fitted it cannot shrink :math:`\beta` to zero.
The predictor at a new input with basis row ``h`` and cross covariances ``k``:

.. math::
    \mu = h^\top\hat\beta + k^\top K^{-1}(y - H\hat\beta), \qquad
    \sigma^2 = k_{**} - k^\top K^{-1} k + u^\top A^{-1} u, \quad
    u = h - H^\top K^{-1} k,

the last term being the uncertainty of :math:`\hat\beta` (Santner, Williams
& Notz 2003, sec. 4.1; Le Gratiet 2013 for its use in recursive co-kriging).
The weighted sum of the gradient is the same one the fast likelihood
(:mod:`wheelgp.gp.likelihood`) computes for the ordinary likelihood, with
:math:`(Py)(Py)^\top - P` in place of :math:`\alpha\alpha^\top - K^{-1}`, so
any kernel that has the fast path has it here too.

With a run term (:mod:`wheelgp.gp.runs`), :math:`K` holds it block by block,
exactly as in the ordinary likelihood: the GLS weights then discount the
rows of a run by what they share, and the term's three log hyperparameters
get their gradient from the same weight matrix.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from sklearn.gaussian_process.kernels import Kernel

from wheelgp.gp.likelihood import (
    FastGaussianProcessRegressor,
    _build,
    _Distances,
    _Weight,
    supports_fast_path,
)
from wheelgp.gp.runs import RunBlocks, RunTerm, add_run_term

__all__ = ["UniversalKrigingGPR", "restricted_log_likelihood"]


def restricted_log_likelihood(
    kernel: Kernel,
    X: np.ndarray,
    y: np.ndarray,
    H: np.ndarray,
    alpha=1e-10,
    eval_gradient: bool = False,
    distances: _Distances | None = None,
    run_blocks: RunBlocks | None = None,
    run_term: RunTerm | None = None,
):
    """REML of ``kernel`` (at its current θ) for (X, y) with regression basis ``H``.

    ``run_blocks``/``run_term``: the rows' runs and the run term added to K
    (its three log hyperparameters are appended to the gradient).

    Returns ``lml`` or ``(lml, grad)`` (gradient in sklearn's log-θ space);
    ``-inf`` (and a zero gradient) when K or :math:`H^\\top K^{-1} H` is not
    positive definite.
    """
    X = np.asarray(X, dtype=float)
    n, p = H.shape
    fast = supports_fast_path(kernel)
    if fast:
        dist = distances if distances is not None else _Distances(X)
        node = _build(kernel, dist, None, n)
        K = node.cov.dense(n, reuse=True)
    elif eval_gradient:
        K, dK = kernel(X, eval_gradient=True)
    else:
        K = kernel(X)
    K[np.diag_indices(n)] += alpha
    n_term = add_run_term(K, run_blocks, run_term)
    n_grad = kernel.n_dims + n_term
    fail = (-np.inf, np.zeros(n_grad)) if eval_gradient else -np.inf
    try:
        factor = cho_factor(K, lower=True, check_finite=False)
        Ki_H = cho_solve(factor, H, check_finite=False)
        Ki_y = cho_solve(factor, y, check_finite=False)
        A = H.T @ Ki_H
        A_factor = cho_factor(A, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return fail
    beta = cho_solve(A_factor, H.T @ Ki_y, check_finite=False)
    Py = Ki_y - Ki_H @ beta
    log_det_K = 2.0 * float(np.log(np.diagonal(factor[0])).sum())
    log_det_A = 2.0 * float(np.log(np.diagonal(A_factor[0])).sum())
    lml = -0.5 * (float(y @ Py) + log_det_K + log_det_A + (n - p) * math.log(2.0 * math.pi))
    if not np.isfinite(lml):
        return fail
    if not eval_gradient:
        return lml
    P = cho_solve(factor, np.eye(n), check_finite=False)
    P -= Ki_H @ cho_solve(A_factor, Ki_H.T, check_finite=False)
    W = np.outer(Py, Py) - P
    W = 0.5 * (W + W.T)
    if fast:
        grad = 0.5 * np.asarray(node.grad(_Weight.of_symmetric(W)), dtype=float)
    else:
        grad = 0.5 * np.einsum("ij,ijk->k", W, dK)
    if n_term:
        grad = np.concatenate([grad, 0.5 * run_blocks.gradient(W, run_term)])
    return lml, grad


class UniversalKrigingGPR(FastGaussianProcessRegressor):
    """sklearn's GP regressor with a GLS mean ``basis(X) @ beta`` and a REML fit.

    Parameters
    ----------
    basis : callable
        ``basis(X) -> H`` of shape (n, p), evaluated on the inputs the
        regressor sees (after any scaling in a pipeline). Must have full
        column rank on the training inputs.
    Other parameters as :class:`sklearn.gaussian_process.GaussianProcessRegressor`.

    Attributes (after ``fit``)
    --------------------------
    beta_ : ndarray (p,)
        GLS estimate, in the units of the normalised target when ``normalize_y``.
    beta_cov_ : ndarray (p, p)
        its covariance :math:`(H^\\top K^{-1} H)^{-1}`, same units squared.
    log_marginal_likelihood_value_ : float
        the restricted likelihood at the fitted θ.
    """

    _parameter_constraints = {
        **FastGaussianProcessRegressor._parameter_constraints,
        "basis": [callable],
    }

    def __init__(
        self,
        kernel=None,
        *,
        basis=None,
        alpha=1e-10,
        optimizer="fmin_l_bfgs_b",
        n_restarts_optimizer=0,
        normalize_y=False,
        copy_X_train=True,
        n_targets=None,
        random_state=None,
        run_term: RunTerm | None = None,
    ):
        super().__init__(
            kernel,
            alpha=alpha,
            optimizer=optimizer,
            n_restarts_optimizer=n_restarts_optimizer,
            normalize_y=normalize_y,
            copy_X_train=copy_X_train,
            n_targets=n_targets,
            random_state=random_state,
            run_term=run_term,
        )
        self.basis = basis

    def _train_basis(self) -> np.ndarray:
        cached = getattr(self, "_wheelgp_basis", None)
        if cached is None or cached[0] is not self.X_train_:
            H = np.asarray(self.basis(np.asarray(self.X_train_, dtype=float)), dtype=float)
            if H.ndim != 2 or H.shape[0] != len(self.X_train_):
                raise ValueError(f"basis must return (n, p) rows, got shape {H.shape}")
            cached = (self.X_train_, H)
            self._wheelgp_basis = cached
        return cached[1]

    def _target(self) -> np.ndarray:
        y = np.asarray(self.y_train_, dtype=float)
        if y.ndim == 2:
            if y.shape[1] != 1:
                raise ValueError("UniversalKrigingGPR supports a single target")
            y = y[:, 0]
        return np.ascontiguousarray(y)

    def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
        """The restricted likelihood at ``theta`` (``None``: the fitted value); with a run
        term, ``theta`` as in :meth:`FastGaussianProcessRegressor.log_marginal_likelihood`."""
        if theta is None:
            if eval_gradient:
                raise ValueError("gradient can only be evaluated for theta != None")
            return self.log_marginal_likelihood_value_
        theta, runs, term, extended = self._split_theta(theta)
        kernel, dist = self._kernel_and_distances(theta, clone_kernel)
        out = restricted_log_likelihood(
            kernel,
            dist.X,
            self._target(),
            self._train_basis(),
            self.alpha,
            eval_gradient,
            dist,
            runs,
            term,
        )
        return self._kernel_gradient(out, eval_gradient, runs, extended, len(theta))

    def fit(self, X, y, runs=None, steps=None):
        """Fit on (X, y); ``runs``/``steps`` (one per row) are needed with a ``run_term``."""
        if self.basis is None:
            raise ValueError("UniversalKrigingGPR needs a basis")
        super().fit(X, y, runs, steps)
        # sklearn's fit leaves alpha_ = K^-1 y; the GLS mean replaces it
        H = self._train_basis()
        y_n = self._target()
        Ki_H = cho_solve((self.L_, True), H, check_finite=False)
        A = H.T @ Ki_H
        A_factor = cho_factor(A, lower=True, check_finite=False)
        self.beta_ = cho_solve(A_factor, Ki_H.T @ y_n, check_finite=False)
        self.beta_cov_ = cho_solve(A_factor, np.eye(A.shape[0]), check_finite=False)
        self._A_factor = A_factor
        residual = y_n - H @ self.beta_
        alpha = cho_solve((self.L_, True), residual, check_finite=False)
        self.alpha_ = alpha if np.ndim(self.y_train_) == 1 else alpha[:, None]
        return self

    def predict(self, X, return_std=False, return_cov=False):
        """GLS mean plus the GP on the residual; the std includes β's uncertainty."""
        if return_cov:
            raise NotImplementedError("UniversalKrigingGPR predicts means and stds only")
        X = np.asarray(X, dtype=float)
        scale = np.ravel(self._y_train_std)[0] if self.normalize_y else 1.0
        h = np.asarray(self.basis(X), dtype=float)
        if not return_std:
            return super().predict(X) + scale * (h @ self.beta_)
        mean, std = super().predict(X, return_std=True)
        K_star = self.kernel_(X, self.X_train_)
        v = solve_triangular(self.L_, K_star.T, lower=True, check_finite=False)
        u = h - (
            solve_triangular(self.L_.T, v, lower=False, check_finite=False).T @ self._train_basis()
        )
        extra = np.einsum("ij,ji->i", u, cho_solve(self._A_factor, u.T, check_finite=False))
        var = std**2 + scale**2 * np.maximum(extra, 0.0)
        return mean + scale * (h @ self.beta_), np.sqrt(var)

    def __getstate__(self):
        state = dict(super().__getstate__())
        state.pop("_wheelgp_basis", None)
        return state
