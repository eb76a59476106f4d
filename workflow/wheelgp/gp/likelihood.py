r"""Gaussian-process regression with a lean exact log marginal likelihood.

sklearn's ``GaussianProcessRegressor.log_marginal_likelihood`` builds the
full gradient tensor :math:`\partial K / \partial \theta` of shape
(n, n, n_θ) and forms :math:`K^{-1}` by two triangular solves against the
identity. Both are avoidable. With :math:`K = LL^\top` (LAPACK ``potrf``),
:math:`\alpha = K^{-1} y` and :math:`K^{-1}` from ``potri`` (half the flops of
the identity solves),

.. math::
    \log p(y \mid X, \theta) = -\tfrac12 y^\top \alpha - \sum_i \log L_{ii}
        - \tfrac n2 \log 2\pi, \qquad
    \frac{\partial \log p}{\partial \theta_j}
        = \tfrac12 \sum_{ik} W_{ik} \frac{\partial K_{ik}}{\partial \theta_j},
    \quad W = \alpha\alpha^\top - K^{-1},

and every :math:`\partial K / \partial \theta_j` of the base kernels is an
elementwise function of quantities already computed for :math:`K`, so each
gradient entry is one weighted sum over the n×n matrix, never a stored
tensor. For an ARD length scale :math:`\ell_k` of a stationary kernel
:math:`k(s)`, :math:`s = \sum_k (x_k - x'_k)^2/\ell_k^2`,

.. math::
    \sum_{ij} W_{ij} \frac{\partial K_{ij}}{\partial \log \ell_k}
    = 2 \sum_i z_{ik}^2 (M\mathbf 1)_i - 2\, z_k^\top M z_k,
    \qquad M = W \circ (-2 k'(s)),\ z = x/\ell,

one matrix product for all k. Products of kernels pass :math:`W \circ K_\text{other}`
to each factor; sums pass :math:`W` unchanged.

Every matrix of the kernel arithmetic (K and its factors, W, the derivative weights) is
symmetric, so it is kept as its strict upper triangle, condensed as scipy's ``pdist``
returns it, and its diagonal: every elementwise pass (the exponentials above all) and every
weighted sum runs on half the entries, and only the final K is expanded for ``potrf``. The
weight needs only one triangle of :math:`K^{-1}`, the one ``potri`` writes.

Supported kernels: sums and products of ``RBF``, ``Matern`` (ν = 1/2, 3/2,
5/2, ∞; isotropic or ARD), ``RationalQuadratic``, ``ExpSineSquared``,
``DotProduct``, ``ConstantKernel``, ``WhiteKernel`` and
:class:`~wheelgp.kernels.OnDimension` / :class:`~wheelgp.kernels.OnColumns` wrappers of
them. Anything else (and multi-output targets) falls back to sklearn's own computation, so
:class:`FastGaussianProcessRegressor` is a drop-in replacement.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import blas, lapack
from scipy.spatial.distance import pdist, squareform
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process import kernels as sk

from wheelgp.gp.runs import RunBlocks, RunTerm, add_run_term
from wheelgp.kernels.on_dimension import OnDimension
from wheelgp.kernels.registry import (
    periodic_value,
    rational_quadratic_terms,
    spec_of,
)

__all__ = [
    "FastGaussianProcessRegressor",
    "aic",
    "bic",
    "fast_log_marginal_likelihood",
    "information_criteria",
    "supports_fast_path",
]


# --------------------------------------------------------------------------- criteria
def bic(log_marginal_likelihood: float, n_hyperparameters: int, n_samples: int) -> float:
    r"""Bayesian information criterion :math:`-2 \ln L + k \ln n` (lower is better).

    The thesis (Eq. 3.3) prints :math:`2 \ln L + k \ln n`; minimising that would
    reward a *worse* likelihood, so we use the standard sign (Schwarz 1978).
    """
    return -2.0 * float(log_marginal_likelihood) + n_hyperparameters * math.log(n_samples)


def aic(log_marginal_likelihood: float, n_hyperparameters: int) -> float:
    r"""Akaike information criterion :math:`-2 \ln L + 2k` (lower is better)."""
    return -2.0 * float(log_marginal_likelihood) + 2.0 * n_hyperparameters


def information_criteria(
    log_marginal_likelihood: float, n_hyperparameters: int, n_samples: int
) -> dict[str, float]:
    """``{"bic": ..., "aic": ...}`` for one fitted model."""
    return {
        "bic": bic(log_marginal_likelihood, n_hyperparameters, n_samples),
        "aic": aic(log_marginal_likelihood, n_hyperparameters),
    }


# --------------------------------------------------------------------------- covariances
# A symmetric n×n matrix is kept as its strict upper triangle, condensed (row by row, as
# scipy's ``pdist``: n(n-1)/2 entries), and its diagonal: every elementwise operation of
# the kernel arithmetic runs on half the entries, and only the final K is expanded.
def _condensed(A):
    """The strict upper triangle of the square C-ordered array ``A``, condensed."""
    return squareform(A, checks=False)


class _Cov:
    """A covariance matrix stored as ``scale * full + const + diag * I``.

    ``full`` is the condensed strict upper triangle of a symmetric matrix and
    ``full_diag`` its diagonal (an array, or one number for all rows). Constant and white
    kernels never need an n×n array, and an amplitude ``ConstantKernel() * k`` is a scale,
    not an elementwise pass.
    """

    __slots__ = ("full", "full_diag", "scale", "const", "diag", "owned")

    def __init__(self, full=None, scale=1.0, const=0.0, diag=0.0, owned=False, full_diag=1.0):
        self.full, self.scale, self.const, self.diag = full, scale, const, diag
        self.full_diag = full_diag
        # owned: ``full`` is a temporary no node keeps, so dense() may reuse it
        self.owned = owned

    @property
    def is_const(self):
        return self.full is None and self.diag == 0.0

    def offdiag(self):
        """The entries off the diagonal, condensed (a number when they are all equal)."""
        if self.full is None:
            return self.const
        out = self.full * self.scale if self.scale != 1.0 else self.full
        return out + self.const if self.const else out

    def dense(self, n, reuse=False):
        """The matrix as a new n×n array (``reuse``: ``full`` may be overwritten if owned)."""
        if self.full is None:
            out = np.full((n, n), self.const)
        else:
            upper = self.full
            if not (reuse and self.owned) and (self.scale != 1.0 or self.const):
                upper = upper.copy()
            if self.scale != 1.0:
                upper *= self.scale
            if self.const:
                upper += self.const
            out = squareform(upper, checks=False)
        out[np.diag_indices(n)] = self.diagonal(n)
        return out

    def diagonal(self, n):
        d = np.full(n, self.const + self.diag)
        if self.full is not None:
            d += self.scale * self.full_diag
        return d

    def scaled(self, c):
        return _Cov(self.full, self.scale * c, self.const * c, self.diag * c, False, self.full_diag)


def _add_covs(covs, n):
    fulls = [c for c in covs if c.full is not None]
    const = sum(c.const for c in covs)
    diag = sum(c.diag for c in covs)
    if not fulls:
        return _Cov(None, 1.0, const, diag)
    if len(fulls) == 1:
        f = fulls[0]
        return _Cov(f.full, f.scale, const, diag, False, f.full_diag)
    out = fulls[0].full * fulls[0].scale
    out_diag = fulls[0].full_diag * fulls[0].scale
    for c in fulls[1:]:
        if c.scale == 1.0:
            out += c.full
        else:
            out += c.scale * c.full
        out_diag = out_diag + c.scale * c.full_diag
    return _Cov(out, 1.0, const, diag, True, out_diag)


class _Weight:
    r"""The gradient weight :math:`s \cdot G \circ \mathrm{value}(m)` seen by one node.

    G is the symmetric weight of the gradient sum, kept as ``upper``: twice its strict
    upper triangle, condensed (so that a condensed inner product counts both triangles),
    and ``diag``. Products hand each factor the weight times the other factor's
    covariance; keeping that lazy lets a ``ConstantKernel`` factor cost one scalar.
    """

    __slots__ = ("upper", "diag", "s", "mult", "_matrix", "_gsum")

    def __init__(self, upper, diag, s=1.0, mult=None):
        self.upper, self.diag, self.s, self.mult = upper, diag, s, mult
        self._matrix = None
        self._gsum = None

    @classmethod
    def of_symmetric(cls, W):
        """The weight of a symmetric n×n array."""
        return cls(2.0 * _condensed(W), np.diagonal(W).copy())

    def _gsum_value(self):
        if self._gsum is None:
            self._gsum = float(self.upper.sum()) + float(self.diag.sum())
        return self._gsum

    def total(self):
        """:math:`\\sum_{ij}` of the effective weight."""
        if self.mult is None:
            return self.s * self._gsum_value()
        return self.s * self._inner(self.mult)

    def trace(self):
        if self.mult is None:
            return self.s * float(self.diag.sum())
        return self.s * float(self.diag @ self.mult.diagonal(len(self.diag)))

    def _inner(self, cov):
        out = 0.0
        if cov.full is not None:
            d = cov.full_diag
            on_diag = float(self.diag @ d) if np.ndim(d) else d * float(self.diag.sum())
            out += cov.scale * (float(self.upper @ cov.full) + on_diag)
        if cov.const:
            out += cov.const * self._gsum_value()
        if cov.diag:
            out += cov.diag * float(self.diag.sum())
        return out

    def matrix(self):
        """The effective weight's strict upper triangle (times two), condensed, once."""
        if self._matrix is None:
            if self.mult is None:
                m = self.upper * self.s if self.s != 1.0 else self.upper
            else:
                m = self.mult.offdiag() * self.upper
                if self.s != 1.0:
                    m *= self.s
            self._matrix = m
        return self._matrix

    def dot(self, F):
        """:math:`\\sum_{ij} w_{ij} F_{ij}` for a symmetric F with a zero diagonal,
        given condensed."""
        if self.mult is None:
            return self.s * float(self.upper @ F)
        return float(self.matrix() @ F)

    def times(self, cov):
        """The weight a factor sees when the other factors multiply to ``cov``."""
        if cov.is_const:
            return _Weight(self.upper, self.diag, self.s * cov.const, self.mult)
        if self.mult is None:
            return _Weight(self.upper, self.diag, self.s, cov)
        diag = self.s * self.diag * self.mult.diagonal(len(self.diag))
        return _Weight(self.matrix(), diag, 1.0, cov)


# --------------------------------------------------------------------------- nodes
class _Unsupported(Exception):
    pass


def _free(kernel, name):
    """Whether hyperparameter ``name`` of ``kernel`` is free (in theta).

    Read from the bounds attribute: sklearn's ``hyperparameters`` property
    walks ``dir()`` and costs more than a small likelihood evaluation.
    """
    bounds = getattr(kernel, name + "_bounds")
    return not (isinstance(bounds, str) and bounds == "fixed")


class _Distances:
    """Pairwise distances of the training inputs, condensed, computed once per fit.

    The optimiser evaluates the likelihood at many θ for the same X; isotropic
    kernels only rescale these.
    """

    def __init__(self, X):
        self.X = X
        self._cache = {}

    def get(self, dim, metric):
        key = (dim, metric)
        if key not in self._cache:
            if metric == "euclidean":
                self._cache[key] = np.sqrt(self.get(dim, "sqeuclidean"))
            else:
                self._cache[key] = pdist(self.inputs(dim), metric="sqeuclidean")
        return self._cache[key]

    def inputs(self, dim):
        """X, one column ``dim`` of it, or the columns of a tuple ``dim`` (``OnColumns``)."""
        if dim is None:
            return self.X
        return self.X[:, list(dim) if isinstance(dim, tuple) else [dim]]


class _Node:
    cov: _Cov

    def grad(self, w: _Weight) -> list[float]:  # pragma: no cover
        raise NotImplementedError


class _ConstantNode(_Node):
    def __init__(self, kernel):
        self.c = float(kernel.constant_value)
        self.free = _free(kernel, "constant_value")
        self.cov = _Cov(None, 1.0, self.c, 0.0)

    def grad(self, w):
        return [self.c * w.total()] if self.free else []


class _WhiteNode(_Node):
    def __init__(self, kernel):
        self.v = float(kernel.noise_level)
        self.free = _free(kernel, "noise_level")
        self.cov = _Cov(None, 1.0, 0.0, self.v)

    def grad(self, w):
        return [self.v * w.trace()] if self.free else []


class _DotProductNode(_Node):
    def __init__(self, kernel, dist, dim):
        X = dist.inputs(dim)
        self.s0sq = float(kernel.sigma_0) ** 2
        self.free = _free(kernel, "sigma_0")
        self.cov = _Cov(_condensed(X @ X.T), 1.0, self.s0sq, 0.0, full_diag=(X * X).sum(axis=1))

    def grad(self, w):
        return [2.0 * self.s0sq * w.total()] if self.free else []


class _StationaryNode(_Node):
    """A stationary base kernel (RBF, Matern ν ∈ {1/2, 3/2, 5/2}), isotropic or ARD.

    With s the squared scaled distance and k(s) the kernel (the registry
    entry's ``value``), the gradient weight of a length scale is
    φ = -2 k'(s) (``weight``) times the squared scaled coordinate difference;
    for one isotropic scale that is φ s (``weight_times_s``), computed only
    when asked. Both vanish on the diagonal (s = 0).
    """

    def __init__(self, kernel, dist, dim, spec):
        ls = np.atleast_1d(np.asarray(kernel.length_scale, dtype=float))
        self.free = _free(kernel, "length_scale")
        self.spec = spec
        self.ard = ls.size > 1
        if self.ard:
            self.Z = dist.inputs(dim) / ls
            self.s = pdist(self.Z, metric="sqeuclidean")
            r = np.sqrt(self.s) if spec.name != "RBF" else None
        else:
            self.s = dist.get(dim, "sqeuclidean") / ls[0] ** 2
            r = dist.get(dim, "euclidean") / ls[0] if spec.name != "RBF" else None
        self.r = r
        K, self.aux = spec.value(self.s, r)
        self.cov = _Cov(K)

    def grad(self, w):
        if not self.free:
            return []
        K = self.cov.full
        if not self.ard:
            return [w.dot(self.spec.weight_times_s(K, self.s, self.r, self.aux))]
        # sum_{i<j} m_ij (z_ik - z_jk)^2 with M symmetric and zero on the diagonal
        M = squareform(w.matrix() * self.spec.weight(K, self.s, self.r, self.aux), checks=False)
        quad = np.einsum("ik,ik->k", self.Z, M @ self.Z)
        return list((self.Z * self.Z).T @ M.sum(axis=1) - quad)


class _RationalQuadraticNode(_Node):
    def __init__(self, kernel, dist, dim):
        self.a = float(kernel.alpha)
        ls = float(kernel.length_scale)
        self.free_a = _free(kernel, "alpha")
        self.free_l = _free(kernel, "length_scale")
        s = dist.get(dim, "sqeuclidean") / ls**2
        K, self.logbase, self.s_over_base = rational_quadratic_terms(s, self.a)
        self.cov = _Cov(K)

    def grad(self, w):
        # rational_quadratic_gradient, summed term by term (one pass fewer)
        K = self.cov.full
        out = []
        g_l = w.dot(K * self.s_over_base) if (self.free_l or self.free_a) else 0.0
        if self.free_a:  # sklearn's theta order: alpha, then length_scale
            out.append(-self.a * w.dot(K * self.logbase) + 0.5 * g_l)
        if self.free_l:
            out.append(g_l)
        return out


class _ExpSineSquaredNode(_Node):
    r"""ExpSineSquared. On one input column, with :math:`b = 2\pi x/p`, every pairwise
    term comes from n sines and cosines (numpy's float64 sin/cos cost ~40 times an exp
    per element) as a symmetric matrix of rank 2 or 4, one matrix product:
    :math:`\sin^2(\pi d/p) = (1 - \cos(b_i - b_j))/2` and
    :math:`(\pi d/p) \sin \cos = (b_i - b_j)\sin(b_i - b_j)/4`."""

    def __init__(self, kernel, dist, dim):
        ls = float(kernel.length_scale)
        p = float(kernel.periodicity)
        self.free_l = _free(kernel, "length_scale")
        self.free_p = _free(kernel, "periodicity")
        X = dist.inputs(dim)
        self.arg_sincos = None
        if X.shape[1] == 1:
            b = (2.0 * np.pi / p) * X[:, 0]
            F = np.column_stack([np.cos(b), np.sin(b)])
            self.sin2 = _condensed(F @ F.T)  # cos(b_i - b_j)
            np.subtract(1.0, self.sin2, out=self.sin2)
            self.sin2 *= 0.5
            if self.free_p:
                # (b_i - b_j)(s_i c_j - c_i s_j) as F4_i^T B F4_j, F4 = [c, s, b s, b c]
                F4 = np.column_stack([F, b * F[:, 1], b * F[:, 0]])
                FB = np.column_stack([F4[:, 2], -F4[:, 3], F4[:, 0], -F4[:, 1]])
                self.arg_sincos = _condensed(FB @ F4.T)
                self.arg_sincos *= 0.25
        else:
            arg = (np.pi / p) * dist.get(dim, "euclidean")
            sin = np.sin(arg)
            self.sin2 = sin * sin
            if self.free_p:
                # arg * sin * cos is even in the difference, so unsigned distances do
                self.arg_sincos = (arg * np.cos(arg)) * sin
        K = periodic_value(self.sin2, ls)
        self.c = 4.0 / ls**2
        self.cov = _Cov(K)

    def grad(self, w):
        # periodic_gradient, with the factor c outside the sum
        K = self.cov.full
        out = []
        if self.free_l:
            out.append(self.c * w.dot(self.sin2 * K))
        if self.free_p:
            out.append(self.c * w.dot(self.arg_sincos * K))
        return out


class _SumNode(_Node):
    def __init__(self, kernel, dist, dim, n):
        self.k1 = _build(kernel.k1, dist, dim, n)
        self.k2 = _build(kernel.k2, dist, dim, n)
        self.cov = _add_covs([self.k1.cov, self.k2.cov], n)

    def grad(self, w):
        return self.k1.grad(w) + self.k2.grad(w)


class _ProductNode(_Node):
    def __init__(self, kernel, dist, dim, n):
        self.k1 = _build(kernel.k1, dist, dim, n)
        self.k2 = _build(kernel.k2, dist, dim, n)
        a, b = self.k1.cov, self.k2.cov
        if a.is_const:
            self.cov = b.scaled(a.const)
        elif b.is_const:
            self.cov = a.scaled(b.const)
        else:
            upper = a.offdiag() * b.offdiag()
            if np.ndim(upper) == 0:  # two constants with white noise: no full part
                upper = np.full(n * (n - 1) // 2, float(upper))
            self.cov = _Cov(upper, owned=True, full_diag=a.diagonal(n) * b.diagonal(n))

    def grad(self, w):
        return self.k1.grad(w.times(self.k2.cov)) + self.k2.grad(w.times(self.k1.cov))


_LEAF_NODES = {
    "rational_quadratic": _RationalQuadraticNode,
    "periodic": _ExpSineSquaredNode,
    "dot_product": _DotProductNode,
}


def _build(kernel, dist, dim, n) -> _Node:
    if isinstance(kernel, sk.Sum):
        return _SumNode(kernel, dist, dim, n)
    if isinstance(kernel, sk.Product):
        return _ProductNode(kernel, dist, dim, n)
    if isinstance(kernel, OnDimension):
        if dim is not None:
            raise _Unsupported("nested OnDimension")
        dim = kernel.dim if isinstance(kernel.dim, tuple) else int(kernel.dim)
        return _build(kernel.kernel, dist, dim, n)
    spec = _fast_spec(kernel)
    if spec.family == "stationary":
        return _StationaryNode(kernel, dist, dim, spec)
    if spec.family == "constant":
        return _ConstantNode(kernel)
    if spec.family == "white":
        return _WhiteNode(kernel)
    return _LEAF_NODES[spec.family](kernel, dist, dim)


def _fast_spec(kernel):
    """The registry entry of a base kernel the fast path computes, or raise _Unsupported."""
    spec = spec_of(kernel)
    if spec is None:
        detail = f"Matern nu={kernel.nu}" if isinstance(kernel, sk.Matern) else ""
        raise _Unsupported(detail or type(kernel).__name__)
    if not spec.ard_capable and np.size(getattr(kernel, "length_scale", 1.0)) > 1:
        raise _Unsupported(f"anisotropic {type(kernel).__name__}")
    return spec


def supports_fast_path(kernel: sk.Kernel) -> bool:
    """Whether :func:`fast_log_marginal_likelihood` handles ``kernel`` itself."""
    try:
        _check_supported(kernel)
    except _Unsupported:
        return False
    return True


def _check_supported(kernel):
    if isinstance(kernel, (sk.Sum, sk.Product)):
        _check_supported(kernel.k1)
        _check_supported(kernel.k2)
    elif isinstance(kernel, OnDimension):
        if isinstance(kernel.kernel, OnDimension):
            raise _Unsupported("nested OnDimension")
        _check_supported(kernel.kernel)
    else:
        _fast_spec(kernel)


_TRIANGLE_WEIGHTS: dict[int, np.ndarray] = {}


def _triangle_weights(n):
    """Fortran-ordered n×n array: -2 below the diagonal, -1 on it, 0 above."""
    if n not in _TRIANGLE_WEIGHTS:
        if len(_TRIANGLE_WEIGHTS) >= 2:
            _TRIANGLE_WEIGHTS.pop(next(iter(_TRIANGLE_WEIGHTS)))
        w = np.tril(np.full((n, n), -2.0), -1)
        w[np.diag_indices(n)] = -1.0
        _TRIANGLE_WEIGHTS[n] = np.asfortranarray(w)
    return _TRIANGLE_WEIGHTS[n]


def fast_log_marginal_likelihood(
    kernel,
    X,
    y,
    alpha=1e-10,
    eval_gradient=False,
    distances=None,
    run_blocks: RunBlocks | None = None,
    run_term: RunTerm | None = None,
):
    r"""Log marginal likelihood of ``kernel`` (at its current θ) for (X, y).

    Parameters
    ----------
    kernel : sklearn Kernel
        A kernel for which :func:`supports_fast_path` is True.
    X : ndarray of shape (n_samples, n_features)
    y : ndarray of shape (n_samples,)
        Target as the regressor sees it (already normalised if normalize_y).
    alpha : float or ndarray of shape (n_samples,)
        Added to the diagonal of K, as in sklearn.
    eval_gradient : bool
        Also return the gradient with respect to ``kernel.theta`` (log space).
    distances : _Distances, optional
        Cache of pairwise distances of X, reused across calls with the same X.
    run_blocks, run_term : RunBlocks and RunTerm, optional
        The rows' runs and the run term's hyperparameters
        (:mod:`wheelgp.gp.runs`): the block-diagonal :math:`k_\text{run}` is
        added to K and its three log hyperparameters are appended to the gradient.

    Returns
    -------
    lml : float
    grad : ndarray of shape (n_dims,) (n_dims + 3 with a run term), only if eval_gradient
        ``(-inf, zeros)`` when K + alpha·I is not positive definite, as sklearn.
    """
    X = np.asarray(X, dtype=float)
    n = X.shape[0]
    dist = distances if distances is not None else _Distances(X)
    node = _build(kernel, dist, None, n)
    K = node.cov.dense(n, reuse=True)
    K[np.diag_indices(n)] += alpha
    n_term = add_run_term(K, run_blocks, run_term)
    # K is symmetric, so its C-contiguous buffer is also the Fortran-ordered K:
    # LAPACK factors it in place without a copy.
    # clean=0: zeroing the other triangle inside the wrapper costs a third of
    # the factorisation; the triangle mask below does it in one pass.
    c, info = lapack.dpotrf(K.T, lower=1, clean=0, overwrite_a=1)
    if info != 0:
        return (-np.inf, np.zeros(kernel.n_dims + n_term)) if eval_gradient else -np.inf
    a, info = lapack.dpotrs(c, y, lower=1)
    diag_L = np.diagonal(c)
    lml = -0.5 * float(y @ a) - float(np.log(diag_L).sum()) - 0.5 * n * math.log(2.0 * math.pi)
    if not eval_gradient:
        return lml
    inv, info = lapack.dpotri(c, lower=1, overwrite_c=1)
    if info != 0:
        return -np.inf, np.zeros(kernel.n_dims + n_term)
    # inv holds the lower (Fortran) triangle of K^-1 (the other triangle is left over
    # from K): weighted by -2 below the diagonal and -1 on it, plus 2 alpha alpha^T, the
    # strict triangle holds 2 W, W = alpha alpha^T - K^-1, and the diagonal W + alpha^2
    # (the upper triangle of the C-ordered G.T)
    np.multiply(inv, _triangle_weights(n), out=inv)
    G = blas.dger(2.0, a, a, a=inv, overwrite_a=1)
    w_diag = np.diagonal(G) - a * a
    grad = 0.5 * np.asarray(node.grad(_Weight(_condensed(G.T), w_diag)), dtype=float)
    if n_term:  # the run term reads blocks of a full weight in one-triangle form
        upper = np.triu(G.T, 1)
        upper[np.diag_indices(n)] = w_diag
        grad = np.concatenate([grad, 0.5 * run_blocks.gradient(upper, run_term)])
    return lml, grad


def _dense_log_marginal_likelihood(kernel, X, y, alpha, eval_gradient, run_blocks, run_term):
    """The same value and gradient from the kernel's own K and gradient tensor
    (kernels the fast path does not cover, with a run term)."""
    if eval_gradient:
        K, dK = kernel(X, eval_gradient=True)
    else:
        K = kernel(X)
    K = np.array(K, dtype=float)
    K[np.diag_indices_from(K)] += alpha
    n_grad = kernel.n_dims + add_run_term(K, run_blocks, run_term)
    try:
        L = np.linalg.cholesky(K)
    except np.linalg.LinAlgError:
        return (-np.inf, np.zeros(n_grad)) if eval_gradient else -np.inf
    from scipy.linalg import cho_solve

    a = cho_solve((L, True), y)
    n = len(y)
    lml = (
        -0.5 * float(y @ a) - float(np.log(np.diagonal(L)).sum()) - 0.5 * n * math.log(2 * math.pi)
    )
    if not eval_gradient:
        return lml
    W = np.outer(a, a) - cho_solve((L, True), np.eye(n))
    grad = 0.5 * np.einsum("ij,ijk->k", W, dK)
    return lml, np.concatenate([grad, 0.5 * run_blocks.gradient(W, run_term)])


# --------------------------------------------------------------------------- regressor
class FastGaussianProcessRegressor(GaussianProcessRegressor):
    """sklearn's ``GaussianProcessRegressor`` with the lean likelihood above.

    Same constructor, attributes and results (value and gradient equal to
    sklearn's to rounding); every GP fit in the project uses it. Kernels or
    targets the fast path does not cover use sklearn's computation.

    ``run_term`` (a :class:`~wheelgp.gp.runs.RunTerm`, the start of its
    hyperparameters) adds the block-diagonal run term of
    :mod:`wheelgp.gp.runs` to the training covariance when ``fit`` is given the
    rows' ``runs`` and ``steps``; its hyperparameters are optimised with the
    kernel's (appended to θ, started from ``run_term`` at every optimiser
    start) and the fitted ones are ``run_term_``. ``kernel_`` stays the
    regression kernel. The posterior weights (``L_``, ``alpha_``) include the
    term; :meth:`predict` treats every row as a row of a new run: the term adds
    :attr:`new_run_variance` to the predictive variance and nothing to the mean.
    """

    def __init__(
        self,
        kernel=None,
        *,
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
        )
        self.run_term = run_term

    def fit(self, X, y, runs=None, steps=None):
        """Fit on (X, y); ``runs``/``steps`` (one per row) are needed with a ``run_term``."""
        self._wheelgp_runs = None
        self.run_term_ = None
        if self.run_term is None:
            return super().fit(X, y)
        if runs is None or steps is None:
            raise ValueError(
                "FastGaussianProcessRegressor: run_term needs the rows' runs and steps"
            )
        if len(runs) != len(y) or len(steps) != len(y):
            raise ValueError(
                f"FastGaussianProcessRegressor: {len(y)} rows but {len(runs)} runs and "
                f"{len(steps)} steps"
            )
        self._wheelgp_runs = RunBlocks(runs, steps)
        self.run_term_ = self.run_term
        self._wheelgp_best_run = None
        super().fit(X, y)
        if self._wheelgp_best_run is not None:
            self.run_term_ = self.run_term.with_theta(self._wheelgp_best_run[1])
        self._wheelgp_best_run = None
        # the posterior weights with the run term in
        K = self.kernel_(self.X_train_)
        K[np.diag_indices_from(K)] += self.alpha
        self._wheelgp_runs.add_to(K, self.run_term_)
        self.L_ = np.linalg.cholesky(K)
        from scipy.linalg import cho_solve

        self.alpha_ = cho_solve((self.L_, True), self.y_train_, check_finite=False)
        return self

    def _constrained_optimization(self, obj_func, initial_theta, bounds):
        runs = getattr(self, "_wheelgp_runs", None)
        if runs is None:
            return super()._constrained_optimization(obj_func, initial_theta, bounds)
        k = len(initial_theta)
        theta0 = np.concatenate([initial_theta, self.run_term.theta])
        box = np.vstack([bounds, self.run_term.bounds])
        theta, value = super()._constrained_optimization(obj_func, theta0, box)
        best = self._wheelgp_best_run
        if best is None or value < best[0]:
            self._wheelgp_best_run = (float(value), np.asarray(theta[k:], dtype=float))
        return theta[:k], value

    @property
    def new_run_variance(self) -> float:
        r"""Prior variance of the fitted run term at a row of a new run, in target units
        (0 without a run term): :math:`(\sigma_0^2 + \sigma_1^2)` times the target
        variance when ``normalize_y``."""
        term = getattr(self, "run_term_", None)
        if term is None:
            return 0.0
        scale = float(np.ravel(self._y_train_std)[0]) ** 2
        return term.new_run_variance * scale

    def predict(self, X, return_std=False, return_cov=False):
        out = super().predict(X, return_std=return_std, return_cov=return_cov)
        extra = self.new_run_variance
        if not extra or not (return_std or return_cov):
            return out
        mean, spread = out
        if return_std:
            return mean, np.sqrt(spread**2 + extra)
        spread = np.array(spread, copy=True)
        spread[np.diag_indices(spread.shape[0])] += extra
        return mean, spread

    def log_marginal_likelihood(self, theta=None, eval_gradient=False, clone_kernel=True):
        """sklearn's method; with a run term in the fit, ``theta`` is the kernel's θ
        (the fitted run term is used) or θ followed by the run term's three log
        hyperparameters (the gradient then covers them too)."""
        if theta is None:
            return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
        theta, runs, term, extended = self._split_theta(theta)
        y = self.y_train_
        if y.ndim == 2 and y.shape[1] == 1:
            y = y[:, 0]
        fast = self._kernel_facts()[2]
        if runs is None and (y.ndim != 1 or not fast):
            return super().log_marginal_likelihood(theta, eval_gradient, clone_kernel)
        if runs is not None and y.ndim != 1:
            raise ValueError("FastGaussianProcessRegressor: a run term needs a 1-D target")
        kernel, dist = self._kernel_and_distances(theta, clone_kernel)
        y = np.ascontiguousarray(y, dtype=float)
        if fast:
            out = fast_log_marginal_likelihood(
                kernel, dist.X, y, self.alpha, eval_gradient, dist, runs, term
            )
        else:
            out = _dense_log_marginal_likelihood(
                kernel, dist.X, y, self.alpha, eval_gradient, runs, term
            )
        return self._kernel_gradient(out, eval_gradient, runs, extended, len(theta))

    def _kernel_facts(self) -> tuple[list, int, bool]:
        """``(theta plan, length of θ, fast path covers it)`` of ``kernel_``, worked out once
        per fitted kernel: θ changes its values, never its structure (nor a clone's at θ),
        and sklearn's own answers walk ``dir()`` on every call."""
        cached = getattr(self, "_wheelgp_kernel_facts", None)
        if cached is None or cached[0] is not self.kernel_:
            plan = _theta_plan(self.kernel_)
            size = sum(n for _, _, n, _ in plan)
            cached = (self.kernel_, plan, size, supports_fast_path(self.kernel_))
            self._wheelgp_kernel_facts = cached
        return cached[1:]

    def _kernel_gradient(self, out, eval_gradient: bool, runs, extended: bool, n_dims: int):
        """A likelihood call's ``out`` as the caller's ``theta`` asks: with a run term in the
        fit and the kernel's θ alone (not ``extended``), the gradient of the kernel's part."""
        if eval_gradient and runs is not None and not extended:
            return out[0], out[1][:n_dims]
        return out

    def _split_theta(self, theta):
        """``(kernel θ, run blocks, run term, extended)`` of a likelihood call's ``theta``:
        with a run term in the fit, ``theta`` is the kernel's θ (the fitted term is used)
        or θ followed by the term's three log hyperparameters (``extended``)."""
        runs = getattr(self, "_wheelgp_runs", None)
        if runs is None:
            return theta, None, None, False
        theta = np.asarray(theta, dtype=float)
        k = self._kernel_facts()[1]
        if len(theta) == k + 3:
            return theta[:k], runs, self.run_term.with_theta(theta[k:]), True
        return theta, runs, self.run_term_, False

    def _kernel_and_distances(self, theta, clone_kernel: bool):
        """The fitted kernel at ``theta`` and the training inputs' cached distances."""
        kernel = self.kernel_
        if clone_kernel:
            kernel = kernel.clone_with_theta(theta)
        else:
            self._set_theta(theta)
        dist = getattr(self, "_wheelgp_distances", None)
        if dist is None or dist.X is not self.X_train_:
            dist = _Distances(np.asarray(self.X_train_, dtype=float))
            self._wheelgp_distances = dist
        return kernel, dist

    def _set_theta(self, theta):
        """``kernel_.theta = theta`` without sklearn's per-call ``dir()`` walks."""
        plan, size, _ = self._kernel_facts()
        theta = np.asarray(theta, dtype=float)
        if size != len(theta):
            self.kernel_.theta = theta  # let sklearn raise its own error
            return
        i = 0
        for obj, name, size, is_array in plan:
            value = np.exp(theta[i : i + size])
            setattr(obj, name, value if is_array else float(value[0]))
            i += size

    def __getstate__(self):
        state = dict(super().__getstate__())
        # caches: the distances are n×n, the kernel's facts refer to kernel_ by identity
        state.pop("_wheelgp_distances", None)
        state.pop("_wheelgp_kernel_facts", None)
        state.pop("_wheelgp_runs", None)
        return state


def _theta_plan(kernel):
    """(kernel object, attribute, n_elements, is_array) for each theta block, in
    sklearn's theta order (k1 before k2; a kernel's hyperparameters sorted by name)."""
    if isinstance(kernel, (sk.Sum, sk.Product)):
        return _theta_plan(kernel.k1) + _theta_plan(kernel.k2)
    if isinstance(kernel, OnDimension):
        return _theta_plan(kernel.kernel)
    plan = []
    for h in kernel.hyperparameters:
        if not h.fixed:
            plan.append((kernel, h.name, h.n_elements, h.n_elements > 1))
    return plan
