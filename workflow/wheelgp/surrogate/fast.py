r"""The posterior's prediction as a few dense products, for batches and single steps.

Two precomputations turn :class:`~wheelgp.surrogate.posterior.Posterior`'s
formulas into products that BLAS runs near its peak:

* :func:`variance_factor`: a triangular :math:`F` with
  :math:`F F^\top = M`, where the latent variance is
  :math:`k_{**} - k_*^\top M k_*` (exact GP: :math:`M = K^{-1} = L^{-\top}L^{-1}`,
  so :math:`F = L^{-\top}`; sparse GP:
  :math:`M = L^{-\top}(I - L_B^{-\top}L_B^{-1})L^{-1}`, factored without
  forming it). A row's variance is then
  :math:`k_{**} - \lVert k_*^\top F\rVert^2`: one triangular matrix product
  (:math:`m^2` flops a row, the least a quadratic form in :math:`m` inducing
  inputs can take) instead of one or two triangular solves. The factor is
  checked at load against the solves on the posterior's own inputs (where the
  variance is smallest and cancellation largest) and is used only where it
  agrees to :data:`FACTOR_RTOL`; otherwise prediction keeps the solves.
* :class:`StationaryCovariance`: for the common kernel
  :math:`c\,k(r) [+ \text{white}]` with :math:`k` an RBF or Matérn (ν = 3/2,
  5/2) on every input, isotropic or ARD, the squared distances of a block
  of rows to the inducing inputs come from one GEMM on inputs scaled once
  (:math:`[x, \lVert x\rVert^2, 1]\,[-2z, 1, \lVert z\rVert^2]^\top`, with the
  kernel's own factor :math:`\sqrt{2\nu}/\ell` folded into the scaling), then a
  few in-place passes over a block that stays in cache. The constant
  :math:`c` scales each block's mean (by :math:`c`) and its
  :math:`\lVert k^\top F\rVert^2` (by :math:`c^2`) at the end.

Both give the posterior's numbers to rounding (the surrogate's tests hold them
to the pipeline's own predictions at 1e-8 and the online step to the batch at
1e-10).

The kernel's exponentials are the other half of a row's cost: numpy's float64
``exp`` is vectorised only with AVX-512 (elsewhere about 7-10 ns an element,
as much as the whole variance product). Where PyTorch is installed (it is no
dependency of the project), :func:`exp_in_place` hands blocks of at least
:data:`VECTOR_EXP_MIN` elements to ``torch.exp`` (SLEEF's vectorised exp, to 1
ulp, about a third of numpy's time on AVX2), in place and without a copy; a
single row (the online step) stays with numpy, whose call costs less.
"""

from __future__ import annotations

import functools
import math
from bisect import bisect_left, bisect_right

import numpy as np
from scipy.linalg import blas, lapack

__all__ = [
    "FACTOR_RTOL",
    "RowPredictor",
    "StationaryCovariance",
    "VECTOR_EXP_MIN",
    "exp_in_place",
    "stationary_parts",
    "variance_factor",
    "factor_variance",
]

#: The largest relative difference of the std between the factor and the triangular
#: solves, at the posterior's own inputs (where the variance is smallest and the
#: cancellation in k** - |q|^2 largest), for which :func:`variance_factor` is used: a
#: tenth of the 1e-8 to which the surrogate reproduces the pipeline. Away from those
#: inputs the two agree to about 1e-13.
FACTOR_RTOL = 1e-9

#: ``name -> sqrt(2 nu)`` for the Matérn family (RBF: 1/sqrt(2), so that s = r^2/2).
#: Matérn 1/2 is left to the general covariance: its value has a kink at r = 0, so the
#: rounding of a squared distance near 0 (about 1e-16 |x|^2 in any expansion) shows at
#: about 1e-8 in k, and there only the pipeline's own order of operations gives its numbers.
_DISTANCE_SCALE = {
    "Matern32": float(np.sqrt(3.0)),
    "Matern52": float(np.sqrt(5.0)),
    "RBF": float(np.sqrt(0.5)),
}


#: Elements from which a block's exponentials go to ``torch.exp`` where PyTorch is
#: installed: a 64-row block of 64 inducing inputs; below it numpy's ``exp`` call costs less.
VECTOR_EXP_MIN = 4096


@functools.cache
def _torch():
    """The ``torch`` module, or None where it is not installed (or does not load)."""
    try:
        import torch
    except (ImportError, OSError):
        return None
    return torch


def exp_in_place(a: np.ndarray) -> np.ndarray:
    """``np.exp(a, out=a)`` of a float64 array; see the module for the vectorised path."""
    if a.size >= VECTOR_EXP_MIN and a.flags.c_contiguous and (torch := _torch()) is not None:
        tensor = torch.from_numpy(a)  # the same memory
        torch.exp(tensor, out=tensor)
        return a
    return np.exp(a, out=a)


# --------------------------------------------------------------------------- variance factor
def variance_factor(kind: str, L: np.ndarray, LB: np.ndarray | None = None):
    """``(F, lower)``: a triangular factor of :math:`M` (see the module), or None.

    Exact GP: :math:`F = L^{-\top}` (upper). Sparse GP: with the upper-triangular
    factor :math:`U` of :math:`G = I - L_B^{-\top}L_B^{-1} = U U^\top` (the
    Cholesky factor of :math:`G` with rows and columns reversed),
    :math:`F = L^{-\top} U`, upper as a product of two upper triangles, and
    :math:`F F^\top = L^{-\top} G L^{-1} = M` without forming :math:`M` (forming
    it and taking its Cholesky factor loses about a digit). ``F`` is C-ordered.
    None where a factorisation fails (a numerically singular :math:`G`).
    """
    Linv = _triangular_inverse(L)
    if Linv is None:
        return None
    if kind == "exact":
        return np.ascontiguousarray(Linv.T), False
    LBinv = _triangular_inverse(LB)
    if LBinv is None:
        return None
    G = np.eye(len(LBinv)) - LBinv.T @ LBinv
    flipped = G[::-1, ::-1]
    R, info = lapack.dpotrf(0.5 * (flipped + flipped.T), lower=1, clean=1)
    if info != 0:
        return None
    U = R[::-1, ::-1]  # upper, U U^T = G
    return np.ascontiguousarray(np.triu(Linv.T @ U)), False


def _triangular_inverse(L: np.ndarray) -> np.ndarray | None:
    inverse, info = lapack.dtrtri(np.asfortranarray(L), lower=1)
    return np.tril(inverse) if info == 0 else None


def factor_variance(K: np.ndarray, F: np.ndarray, lower: bool) -> np.ndarray:
    r""":math:`\lVert k_i^\top F\rVert^2` of each row of ``K`` (n, m); overwrites ``K``.

    ``K`` must be C-contiguous float64: its transpose is then the Fortran array
    BLAS multiplies in place (``dtrmm``), with no copy.
    """
    if K.shape[0] == 0:
        return np.zeros(0)
    # (K F)^T = F^T K^T; F.T as a Fortran array holds F^T, its triangle the other one
    Q = blas.dtrmm(1.0, F.T, K.T, side=0, lower=int(not lower), overwrite_b=1)
    return np.einsum("ij,ij->j", Q, Q)


# --------------------------------------------------------------------------- the covariance
def stationary_parts(kernel):
    """``(name, constant, length_scale)`` of a kernel ``c * k(r) [+ White]`` (or ``k(r)``),
    ``k`` an RBF or Matérn 3/2, 5/2 on every input; None for any other kernel."""
    from sklearn.gaussian_process import kernels as sk

    from wheelgp.kernels.registry import spec_of

    def strip_white(k):
        if isinstance(k, sk.Sum):
            left, right = strip_white(k.k1), strip_white(k.k2)
            if left is None or right is None:
                return None
            if left == "white":
                return right
            if right == "white":
                return left
            return None  # a sum of two non-white parts
        if isinstance(k, sk.WhiteKernel):
            return "white"
        return k

    core = strip_white(kernel)
    if core is None or core == "white":
        return None
    constant = 1.0
    if isinstance(core, sk.Product):
        parts = [core.k1, core.k2]
        constants = [p for p in parts if isinstance(p, sk.ConstantKernel)]
        others = [p for p in parts if not isinstance(p, sk.ConstantKernel)]
        if len(constants) != 1 or len(others) != 1:
            return None
        constant = float(constants[0].constant_value)
        core = others[0]
    spec = spec_of(core)
    if spec is None or spec.name not in _DISTANCE_SCALE:
        return None
    length_scale = np.atleast_1d(np.asarray(core.length_scale, dtype=float))
    return spec.name, constant, length_scale


class StationaryCovariance:
    """``k(X, Z) / c`` of rows ``X`` against fixed inputs ``Z`` for one
    :func:`stationary_parts` kernel, a block at a time (see the module)."""

    def __init__(self, name: str, Z: np.ndarray, length_scale: np.ndarray):
        self.name = name
        Z = np.asarray(Z, dtype=float)
        gain = _DISTANCE_SCALE[name] / np.asarray(length_scale, dtype=float)
        self.gain = np.broadcast_to(gain, (Z.shape[1],)).copy()  # one per input
        Zs = Z * self.gain
        zz = np.einsum("ij,ij->i", Zs, Zs)
        m = Zs.shape[0]
        if name == "RBF":  # the GEMM gives -s, exp needs no negation
            aug = np.column_stack([2.0 * Zs, -np.ones(m), -zz])
        else:
            aug = np.column_stack([-2.0 * Zs, np.ones(m), zz])
        self.augmented = np.ascontiguousarray(aug.T)  # (d + 2, m)
        self.m = m

    def augment(self, X: np.ndarray) -> np.ndarray:
        """``[x * gain, |x * gain|^2, 1]`` of rows ``X`` (n, d)."""
        n, d = X.shape
        out = np.empty((n, d + 2))
        np.multiply(X, self.gain, out=out[:, :d])
        out[:, d] = np.einsum("ij,ij->i", out[:, :d], out[:, :d])
        out[:, d + 1] = 1.0
        return out

    def block(self, X: np.ndarray, work: np.ndarray | None = None) -> np.ndarray:
        """The unit-variance kernel values (n, m) of the (unscaled) rows ``X``."""
        S = self.augment(X) @ self.augmented
        self.values(S, work)
        return S

    def values(self, S: np.ndarray, work: np.ndarray | None = None) -> np.ndarray:
        """Squared scaled distances ``S`` (RBF: their negative halves) -> kernel values,
        in place (``work``: a buffer of S's shape, for the Matérn kernels)."""
        name = self.name
        if name == "RBF":
            np.minimum(S, 0.0, out=S)
            return exp_in_place(S)
        np.maximum(S, 0.0, out=S)
        if work is None or work.shape != S.shape:
            work = np.empty_like(S)
        np.sqrt(S, out=work)  # a = sqrt(2 nu) r
        if name == "Matern32":  # (1 + a) e^-a
            S[...] = work
            S += 1.0
        else:  # (1 + a + a^2 / 3) e^-a, a^2 = S
            S *= 1.0 / 3.0
            S += 1.0
            S += work
        np.negative(work, out=work)
        exp_in_place(work)
        S *= work
        return S


# --------------------------------------------------------------------------- one row
def _rank_u(x: float, q: list, ref: list) -> float:
    """The rank-Gauss map's uniform score of one float strictly inside the quantiles
    ``q``: ``0.5 * (np.interp(x, q, ref) - np.interp(-x, -q[::-1], -ref[::-1]))``.

    Between two knots both interpolations are the same line (one is evaluated);
    on a knot the ascending one gives the reference of the last tied quantile and
    the descending one that of the first, and the score is their mean.
    """
    j = bisect_right(q, x) - 1
    if q[j] != x:
        return (ref[j + 1] - ref[j]) / (q[j + 1] - q[j]) * (x - q[j]) + ref[j]
    return 0.5 * (ref[j] + ref[bisect_left(q, x)])


class RowPredictor:
    """:meth:`Posterior.predict <wheelgp.surrogate.posterior.Posterior.predict>` of one
    row, for a control loop: plain floats where numpy's per-call cost would dominate
    (the input transform), preallocated buffers and one BLAS call per product
    (a GEMV for the distances, ``dtrmv`` for the variance factor)."""

    def __init__(self, posterior):
        from scipy import special

        from wheelgp.surrogate.posterior import (
            _RANK_BOUND,
            _RANK_CLIP,
            STD_FLOOR,
            noise_variance,
        )

        post = self.posterior = posterior
        self._ndtri = special.ndtri
        self._bound, self._clip, self._floor = _RANK_BOUND, _RANK_CLIP, STD_FLOOR
        transform = post.transform["kind"]
        self._transform = transform
        d = post.n_features
        if transform in ("standard", "robust"):
            self._center = post.arrays["transform_center"].tolist()
            self._scale = post.arrays["transform_scale"].tolist()
        elif transform == "rank_gauss":
            q = post._quantile.quantiles_
            ref = post._quantile.references_
            # per input: its quantiles, the references and the scale of its linear tails
            # past the training range (None for a posterior without them: clipped)
            tails = post.arrays.get("transform_tail_scale")
            scales = [None] * q.shape[1] if tails is None else tails.tolist()
            self._tables = [(q[:, j].tolist(), ref.tolist(), scales[j]) for j in range(q.shape[1])]
        self._u = np.empty(d)
        self._weights = post.weights
        self._y_mean = float(post.target_scaling["mean"])
        self._y_std = float(post.target_scaling["std"])
        self._noise = noise_variance(post.noise)
        self._stationary = post._stationary
        if self._stationary is not None:
            covariance, self._c = self._stationary
            self._gain = covariance.gain.tolist()
            self._augmented_row = np.empty(d + 2)
            self._s = np.empty((1, covariance.m))
            self._work = np.empty((1, covariance.m))
        if post.factor is not None:
            F, lower = post.factor
            self._factor = (np.asfortranarray(F), int(bool(lower)))
        else:
            self._factor = None
            self._L = np.asfortranarray(post.L)
            self._LB = np.asfortranarray(post.LB) if post.LB is not None else None

    def scaled(self, x: list) -> list:
        """The input transform of one row ``x`` (d floats)."""
        kind = self._transform
        if kind in ("standard", "robust"):
            return [(xj - c) / s for xj, c, s in zip(x, self._center, self._scale, strict=True)]
        if kind == "none":
            return list(x)
        bound = self._bound
        u, far = [], []  # far: (input, its tail's offset) for the rows past the range
        for xj, (q, ref, s) in zip(x, self._tables, strict=True):
            if xj - bound < q[0]:
                if s is not None and xj < q[0]:
                    far.append((len(u), -((q[0] - xj) / s)))
                u.append(0.0)
            elif xj + bound > q[-1]:
                if s is not None and xj > q[-1]:
                    far.append((len(u), (xj - q[-1]) / s))
                u.append(1.0)
            else:  # NaN too: NaN in, NaN out
                u.append(_rank_u(xj, q, ref) if xj == xj else xj)
        buffer = self._u
        buffer[:] = u
        self._ndtri(buffer, out=buffer)  # 0 and 1 give -inf and inf, without a warning
        low, high = self._clip
        z = [low if z < low else (high if z > high else z) for z in buffer.tolist()]
        for j, offset in far:
            z[j] += offset
        return z

    def __call__(self, x: list) -> tuple[float, float]:
        """``(mean, std)`` of one model-input row ``x`` (d floats)."""
        xs = self.scaled(x)
        if self._stationary is not None:
            covariance, c = self._stationary
            scaled = [v * g for v, g in zip(xs, self._gain, strict=True)]
            scaled += (sum(v * v for v in scaled), 1.0)
            row = self._augmented_row
            row[:] = scaled
            k = np.dot(row, covariance.augmented, out=self._s[0])
            covariance.values(self._s, self._work)
            prior = c
        else:
            K, D, _ = self.posterior.covariance(np.array([xs], dtype=float))
            k = np.ascontiguousarray(K[0])
            prior = float(D if np.ndim(D) == 0 else D[0])
            c = 1.0
        dot = blas.ddot  # a BLAS call: a third of numpy's 1-d matmul overhead
        mean = dot(k, self._weights) * c * self._y_std + self._y_mean
        if self._factor is not None:
            F, lower = self._factor
            q = blas.dtrmv(F, k, lower=lower, trans=1)
            latent = prior - dot(q, q) * (c * c)
        else:
            kc = k * c if c != 1.0 else k
            a = blas.dtrsv(self._L, kc, lower=1)
            latent = prior - dot(a, a)
            if self._LB is not None:
                b = blas.dtrsv(self._LB, a, lower=1)
                latent += dot(b, b)
        std = math.sqrt(max(latent + self._noise, 0.0)) * self._y_std
        return mean, max(std, self._floor)
