r"""Sparse GP regression by the collapsed variational bound of Titsias (2009, SGPR).

With m inducing inputs Z, :math:`Q = K_{nm} K_{mm}^{-1} K_{mn}` and noise
:math:`\sigma^2`, the bound on the log marginal likelihood is

.. math::
    F = \log \mathcal N(y \mid 0, Q + \sigma^2 I)
        - \tfrac{1}{2\sigma^2} \operatorname{tr}(K_{nn} - Q).

With :math:`K_{mm} = LL^\top`, :math:`\hat A = L^{-1}K_{mn}` (one triangular
solve), :math:`A = \hat A\hat A^\top` (one ``syrk``), :math:`B = I + A/\sigma^2 =
L_B L_B^\top` and :math:`c_1 = L_B^{-1}\hat A y`,

.. math::
    F = -\tfrac n2 \log 2\pi\sigma^2 - \sum_i \log (L_B)_{ii}
        - \tfrac{y^\top y}{2\sigma^2} + \tfrac{\lVert c_1\rVert^2}{2\sigma^4}
        - \tfrac{\operatorname{tr} K_{nn} - \operatorname{tr} A}{2\sigma^2},

O(n m² + m³) time and O(n m) memory per evaluation. The gradient follows by
the chain rule, written in the whitened space of L so that no sum of large
terms of :math:`K_{mm}^{-1}` cancels when :math:`K_{mm}` is ill-conditioned:
with :math:`v = B^{-1} \hat A y`, :math:`M = -\tfrac12 B^{-1} - vv^\top/2\sigma^4`
and :math:`P = M + \tfrac12 I`,

.. math::
    \frac{\partial F}{\partial K_{nm}} = \tfrac{2}{\sigma^2}\hat A^\top P L^{-1}
        + \tfrac{1}{\sigma^4} y\, v^\top L^{-1}, \qquad
    \frac{\partial F}{\partial K_{mm}} = L^{-\top}\Big(P - \tfrac{A}{2\sigma^2}\Big)L^{-1},

    \frac{\partial F}{\partial \sigma^2} = -\tfrac{n}{2\sigma^2}
        - \tfrac{\langle M, A\rangle}{\sigma^4} + \tfrac{y^\top y}{2\sigma^4}
        - \tfrac{(\hat A y)^\top v}{\sigma^6}
        + \tfrac{\operatorname{tr} K_{nn} - \operatorname{tr} A}{2\sigma^4},

and those weights are contracted with each kernel's elementwise derivatives
(:func:`~wheelgp.sparse.covariance.cross_covariance`), for the hyperparameters
and, optionally, the inducing inputs. When Z = X the bound is the exact log
marginal likelihood (up to the jitter on :math:`K_{mm}`).
"""

from __future__ import annotations

import copy
import math

import numpy as np
from scipy.linalg import blas, solve_triangular
from scipy.optimize import minimize
from sklearn.base import BaseEstimator, RegressorMixin

from wheelgp.gp.runs import RunBlocks
from wheelgp.sparse.blocknoise import BlockState, sgpr_bound_runs
from wheelgp.sparse.covariance import cholesky_lower, cross_covariance, jittered_kmm
from wheelgp.sparse.inducing import initial_inducing

__all__ = ["SparseGPRegressor", "nystrom_residual", "sgpr_bound"]


class _State:
    """The factorisations of one bound evaluation (shared by the bound, its gradient
    and the predictions)."""

    def __init__(self, kernel, X, y, Z, jitter):
        X = np.asarray(X, dtype=float)
        self.y = y = np.asarray(y, dtype=float)
        Z = np.asarray(Z, dtype=float)
        self.n = n = X.shape[0]
        self.nm = nm = cross_covariance(kernel, X, Z)
        self.mm = mm = cross_covariance(kernel, Z, Z)
        self.s2 = s2 = float(nm.N)
        if not s2 > 0:
            raise ValueError("sparse GP: the kernel needs a WhiteKernel noise term (sigma^2 > 0)")
        self.L, self.Ah = L, Ah = _whitened(nm, mm, jitter)
        # A = Ah Ah^T = L^-1 Psi L^-T from one syrk; forming Psi = K_mn K_nm first
        # would save the triangular solve but loses digits in proportion to
        # cond(K_mm), which the optimiser's line search notices
        A = blas.dsyrk(1.0, Ah, lower=1)
        self.A = A = A + np.tril(A, -1).T
        B = A / s2
        B[np.diag_indices(A.shape[0])] += 1.0
        self.LB = LB = cholesky_lower(B, "I + A / sigma^2")
        self.Lb = Lb = Ah @ y  # L^-1 K_mn y
        self.c1 = c1 = solve_triangular(LB, Lb, lower=True)
        self.yy = yy = float(y @ y)
        self.trK = trK = _prior_trace(nm, n)
        self.trA = trA = float(np.trace(A))
        self.bound = (
            -0.5 * n * math.log(2.0 * math.pi * s2)
            - float(np.log(np.diagonal(LB)).sum())
            - 0.5 * yy / s2
            + 0.5 * float(c1 @ c1) / s2**2
            - 0.5 * (trK - trA) / s2
        )


def _whitened(nm, mm, jitter):
    """``(L, Ah)``: the Cholesky factor of the jittered K_mm (``mm``) and
    Ah = L^-1 K_mn (m×n) for the rows' cross-covariance ``nm``."""
    L = cholesky_lower(jittered_kmm(mm, jitter), "K_mm")
    return L, solve_triangular(L, nm.K.T, lower=True, check_finite=False)


def _prior_trace(nm, n: int) -> float:
    """tr K_nn of the n rows of the cross-covariance ``nm`` (the noise excluded)."""
    return float(np.sum(nm.D)) if np.ndim(nm.D) else n * float(nm.D)


def nystrom_residual(kernel, X, Z, jitter=1e-6) -> float:
    r""":math:`\operatorname{tr}(K_{nn} - Q_{nn}) / n`: the prior variance a row keeps that
    the inducing inputs ``Z`` do not explain (the noise excluded), the mean of
    what the bound's trace term charges at :math:`1/2\sigma^2` a row."""
    X, Z = np.asarray(X, dtype=float), np.asarray(Z, dtype=float)
    nm = cross_covariance(kernel, X, Z)
    _, Ah = _whitened(nm, cross_covariance(kernel, Z, Z), jitter)
    trA = float(np.einsum("ij,ij->", Ah, Ah))
    return max(_prior_trace(nm, X.shape[0]) - trA, 0.0) / X.shape[0]


def _white_noise_index(kernel) -> int | None:
    """Position in ``kernel.theta`` of its one free ``WhiteKernel`` noise level, or None."""
    from sklearn.gaussian_process.kernels import WhiteKernel

    params = kernel.get_params()
    found, position = [], 0
    for h in kernel.hyperparameters:
        if h.fixed:
            continue
        owner = params.get(h.name.removesuffix("__noise_level"), kernel)
        if h.name.endswith("noise_level") and isinstance(owner, WhiteKernel):
            found.append(position)
        position += h.n_elements
    return found[0] if len(found) == 1 else None


def sgpr_bound(kernel, X, y, Z, jitter=1e-6, eval_gradient=False, inducing_gradient=False):
    """The collapsed bound F of ``kernel`` (at its current θ) for (X, y) with inducing inputs Z.

    Parameters
    ----------
    kernel : sklearn kernel with a ``WhiteKernel`` noise term
        (see :func:`~wheelgp.sparse.covariance.cross_covariance` for what is supported).
    X : ndarray (n, d); y : ndarray (n,); Z : ndarray (m, d)
    jitter : float
        added to the diagonal of :math:`K_{mm}`, relative to its mean diagonal.
    eval_gradient : bool
        also return dF/dθ in ``kernel.theta`` order (log space).
    inducing_gradient : bool
        also return dF/dZ (m, d) (needs ``eval_gradient``).

    Returns
    -------
    F, or (F, dF/dθ) or (F, dF/dθ, dF/dZ).
    """
    Z = np.asarray(Z, dtype=float)
    st = _State(kernel, X, y, Z, jitter)
    F = st.bound
    if not eval_gradient:
        return F
    nm, mm, L, LB, A, Ah, Lb, s2, n = (st.nm, st.mm, st.L, st.LB, st.A, st.Ah, st.Lb, st.s2, st.n)
    yy, trK, trA, y, m = st.yy, st.trK, st.trA, st.y, A.shape[0]
    # every m×m weight in the whitened space of L (no explicit K_mm^-1 sums whose
    # terms cancel when K_mm is ill-conditioned), then mapped back once by L^-1
    I_m = np.eye(m)
    Linv = solve_triangular(L, I_m, lower=True)
    LBinv = solve_triangular(LB, I_m, lower=True)
    Binv = LBinv.T @ LBinv
    v = Binv @ Lb  # L^T Sigma^-1 b
    vv = np.outer(v, v) / (2.0 * s2**2)
    Md = -0.5 * Binv - vv  # L^T (dF/dSigma) L
    P = Md + 0.5 * I_m  # sigma^2 L^T (dF/dPsi) L
    dKmm = Linv.T @ (P - A / (2.0 * s2)) @ Linv
    dKmm = 0.5 * (dKmm + dKmm.T)
    # dF/dK_nm = 2 K_nm L^-T P L^-1 / sigma^2 + y v^T L^-1 / sigma^4, K_nm L^-T = Ah^T
    W = Ah.T @ ((2.0 / s2) * (P @ Linv))
    # W += y u^T in place: W.T is Fortran-ordered, so dger updates it without a copy
    W = blas.dger(1.0, (Linv.T @ v) / s2**2, y, a=W.T, overwrite_a=1).T
    d_s2 = (
        -0.5 * n / s2
        - float(np.vdot(Md, A)) / s2**2
        + 0.5 * yy / s2**2
        - float(Lb @ v) / s2**3
        + 0.5 * (trK - trA) / s2**2
    )
    w = np.full(n, -0.5 / s2)
    # the jitter is jitter · mean(k(z, z)): its derivative is a weight on K_mm's diagonal
    w_mm = np.full(m, jitter * float(np.trace(dKmm)) / m)
    grad = np.asarray(nm.grad(W, w, d_s2), dtype=float) + np.asarray(
        mm.grad(dKmm, w_mm, 0.0), dtype=float
    )
    if not inducing_gradient:
        return F, grad
    gZ = _add_z(nm.grad_Z(W), 2.0 * _as_z(mm.grad_Z(dKmm), Z.shape))
    return F, grad, _as_z(gZ, Z.shape)


def _as_z(g, shape):
    return np.zeros(shape) if np.ndim(g) == 0 else np.asarray(g, dtype=float)


def _add_z(a, b):
    return b if np.ndim(a) == 0 else a + b


class SparseGPRegressor(RegressorMixin, BaseEstimator):
    """SGPR with sklearn's regressor interface (``fit``, ``predict(return_std=True)``).

    Parameters
    ----------
    kernel : sklearn kernel
        starting structure and hyperparameters (its bounds are the search box);
        must contain a ``WhiteKernel`` noise term.
    n_inducing : int
        m, the number of inducing inputs (capped at the number of rows).
    inducing_init : {"greedy_variance", "kmeans", "random"}
        how Z is chosen from the rows (:func:`~wheelgp.sparse.inducing.initial_inducing`).
    optimize_inducing : bool
        also optimise Z with the hyperparameters (m·d more parameters).
    max_iter : int
        L-BFGS-B iterations (0: keep the starting hyperparameters).
    jitter : float
        relative jitter on the diagonal of K_mm.
    normalize_y : bool
        standardise the target before fitting, as sklearn's GP.
    random_state : int
        seeds the inducing-point initialisation.
    inducing_points : ndarray (m, d), optional
        start from these inducing inputs instead of ``inducing_init``.
    run_term : RunTerm, optional
        with the rows' ``runs`` and ``steps`` given to ``fit``, the noise is
        blockdiag(σ² I + k_run) (:mod:`wheelgp.sparse.blocknoise`) and the run
        term's hyperparameters are optimised with the kernel's, starting here.

    Attributes
    ----------
    kernel_, inducing_points_, log_marginal_likelihood_value_ (the bound F at
    the fitted θ), n_evaluations_, n_iter_, run_term_ (the fitted run term or
    None), new_run_variance (its prior variance at a row of a new run, in target units).
    """

    def __init__(
        self,
        kernel=None,
        n_inducing=256,
        inducing_init="greedy_variance",
        optimize_inducing=False,
        max_iter=50,
        jitter=1e-6,
        normalize_y=True,
        random_state=0,
        inducing_points=None,
        run_term=None,
    ):
        self.kernel = kernel
        self.n_inducing = n_inducing
        self.inducing_init = inducing_init
        self.optimize_inducing = optimize_inducing
        self.max_iter = max_iter
        self.jitter = jitter
        self.normalize_y = normalize_y
        self.random_state = random_state
        self.inducing_points = inducing_points
        self.run_term = run_term

    def fit(self, X, y, runs=None, steps=None):
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=float).ravel()
        if self.kernel is None:
            raise ValueError("SparseGPRegressor needs a kernel")
        blocks = None
        if self.run_term is not None:
            if runs is None or steps is None:
                raise ValueError("SparseGPRegressor: run_term needs the rows' runs and steps")
            blocks = RunBlocks(runs, steps)
            if blocks.n != len(y):
                raise ValueError(f"SparseGPRegressor: {len(y)} rows but {blocks.n} runs/steps")
        term0 = self.run_term
        n_run = 3 if blocks is not None else 0
        if self.normalize_y:
            self._y_mean = float(y.mean())
            self._y_std = float(y.std()) or 1.0
        else:
            self._y_mean, self._y_std = 0.0, 1.0
        yn = (y - self._y_mean) / self._y_std
        kernel = copy.deepcopy(self.kernel)
        if self.inducing_points is not None:
            Z = np.array(self.inducing_points, dtype=float)
        else:
            Z = initial_inducing(X, self.n_inducing, self.inducing_init, kernel, self.random_state)
        bounds = kernel.bounds
        n_theta = len(kernel.theta)
        if n_run:
            bounds = np.vstack([bounds, term0.bounds])
        shape = Z.shape
        self.n_evaluations_ = 0

        def objective(params):
            self.n_evaluations_ += 1
            k = kernel.clone_with_theta(params[:n_theta])
            start = n_theta + n_run
            Zp = params[start:].reshape(shape) if self.optimize_inducing else Z
            try:
                if n_run:
                    term = term0.with_theta(params[n_theta:start])
                    out = sgpr_bound_runs(
                        k, X, yn, Zp, blocks, term, self.jitter, True, self.optimize_inducing
                    )
                else:
                    out = sgpr_bound(k, X, yn, Zp, self.jitter, True, self.optimize_inducing)
            except np.linalg.LinAlgError:
                return np.inf, np.zeros_like(params)
            g = out[1] if not self.optimize_inducing else np.concatenate([out[1], out[2].ravel()])
            return -out[0], -g

        theta0 = kernel.theta if not n_run else np.concatenate([kernel.theta, term0.theta])
        x0 = np.clip(theta0, bounds[:, 0], bounds[:, 1])
        if self.max_iter > 0:
            x0 = self._noise_start(kernel, x0, bounds, X, Z)
        box = [tuple(b) for b in bounds]
        if self.optimize_inducing:
            x0 = np.concatenate([x0, Z.ravel()])
            box += [(None, None)] * Z.size
        self.n_iter_ = 0
        if self.max_iter > 0 and n_theta + n_run + (Z.size if self.optimize_inducing else 0) > 0:
            result = minimize(
                objective,
                x0,
                jac=True,
                method="L-BFGS-B",
                bounds=box,
                options={"maxiter": int(self.max_iter)},
            )
            x = result.x if np.isfinite(result.fun) else x0
            self.n_iter_ = int(result.nit)
        else:
            x = x0
        self.kernel_ = kernel.clone_with_theta(x[:n_theta])
        self.run_term_ = term0.with_theta(x[n_theta : n_theta + n_run]) if n_run else None
        start = n_theta + n_run
        self.inducing_points_ = x[start:].reshape(shape) if self.optimize_inducing else Z
        if n_run:
            self._precompute_runs(X, yn, blocks)
        else:
            self._precompute(X, yn)
        return self

    def _noise_start(self, kernel, x0, bounds, X, Z):
        r"""``x0`` with the white noise raised to the Nyström residual where it is lower.

        A start whose noise is far below what the inducing inputs leave
        unexplained (hyperparameters fitted exactly on a few hundred rows, then
        given every row) makes the trace term :math:`-\operatorname{tr}(K_{nn} -
        Q)/2\sigma^2` dominate the bound and its gradient, and the optimiser's
        first step leaves for the corner where everything is noise (every length
        scale and the noise at their upper bounds), a flat plateau it does not
        leave. From the residual the trace term costs about half a nat a row and
        the optimiser finds the bound's own balance of noise and signal.
        """
        i = _white_noise_index(kernel)
        if i is None:
            return x0
        floor = nystrom_residual(
            kernel.clone_with_theta(x0[: len(kernel.theta)]), X, Z, self.jitter
        )
        if floor <= 0.0 or math.log(floor) <= x0[i]:
            return x0
        x0 = x0.copy()
        x0[i] = min(math.log(floor), bounds[i, 1])
        return x0

    @property
    def new_run_variance(self) -> float:
        """Prior variance of the fitted run term at a row of a new run (target units)."""
        term = getattr(self, "run_term_", None)
        return 0.0 if term is None else term.new_run_variance * self._y_std**2

    def _precompute_runs(self, X, yn, blocks):
        st = BlockState(
            self.kernel_, X, yn, self.inducing_points_, blocks, self.run_term_, self.jitter, False
        )
        self._L, self._LB, self._noise = st.L, st.LB, st.s2
        # mean weights: K_mm^-1 K_mn (Q + Sigma)^-1 y = L^-T B^-1 A Sigma^-1 y
        self._mean_weights = solve_triangular(st.L, st.c, lower=True, trans="T")
        self.log_marginal_likelihood_value_ = float(st.bound)

    def _precompute(self, X, yn):
        self.run_term_ = None
        st = _State(self.kernel_, X, yn, self.inducing_points_, self.jitter)
        self._L, self._LB, self._noise = st.L, st.LB, st.s2
        # mean weights: Sigma^-1 b / sigma^2, Sigma^-1 = L^-T LB^-T LB^-1 L^-1
        v = solve_triangular(st.LB, st.c1, lower=True, trans="T")
        self._mean_weights = solve_triangular(st.L, v, lower=True, trans="T") / st.s2
        self.log_marginal_likelihood_value_ = float(st.bound)

    def predict(self, X, return_std=False):
        X = np.asarray(X, dtype=float)
        node = cross_covariance(self.kernel_, X, self.inducing_points_)
        mean = node.K @ self._mean_weights
        mean = mean * self._y_std + self._y_mean
        if not return_std:
            return mean
        a = solve_triangular(self._L, node.K.T, lower=True)
        b = solve_triangular(self._LB, a, lower=True)
        kxx = node.D if np.ndim(node.D) else np.full(X.shape[0], float(node.D))
        var = kxx - np.einsum("ij,ij->j", a, a) + np.einsum("ij,ij->j", b, b) + self._noise
        term = getattr(self, "run_term_", None)
        if term is not None:
            var = var + term.new_run_variance
        return mean, np.sqrt(np.maximum(var, 0.0)) * self._y_std
