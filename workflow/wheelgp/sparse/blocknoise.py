r"""The collapsed SGPR bound with block-diagonal noise: white noise plus the run term.

Titsias' bound holds for any noise covariance :math:`\Sigma`. With the run
term of :mod:`wheelgp.gp.runs`, :math:`\Sigma = \mathrm{blockdiag}_r(\sigma^2 I
+ K_{\text{run},r})`, one block per run, and

.. math::
    F = \log \mathcal N(y \mid 0, Q + \Sigma)
        - \tfrac12 \operatorname{tr}\big(\Sigma^{-1} (K_{nn} - Q)\big),
    \qquad Q = K_{nm} K_{mm}^{-1} K_{mn}.

With :math:`K_{mm} = LL^\top`, :math:`A = L^{-1} K_{mn}` (m×n),
:math:`S = \Sigma^{-1} A^\top` and :math:`u = \Sigma^{-1} y` (one small
Cholesky factor per run), :math:`B = I + AS = L_B L_B^\top`, :math:`b = Au`
and :math:`c = B^{-1} b`, Woodbury gives

.. math::
    F = -\tfrac n2 \log 2\pi - \tfrac12\log|\Sigma| - \log|L_B|
        - \tfrac12 (y^\top u - b^\top c)
        - \tfrac12 \Big(\sum_r \langle \Sigma_r^{-1}, K_{rr}\rangle - \langle S, A^\top\rangle\Big),

where only the within-run blocks :math:`K_{rr}` of :math:`K_{nn}` enter. With
:math:`\Gamma = (Q + \Sigma)^{-1} y = u - Sc` and :math:`g = A\Gamma`, the
gradient is

.. math::
    \frac{\partial F}{\partial K_{nm}} = \big(\Gamma g^\top + S(I - B^{-1})\big) L^{-1},
    \qquad
    \frac{\partial F}{\partial K_{mm}}
        = -\tfrac12 L^{-\top}\big(g g^\top + B - 2I + B^{-1}\big) L^{-1},

    \frac{\partial F}{\partial K_{rr}} = -\tfrac12 \Sigma_r^{-1}, \qquad
    \frac{\partial F}{\partial \Sigma_r} = \tfrac12\big(\Gamma_r\Gamma_r^\top - \Sigma_r^{-1}
        + S_r B^{-1} S_r^\top + \Sigma_r^{-1}(K_{rr} - A_r^\top A_r)\Sigma_r^{-1}\big),

contracted with the kernel's derivatives
(:func:`~wheelgp.sparse.covariance.cross_covariance`) and with those of
:math:`\Sigma_r` (white noise and the run term's three hyperparameters). No
n×n matrix is formed: O(n m² + n b m) per evaluation for runs of b rows. With
the run term at zero the bound and gradient are those of
:func:`~wheelgp.sparse.sgpr.sgpr_bound`; with Z = X it is the exact log
marginal likelihood with the run term (up to the jitter on :math:`K_{mm}`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import cho_solve, solve_triangular

from wheelgp.gp.runs import RunBlocks, RunTerm
from wheelgp.sparse.covariance import cholesky_lower, cross_covariance, jittered_kmm

__all__ = ["BlockState", "sgpr_bound_runs"]


class BlockState:
    """The factorisations of one bound evaluation with block noise (shared by the
    bound, its gradient and the predictions)."""

    def __init__(self, kernel, X, y, Z, blocks: RunBlocks, term: RunTerm | None, jitter, keep):
        X = np.asarray(X, dtype=float)
        self.y = y = np.asarray(y, dtype=float)
        self.n = n = X.shape[0]
        self.nm = nm = cross_covariance(kernel, X, Z)
        self.mm = mm = cross_covariance(kernel, Z, Z)
        self.s2 = s2 = float(nm.N)
        if not s2 > 0:
            raise ValueError("sparse GP: the kernel needs a WhiteKernel noise term (sigma^2 > 0)")
        m = mm.K.shape[0]
        self.L = L = cholesky_lower(jittered_kmm(mm, jitter), "K_mm")
        self.A = A = solve_triangular(L, nm.K.T, lower=True, check_finite=False)  # m×n
        S = np.empty((n, m))
        u = np.empty(n)
        logdet = 0.0
        tr_kff = 0.0
        self.blocks, self.term = blocks, term
        self.Sinv, self.Krr = [], []
        for r, idx in enumerate(blocks.index):
            Sr = blocks.block(term, r) if term is not None else np.zeros((len(idx), len(idx)))
            Sr[np.diag_indices(len(idx))] += s2
            Lr = cholesky_lower(Sr, f"the noise covariance of run {r}")
            logdet += 2.0 * float(np.log(np.diagonal(Lr)).sum())
            u[idx] = cho_solve((Lr, True), y[idx], check_finite=False)
            S[idx] = cho_solve((Lr, True), A[:, idx].T, check_finite=False)
            Xr = X[idx]
            node = cross_covariance(kernel, Xr, Xr)
            Sinv = cho_solve((Lr, True), np.eye(len(idx)), check_finite=False)
            tr_kff += float(np.vdot(Sinv, node.K))
            if keep:
                self.Sinv.append(Sinv)
                self.Krr.append(node)
        B = A @ S
        B = 0.5 * (B + B.T)
        B[np.diag_indices(m)] += 1.0
        self.B = B
        self.LB = LB = cholesky_lower(B, "I + A Sigma^-1 A^T")
        self.b = b = A @ u
        self.c = c = cho_solve((LB, True), b, check_finite=False)
        self.S, self.u = S, u
        tr_q = float(np.vdot(S, A.T))
        self.bound = (
            -0.5 * n * math.log(2.0 * math.pi)
            - 0.5 * logdet
            - float(np.log(np.diagonal(LB)).sum())
            - 0.5 * (float(y @ u) - float(b @ c))
            - 0.5 * (tr_kff - tr_q)
        )


def sgpr_bound_runs(
    kernel,
    X,
    y,
    Z,
    blocks: RunBlocks,
    term: RunTerm | None,
    jitter=1e-6,
    eval_gradient=False,
    inducing_gradient=False,
):
    """The collapsed bound with noise blockdiag(σ² I + k_run) (module docstring).

    Parameters
    ----------
    kernel : sklearn kernel with a ``WhiteKernel`` noise term
    X : ndarray (n, d); y : ndarray (n,); Z : ndarray (m, d)
    blocks : RunBlocks of the n rows; term : RunTerm or None (white noise only)
    jitter : float
        added to the diagonal of :math:`K_{mm}`, relative to its mean diagonal.
    eval_gradient : bool
        also return dF/dθ: the kernel's θ, then (with a term) the run term's three.
    inducing_gradient : bool
        also return dF/dZ (m, d) (needs ``eval_gradient``).
    """
    Z = np.asarray(Z, dtype=float)
    st = BlockState(kernel, X, y, Z, blocks, term, jitter, keep=eval_gradient)
    if not eval_gradient:
        return st.bound
    A, S, L, LB, m = st.A, st.S, st.L, st.LB, st.A.shape[0]
    I_m = np.eye(m)
    Linv = solve_triangular(L, I_m, lower=True)
    Binv = cho_solve((LB, True), I_m)
    Binv = 0.5 * (Binv + Binv.T)
    gamma = st.u - S @ st.c
    g = A @ gamma
    W = (np.outer(gamma, g) + S @ (I_m - Binv)) @ Linv
    dKmm = -0.5 * Linv.T @ (np.outer(g, g) + st.B - 2.0 * I_m + Binv) @ Linv
    dKmm = 0.5 * (dKmm + dKmm.T)
    d_s2 = 0.0
    d_run = np.zeros(3)
    grad_rr = None
    SB = S @ Binv
    for r, idx in enumerate(blocks.index):
        Sinv, node = st.Sinv[r], st.Krr[r]
        Ar = A[:, idx]
        inner = node.K - Ar.T @ Ar
        D = np.outer(gamma[idx], gamma[idx]) - Sinv + SB[idx] @ S[idx].T + Sinv @ inner @ Sinv
        D = 0.25 * (D + D.T)  # symmetric half
        d_s2 += float(np.trace(D))
        if term is not None:
            d_run += blocks.block_gradient(D, term, r)
        g_rr = np.asarray(node.grad(-0.5 * Sinv, None, 0.0), dtype=float)
        grad_rr = g_rr if grad_rr is None else grad_rr + g_rr
    w_mm = np.full(m, jitter * float(np.trace(dKmm)) / m)
    grad = np.asarray(st.nm.grad(W, None, d_s2), dtype=float) + np.asarray(
        st.mm.grad(dKmm, w_mm, 0.0), dtype=float
    )
    if grad_rr is not None:
        grad = grad + grad_rr
    if term is not None:
        grad = np.concatenate([grad, d_run])
    if not inducing_gradient:
        return st.bound, grad
    gW = st.nm.grad_Z(W)
    gM = st.mm.grad_Z(dKmm)
    gZ = np.zeros(Z.shape)
    if np.ndim(gW):
        gZ = gZ + gW
    if np.ndim(gM):
        gZ = gZ + 2.0 * gM
    return st.bound, grad, gZ
