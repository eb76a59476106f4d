r"""Cross-covariances :math:`K(X, Z)` of the project's kernels and their derivatives.

The sparse GP needs, for a kernel expression and inputs X (n rows) and Z (m
inducing points), three things and never an n×n matrix:

* the cross-covariance :math:`K_{XZ}` (n×m, white noise excluded: it is zero
  between distinct points), the diagonal :math:`k(x_i, x_i)` of the noise-free
  part, and the noise variance :math:`\sigma^2` (the coefficient of
  :math:`\delta_{xx'}`);
* for weights :math:`W` (n×m), :math:`w` (n) and :math:`w_\sigma` (scalar), the
  contraction :math:`\sum_{ij} W_{ij}\,\partial K_{ij}/\partial\theta_k
  + \sum_i w_i\,\partial k(x_i,x_i)/\partial\theta_k
  + w_\sigma\,\partial\sigma^2/\partial\theta_k` for every log-hyperparameter
  :math:`\theta_k`, in sklearn's ``kernel.theta`` order;
* :math:`\sum_{ij} W_{ij}\,\partial K_{ij}/\partial Z` (m×d), for optimising the
  inducing inputs.

The elementwise covariances and derivatives are the base-kernel registry's
(:mod:`wheelgp.kernels.registry`, shared with the fast likelihood and
:func:`wheelgp.gp.cross_covariance`); this module only contracts them with
the weights, so no n×m×n_θ tensor is formed (that tensor is what
:func:`wheelgp.gp.cross_covariance` returns, 20k × 512 × 8 hyperparameters
= 650 MB). A contraction costs a few passes over an n×m array plus, for ARD
length scales, one n×m by m×d product. Sums pass the weights unchanged; a
product hands each factor the weights times the other factor's values.

:func:`cross_covariance` is the one entry point; everything else is private.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lapack
from sklearn.gaussian_process import kernels as sk

from wheelgp.kernels.on_dimension import OnDimension
from wheelgp.kernels.registry import (
    periodic_gradient,
    periodic_value,
    rational_quadratic_gradient,
    rational_quadratic_terms,
    spec_of,
)

__all__ = ["cholesky_lower", "cross_covariance", "jittered_kmm"]


def _free(kernel, name):
    bounds = getattr(kernel, name + "_bounds")
    return not (isinstance(bounds, str) and bounds == "fixed")


def _total(W):
    if W is None:
        return 0.0
    return float(np.sum(W))


def _times(W, F):
    """Weight seen by one factor: ``W`` times the other factor's values ``F``."""
    if W is None:
        return None
    if np.ndim(F) == 0:
        return None if F == 0 else W * float(F)
    return W * F


def _sqdist(A, B, same=False):
    """Squared Euclidean distances between the rows of A (n×d) and B (m×d)
    (exact zeros on the diagonal when ``same``: B is A)."""
    s = A @ B.T
    s *= -2.0
    s += np.einsum("ij,ij->i", A, A)[:, None]
    s += np.einsum("ij,ij->i", B, B)[None, :]
    np.maximum(s, 0.0, out=s)
    if same:
        s[np.diag_indices(A.shape[0])] = 0.0
    return s


class _Node:
    """Values ``K`` (n×m or scalar), ``D`` (n or scalar), ``N`` (scalar noise)."""

    K = 0.0
    D = 0.0
    N = 0.0
    cols: list | None = None

    def grad(self, W, w, wn) -> list[float]:  # pragma: no cover
        raise NotImplementedError

    def grad_Z(self, W):
        return 0.0


class _Constant(_Node):
    def __init__(self, kernel):
        self.c = float(kernel.constant_value)
        self.free = _free(kernel, "constant_value")
        self.K = self.D = self.c

    def grad(self, W, w, wn):
        return [self.c * (_total(W) + _total(w))] if self.free else []


class _White(_Node):
    def __init__(self, kernel):
        self.v = float(kernel.noise_level)
        self.free = _free(kernel, "noise_level")
        self.N = self.v

    def grad(self, W, w, wn):
        return [self.v * float(wn)] if self.free else []


class _DotProduct(_Node):
    def __init__(self, kernel, X, Z, cols):
        self.s0sq = float(kernel.sigma_0) ** 2
        self.free = _free(kernel, "sigma_0")
        self.X, self.cols = X, cols
        self.K = X @ Z.T + self.s0sq
        self.D = np.einsum("ij,ij->i", X, X) + self.s0sq

    def grad(self, W, w, wn):
        return [2.0 * self.s0sq * (_total(W) + _total(w))] if self.free else []

    def grad_Z(self, W):
        return 0.0 if W is None else W.T @ self.X


class _Stationary(_Node):
    """RBF, Matern (ν = 1/2, 3/2, 5/2), isotropic or ARD, and RationalQuadratic.

    With :math:`s = \\sum_k (x_k - z_k)^2/\\ell_k^2` and :math:`\\varphi = -2\\,dk/ds`,
    :math:`\\partial k/\\partial\\log\\ell_k = \\varphi\\,(x_k-z_k)^2/\\ell_k^2` and
    :math:`\\partial k/\\partial z_k = \\varphi\\,(x_k - z_k)/\\ell_k^2`.
    """

    def __init__(self, kernel, X, Z, cols, spec, same):
        ls = np.atleast_1d(np.asarray(kernel.length_scale, dtype=float))
        self.free_l = _free(kernel, "length_scale")
        self.spec, self.cols, self.ls = spec, cols, ls
        self.rq = spec.family == "rational_quadratic"
        self.ard = ls.size > 1
        self.Xs, self.Zs = X / ls, Z / ls
        self.s = _sqdist(self.Xs, self.Zs, same)
        if self.rq:
            self.a = float(kernel.alpha)
            self.free_a = _free(kernel, "alpha")
            self.K, self.log_base, self.s_over_base = rational_quadratic_terms(self.s, self.a)
        else:
            self.r = np.sqrt(self.s)
            self.K, self.aux = spec.value(self.s, self.r)
        self.D = 1.0

    def _phi(self):
        if self.rq:
            return self.K * np.exp(-self.log_base)
        return self.spec.weight(self.K, self.s, self.r, self.aux)

    def grad(self, W, w, wn):
        n_rq = int(self.rq and self.free_a)
        if W is None:
            return [0.0] * ((self.ls.size if self.free_l else 0) + n_rq)
        out = []
        if self.rq:  # sklearn's theta order: alpha, length_scale
            d_alpha, d_ls = rational_quadratic_gradient(
                self.K, self.log_base, self.s_over_base, self.a
            )
            if self.free_a:
                out.append(float(np.vdot(W, d_alpha)))
            if self.free_l:
                out.append(float(np.vdot(W, d_ls)))
            return out
        if self.free_l:
            if self.ard:
                M = W * self._phi()
                quad = np.einsum("ik,ik->k", self.Xs, M @ self.Zs)
                out.extend(
                    (self.Xs**2).T @ M.sum(axis=1) + (self.Zs**2).T @ M.sum(axis=0) - 2.0 * quad
                )
            else:
                weight_s = self.spec.weight_times_s(self.K, self.s, self.r, self.aux)
                out.append(float(np.vdot(W, weight_s)))
        return out

    def grad_Z(self, W):
        if W is None:
            return 0.0
        M = W * self._phi()
        return (M.T @ self.Xs - M.sum(axis=0)[:, None] * self.Zs) / self.ls


class _Periodic(_Node):
    """ExpSineSquared on the Euclidean distance r of the inputs it sees."""

    def __init__(self, kernel, X, Z, cols, same):
        self.l = float(kernel.length_scale)
        self.p = float(kernel.periodicity)
        self.free_l = _free(kernel, "length_scale")
        self.free_p = _free(kernel, "periodicity")
        self.X, self.Z, self.cols = X, Z, cols
        self.r = np.sqrt(_sqdist(X, Z, same))
        self.arg = (math.pi / self.p) * self.r
        self.sin, self.cos = np.sin(self.arg), np.cos(self.arg)
        self.K = periodic_value(self.sin**2, self.l)
        self.D = 1.0

    def grad(self, W, w, wn):
        if not (self.free_l or self.free_p):
            return []
        if W is None:
            return [0.0] * (int(self.free_l) + int(self.free_p))
        d_l, d_p = periodic_gradient(self.K, self.sin**2, self.arg * self.sin * self.cos, self.l)
        return [
            float(np.vdot(W, g)) for g, free in ((d_l, self.free_l), (d_p, self.free_p)) if free
        ]

    def grad_Z(self, W):
        if W is None:
            return 0.0
        c = 4.0 * math.pi / (self.p * self.l**2)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(self.r > 0, self.sin / self.r, math.pi / self.p)
        M = W * (c * self.K * ratio * self.cos)
        return M.T @ self.X - M.sum(axis=0)[:, None] * self.Z


class _Sum(_Node):
    def __init__(self, a, b):
        self.a, self.b = a, b
        self.K = _add(a.K, b.K)
        self.D = _add(a.D, b.D)
        self.N = a.N + b.N

    def grad(self, W, w, wn):
        return self.a.grad(W, w, wn) + self.b.grad(W, w, wn)

    def grad_Z(self, W):
        return _add(self.a.grad_Z(W), self.b.grad_Z(W))


class _Product(_Node):
    r"""(f_a + N_a δ)(f_b + N_b δ): cross part f_a f_b, noise N_a (D_b + N_b) + D_a N_b."""

    def __init__(self, a, b, n):
        for noisy, other in ((a, b), (b, a)):
            if noisy.N and np.ndim(other.D):
                raise ValueError(
                    "sparse GP: white noise times a kernel whose variance varies with x "
                    "(e.g. White × DotProduct) is not homoscedastic noise"
                )
        self.a, self.b, self.n = a, b, n
        self.K = _mul(a.K, b.K)
        self.D = _mul(a.D, b.D)
        self.N = (a.N * (float(b.D) + b.N) if a.N else 0.0) + (float(a.D) * b.N if b.N else 0.0)

    def _weights(self, mine, other, W, w, wn):
        """Weights of factor ``mine``: dK = K_other dK_mine, dD = D_other dD_mine and
        dN = (D_other + N_other) dN_mine + N_other dD_mine (D_mine is then constant,
        so its weight may be spread evenly over the rows)."""
        Wm = _times(W, other.K)
        wm = None if w is None else w * other.D
        if wn and other.N:
            spread = np.full(self.n, wn * other.N / self.n)
            wm = spread if wm is None else wm + spread
        wnm = wn * (float(other.D) + other.N) if (wn and mine.N) else 0.0
        return Wm, wm, wnm

    def _factor_grad(self, mine, other, W, w, wn):
        if isinstance(mine, _Constant) and not (wn and other.N):
            # an amplitude: sum(W * K_other) + sum(w * D_other) without an n×m temporary
            if not mine.free:
                return []
            total = (
                0.0
                if W is None
                else float(np.vdot(W, other.K))
                if np.ndim(other.K)
                else (float(other.K) * _total(W))
            )
            if w is not None:
                total += float(np.sum(w * other.D))
            return [mine.c * total]
        return mine.grad(*self._weights(mine, other, W, w, wn))

    def grad(self, W, w, wn):
        return self._factor_grad(self.a, self.b, W, w, wn) + self._factor_grad(
            self.b, self.a, W, w, wn
        )

    def grad_Z(self, W):
        return _add(self.a.grad_Z(_times(W, self.b.K)), self.b.grad_Z(_times(W, self.a.K)))


def _add(a, b):
    if np.ndim(a) == 0 and a == 0:
        return b
    if np.ndim(b) == 0 and b == 0:
        return a
    return a + b


def _mul(a, b):
    if np.ndim(a) == 0 and np.ndim(b) == 0:
        return float(a) * float(b)
    return a * b


class _Placed(_Node):
    """A node on a subset of input columns: its Z-gradient goes back to those columns."""

    def __init__(self, inner, cols, d):
        self.inner, self.cols, self.d = inner, cols, d
        self.K, self.D, self.N = inner.K, inner.D, inner.N

    def grad(self, W, w, wn):
        return self.inner.grad(W, w, wn)

    def grad_Z(self, W):
        g = self.inner.grad_Z(W)
        if np.ndim(g) == 0:
            return g
        out = np.zeros((g.shape[0], self.d))
        out[:, self.cols] = g
        return out


def _build(kernel, X, Z, cols, same):
    if isinstance(kernel, sk.Sum):
        return _Sum(_build(kernel.k1, X, Z, cols, same), _build(kernel.k2, X, Z, cols, same))
    if isinstance(kernel, sk.Product):
        return _Product(
            _build(kernel.k1, X, Z, cols, same), _build(kernel.k2, X, Z, cols, same), X.shape[0]
        )
    if isinstance(kernel, OnDimension):
        if cols is not None:
            raise ValueError("sparse GP: nested OnDimension kernels are not supported")
        dim = int(kernel.dim)
        if dim >= X.shape[1]:
            raise ValueError(f"OnDimension(dim={dim}) needs more than {dim} input columns")
        return _build(kernel.kernel, X, Z, [dim], same)
    spec = spec_of(kernel)
    if spec is None:
        raise ValueError(f"sparse GP: kernel {kernel!r} is not built from the base kernels")
    if spec.family == "constant":
        return _Constant(kernel)
    if spec.family == "white":
        return _White(kernel)
    Xc = X if cols is None else X[:, cols]
    Zc = Z if cols is None else Z[:, cols]
    if spec.family in ("stationary", "rational_quadratic"):
        if spec.family == "rational_quadratic" and np.size(kernel.length_scale) > 1:
            raise ValueError("sparse GP: anisotropic RationalQuadratic is not supported")
        node = _Stationary(kernel, Xc, Zc, cols, spec, same)
    elif spec.family == "periodic":
        node = _Periodic(kernel, Xc, Zc, cols, same)
    elif spec.family == "dot_product":
        node = _DotProduct(kernel, Xc, Zc, cols)
    else:  # pragma: no cover - a new family needs its contraction here
        raise ValueError(f"sparse GP: no contraction for kernel family {spec.family!r}")
    return node if cols is None else _Placed(node, cols, X.shape[1])


def cross_covariance(kernel, X, Z):
    """The covariance tree of ``kernel`` between the rows of X (n×d) and Z (m×d).

    Returns an object with

    * ``K``: the n×m cross-covariance without white noise (a float when constant);
    * ``D``: :math:`k(x_i, x_i)` without white noise, shape (n,) or a float;
    * ``N``: the white-noise variance :math:`\\sigma^2` (homoscedastic);
    * ``grad(W, w, wn)``: list of contractions, one per free log-hyperparameter in
      ``kernel.theta`` order (``W`` n×m or None, ``w`` shape (n,) or None, ``wn`` float);
    * ``grad_Z(W)``: :math:`\\sum_{ij} W_{ij} \\partial K_{ij}/\\partial Z` (m×d, or 0.0).

    Supported: sums and products of ``RBF``, ``Matern`` (ν = 1/2, 3/2, 5/2, ∞;
    isotropic or ARD), isotropic ``RationalQuadratic``, ``ExpSineSquared``,
    ``DotProduct``, ``ConstantKernel`` and ``WhiteKernel``, each on all inputs
    or wrapped in :class:`~wheelgp.kernels.OnDimension`.
    """
    same_input = X is Z
    X = np.asarray(X, dtype=float)
    Z = X if same_input else np.asarray(Z, dtype=float)
    same = X is Z or (X.shape == Z.shape and np.array_equal(X, Z))
    node = _build(kernel, X, Z, None, same)
    if np.ndim(node.K) == 0:
        node.K = np.full((X.shape[0], Z.shape[0]), float(node.K))
    return node


def cholesky_lower(A, what):
    """The lower Cholesky factor of ``A``; not positive definite: an error naming ``what``."""
    c, info = lapack.dpotrf(A, lower=1, clean=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"sparse GP: {what} is not positive definite")
    return c


def jittered_kmm(node_mm, jitter):
    """K_mm + jitter · mean(k(z, z)) · I (the jitter scales with the kernel's variance)."""
    Kmm = np.array(node_mm.K, dtype=float, copy=True)
    m = Kmm.shape[0]
    Kmm[np.diag_indices(m)] += jitter * float(np.mean(node_mm.D))
    return Kmm
