r"""A fitted GP's posterior as plain arrays: export from a fit, predict from the arrays.

A :class:`~wheelgp.gp.fit.FittedGP` (a scaler + GP pipeline) becomes a JSON-ready
``meta`` dict and a dict of float64 ``arrays`` (:func:`export_posterior`), and
:class:`Posterior` predicts from those alone, with no pickle and no sklearn
estimator. Prediction is split into small functions, each one formula:

* :func:`scale_inputs`: the fit's input transform (``standard``, ``robust``,
  ``rank_gauss``, ``none``);
* :func:`predictive_mean`: :math:`\mu = (k_* ^\top w)\,s_y + m_y`, with ``w`` the
  posterior weights (exact GP: :math:`K^{-1}y`; sparse GP: :math:`\Sigma^{-1}K_{mn}y/\sigma^2`);
* :func:`latent_variance`: the noise-free posterior variance of the latent
  function, in standardised target units (exact GP: :math:`k_{**} - \lVert L^{-1}k_*\rVert^2`;
  sparse GP: :math:`k_{**} - \lVert L^{-1}k_*\rVert^2 + \lVert L_B^{-1}L^{-1}k_*\rVert^2`);
* :func:`noise_variance`: the observation noise a new row of a new run adds,
  from the posterior's ``noise`` section (:data:`NOISE_VERSION`): the white-noise
  variance plus ``new_run_variance``, the prior variance of any noise term that is
  correlated within a run and independent across runs (it has no covariance with
  the training rows, so a new run sees only its prior variance; the posterior
  weights of such a model already include it), and the variance a new run adds
  that the validation runs measured (``FittedGP.validation_variance``);
* :func:`predictive_std`: :math:`s_y \sqrt{\max(v_f + v_n, 0)}`, floored at 1e-12
  as the evaluation's :func:`~wheelgp.gp.fit.predict_gp` floors it.

The kernel is the fit's own sklearn kernel rebuilt from its ``KernelExpr`` JSON
with the fitted log-hyperparameters ``theta`` (stored bit for bit), and every
covariance comes from :func:`wheelgp.sparse.covariance.cross_covariance`, the
function the sparse GP fits and predicts with. :meth:`Posterior.predict` evaluates
the same formulas with the precomputations of :mod:`wheelgp.surrogate.fast` (the
variance as one triangular product, a stationary kernel's covariance from one
GEMM), each where it applies and, for the factor, where it is checked to agree.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy import special
from scipy.linalg import solve_triangular
from sklearn.preprocessing import (
    FunctionTransformer,
    QuantileTransformer,
    RobustScaler,
    StandardScaler,
)

from wheelgp.kernels import KernelExpr
from wheelgp.sparse.covariance import cross_covariance
from wheelgp.surrogate.fast import (
    FACTOR_RTOL,
    StationaryCovariance,
    factor_variance,
    stationary_parts,
    variance_factor,
)

__all__ = [
    "NOISE_VERSION",
    "POSTERIOR_FORMAT",
    "Posterior",
    "export_posterior",
    "latent_variance",
    "noise_variance",
    "predictive_mean",
    "predictive_std",
    "scale_inputs",
]

#: Format of a posterior's ``meta``; :meth:`Posterior.from_parts` refuses any other.
POSTERIOR_FORMAT = "wheelgp.posterior/1"
#: Version of the ``noise`` section: ``white_variance`` and ``new_run_variance``.
NOISE_VERSION = 1
#: The floor :func:`~wheelgp.gp.fit.predict_gp` puts under every std.
STD_FLOOR = 1e-12


class PosteriorError(ValueError):
    """A posterior that cannot be exported or read; the message says which field."""


# --------------------------------------------------------------------------- export
def _transform_parts(scaler) -> tuple[dict, dict]:
    """``(meta, arrays)`` of a fitted input transformer."""
    if isinstance(scaler, StandardScaler):
        scale = scaler.scale_ if scaler.scale_ is not None else np.ones_like(scaler.mean_)
        return {"kind": "standard"}, {"center": scaler.mean_, "scale": scale}
    if isinstance(scaler, RobustScaler):
        return {"kind": "robust"}, {"center": scaler.center_, "scale": scaler.scale_}
    if isinstance(scaler, QuantileTransformer):
        meta = {"kind": "rank_gauss", "output_distribution": scaler.output_distribution}
        arrays = {"quantiles": scaler.quantiles_, "references": scaler.references_}
        if getattr(scaler, "tail_scale_", None) is not None:  # wheelgp.gp.fit.RankGauss
            meta["tails"] = "linear"
            arrays["tail_scale"] = scaler.tail_scale_
        return meta, arrays
    if isinstance(scaler, FunctionTransformer) and scaler.func is None:
        return {"kind": "none"}, {}
    raise PosteriorError(f"posterior: unsupported input transform {type(scaler).__name__}")


def export_posterior(model) -> tuple[dict, dict[str, np.ndarray]]:
    """``(meta, arrays)`` of a fitted GP (:class:`~wheelgp.gp.fit.FittedGP`, exact or sparse).

    ``meta`` is JSON-ready: format, kind, the kernel (``KernelExpr`` JSON and text),
    the input transform, the target scaling, the noise section and the fit's
    options; ``arrays`` are float64: ``theta`` (the fitted log-hyperparameters),
    the transform's arrays (``transform_*``) and the posterior's
    (exact: ``inputs``, the scaled training rows, ``weights`` = alpha, ``L``;
    sparse: ``inputs`` = the inducing inputs Z, ``weights``, ``L`` (of K_mm) and
    ``LB`` (of I + A/sigma^2)).
    """
    if not model.ok:
        raise PosteriorError(f"posterior: cannot export a failed fit ({model.status})")
    scaler, gp = model.pipeline[0], model.pipeline[-1]
    kernel = gp.kernel_
    transform, transform_arrays = _transform_parts(scaler)
    arrays = {"theta": np.asarray(kernel.theta, dtype=float)}
    arrays.update(
        {f"transform_{k}": np.asarray(v, dtype=float) for k, v in transform_arrays.items()}
    )
    if model.kind == "sparse":
        arrays["inputs"] = np.asarray(gp.inducing_points_, dtype=float)
        arrays["weights"] = np.asarray(gp._mean_weights, dtype=float)
        arrays["L"] = np.tril(np.asarray(gp._L, dtype=float))
        arrays["LB"] = np.tril(np.asarray(gp._LB, dtype=float))
        y_mean, y_std = float(gp._y_mean), float(gp._y_std)
        white = float(gp._noise)
    else:
        arrays["inputs"] = np.asarray(gp.X_train_, dtype=float)
        arrays["weights"] = np.asarray(gp.alpha_, dtype=float).ravel()
        arrays["L"] = np.tril(np.asarray(gp.L_, dtype=float))
        y_mean = float(np.ravel(gp._y_train_mean)[0])
        y_std = float(np.ravel(gp._y_train_std)[0])
        white = float(cross_covariance(kernel, arrays["inputs"][:1], arrays["inputs"][:1]).N)
    # the run term (wheelgp.gp.runs) of a run-aware fit: prior variance at a new run's row
    # (standardised units); the posterior weights above already include it
    term = getattr(gp, "run_term_", None)
    new_run = 0.0 if term is None else float(term.new_run_variance)
    # and the variance a new run adds that the validation runs measured (target units)
    new_run += float(model.validation_variance) / y_std**2
    expr = KernelExpr.from_sklearn(kernel)
    meta = {
        "format": POSTERIOR_FORMAT,
        "kind": model.kind,
        "kernel": expr.to_json(),
        "kernel_text": str(kernel),
        "n_features": int(arrays["inputs"].shape[1]),
        "n_train": int(model.n_train),
        "inducing": model.inducing,
        "jitter_alpha": float(model.alpha),
        "fit_config": model.config.to_dict(),
        "input_transform": transform,
        "target_scaling": {"mean": y_mean, "std": y_std},
        "noise": {"version": NOISE_VERSION, "white_variance": white, "new_run_variance": new_run},
    }
    return meta, arrays


# --------------------------------------------------------------------------- prediction steps
def scale_inputs(
    X: np.ndarray, transform: Mapping, arrays: Mapping, quantile=None, mirrored=None
) -> np.ndarray:
    """The fit's input transform applied to model-input rows ``X`` (n, d).

    ``standard``/``robust``: ``(X - center) / scale`` (sklearn's own order of
    operations); ``rank_gauss``: through the training quantiles (``quantile``, the
    rebuilt transformer of :func:`rebuild_quantile`, and ``mirrored``, its
    :func:`mirrored_quantiles`); ``none``: ``X``.
    """
    kind = transform["kind"]
    if kind in ("standard", "robust"):
        out = np.array(X, dtype=float, copy=True)
        out -= arrays["transform_center"]
        out /= arrays["transform_scale"]
        return out
    if kind == "rank_gauss":
        tails = arrays.get("transform_tail_scale")
        return rank_gauss(X, quantile.quantiles_, quantile.references_, mirrored, tails)
    if kind == "none":
        return np.asarray(X, dtype=float)
    raise PosteriorError(f"posterior: unknown input transform {kind!r}")


#: sklearn's margin of the rank-Gauss map at the ends of the training quantiles
_RANK_BOUND = 1e-7
_RANK_CLIP = (
    special.ndtri(_RANK_BOUND - np.spacing(1)),
    special.ndtri(1 - (_RANK_BOUND - np.spacing(1))),
)


def rank_gauss(
    X: np.ndarray,
    quantiles: np.ndarray,
    references: np.ndarray,
    mirrored=None,
    tail_scale: np.ndarray | None = None,
) -> np.ndarray:
    """:class:`wheelgp.gp.fit.RankGauss`'s transform of rows ``X`` (n, d), the same
    operations without sklearn's per-call validation (an online step is one row).

    Per input: the mean of the ascending and the descending interpolation of the
    training ``quantiles`` (n_quantiles, d) onto their ``references`` (ties), the
    rows within 1e-7 of either end mapped to the end, then the standard normal
    quantile function, clipped where it would be infinite (sklearn's
    ``QuantileTransformer(output_distribution="normal")`` up to here); past either
    end of the quantiles, the clip value plus the distance beyond that end over
    ``tail_scale`` (the linear tails; None: clipped, as a posterior exported
    before the tails has it). ``mirrored`` (:func:`mirrored_quantiles`) saves
    rebuilding the descending tables per call.
    """
    X = np.array(X, dtype=float, ndmin=2)
    columns = np.ascontiguousarray(X.T)
    out = np.empty_like(columns)
    if mirrored is None:
        mirrored = mirrored_quantiles(quantiles, references)
    for j, col in enumerate(columns):
        q = quantiles[:, j]
        u = out[j]
        np.subtract(np.interp(col, q, references), np.interp(-col, *mirrored[j]), out=u)
        u *= 0.5
        with np.errstate(invalid="ignore"):
            u[col + _RANK_BOUND > q[-1]] = 1.0
            u[col - _RANK_BOUND < q[0]] = 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        special.ndtri(out, out=out)
    np.clip(out, *_RANK_CLIP, out=out)
    if tail_scale is not None:
        for j, col in enumerate(columns):
            low, high = quantiles[0, j], quantiles[-1, j]
            beyond = col > high
            out[j, beyond] += (col[beyond] - high) / tail_scale[j]
            beyond = col < low
            out[j, beyond] -= (low - col[beyond]) / tail_scale[j]
    return out.T


def mirrored_quantiles(quantiles: np.ndarray, references: np.ndarray) -> list:
    """Per input, the descending interpolation's tables ``(-q[::-1], -references[::-1])``."""
    back = np.ascontiguousarray(-references[::-1])
    return [(np.ascontiguousarray(-quantiles[::-1, j]), back) for j in range(quantiles.shape[1])]


def rebuild_quantile(transform: Mapping, arrays: Mapping) -> QuantileTransformer:
    """A fitted rank-Gauss ``QuantileTransformer`` from its stored quantiles and references."""
    quantiles = np.asarray(arrays["transform_quantiles"], dtype=float)
    qt = QuantileTransformer(
        output_distribution=transform.get("output_distribution", "normal"),
        n_quantiles=len(quantiles),
        subsample=None,
    )
    qt.quantiles_ = quantiles
    qt.references_ = np.asarray(arrays["transform_references"], dtype=float)
    qt.n_quantiles_ = len(quantiles)
    qt.n_features_in_ = quantiles.shape[1]
    return qt


def predictive_mean(K: np.ndarray, weights: np.ndarray, target_scaling: Mapping) -> np.ndarray:
    """:math:`\\mu = (K w) s_y + m_y` for cross-covariances ``K`` (n, n_inputs)."""
    return (K @ weights) * target_scaling["std"] + target_scaling["mean"]


def latent_variance(kind: str, K: np.ndarray, diag, L: np.ndarray, LB=None) -> np.ndarray:
    """The latent function's posterior variance in standardised units (noise excluded).

    ``K`` (n, n_inputs) cross-covariances, ``diag`` the prior variances k(x, x)
    (noise excluded), ``L`` the lower Cholesky factor of the training (exact) or
    inducing (sparse) covariance, ``LB`` the sparse GP's factor of
    :math:`I + A/\\sigma^2`.
    """
    a = solve_triangular(L, K.T, lower=True, check_finite=False)
    prior = diag if np.ndim(diag) else np.full(K.shape[0], float(diag))
    if kind == "sparse":
        b = solve_triangular(LB, a, lower=True, check_finite=False)
        return prior - np.einsum("ij,ij->j", a, a) + np.einsum("ij,ij->j", b, b)
    return prior - np.einsum("ij,ij->j", a, a)


def noise_variance(noise: Mapping, new_run: bool = True) -> float:
    """The observation-noise variance of a new row (standardised units).

    ``white_variance`` always; ``new_run_variance`` (the prior variance of a
    within-run correlated noise term) for a row of a run the model was not
    trained on, which is every row a surrogate predicts.
    """
    if int(noise.get("version", 0)) != NOISE_VERSION:
        raise PosteriorError(
            f"posterior: noise section version {noise.get('version')!r} is not {NOISE_VERSION}"
        )
    extra = float(noise.get("new_run_variance") or 0.0) if new_run else 0.0
    return float(noise["white_variance"]) + extra


def predictive_std(latent: np.ndarray, noise: float, target_scaling: Mapping) -> np.ndarray:
    """:math:`s_y\\sqrt{\\max(v_f + v_n, 0)}`, floored at :data:`STD_FLOOR`."""
    std = np.sqrt(np.maximum(latent + noise, 0.0)) * target_scaling["std"]
    return np.maximum(std, STD_FLOOR)


# --------------------------------------------------------------------------- the posterior
class Posterior:
    """Predictions of one exported GP from its ``meta`` and ``arrays`` alone."""

    def __init__(self, meta: Mapping, arrays: Mapping[str, np.ndarray]):
        if meta.get("format") != POSTERIOR_FORMAT:
            raise PosteriorError(
                f"posterior: format {meta.get('format')!r} is not {POSTERIOR_FORMAT!r}"
            )
        self.meta = dict(meta)
        self.arrays = {k: np.asarray(v, dtype=float) for k, v in arrays.items()}
        self.kind = meta["kind"]
        if self.kind not in ("exact", "sparse"):
            raise PosteriorError(f"posterior: unknown kind {self.kind!r}")
        d = int(meta["n_features"])
        base = KernelExpr.from_json(meta["kernel"]).to_sklearn(d)
        theta = self.arrays["theta"]
        if len(theta) != len(base.theta):
            raise PosteriorError(
                f"posterior: {len(theta)} hyperparameters stored, the kernel has {len(base.theta)}"
            )
        self.kernel = base.clone_with_theta(theta)
        self.inputs = self.arrays["inputs"]
        self.weights = self.arrays["weights"]
        self.L = self.arrays["L"]
        self.LB = self.arrays.get("LB")
        self.transform = meta["input_transform"]
        self.target_scaling = meta["target_scaling"]
        self.noise = meta["noise"]
        self._quantile = (
            rebuild_quantile(self.transform, self.arrays)
            if self.transform["kind"] == "rank_gauss"
            else None
        )
        self._mirrored = (
            mirrored_quantiles(self._quantile.quantiles_, self._quantile.references_)
            if self._quantile is not None
            else None
        )
        self._lean = compile_covariance(self.kernel, self.inputs)
        # the fast path (wheelgp.surrogate.fast): a stationary kernel's GEMM covariance and
        # the variance factor, each used where it applies
        parts = stationary_parts(self.kernel)
        self._stationary = None
        if parts is not None:
            name, constant, length_scale = parts
            self._stationary = (StationaryCovariance(name, self.inputs, length_scale), constant)
        self.factor = self._checked_factor()

    def covariance(self, Xs: np.ndarray):
        """``(K, D, N)`` of scaled rows ``Xs`` against the posterior's inputs
        (:func:`compile_covariance`, else :func:`cross_covariance`)."""
        if self._lean is not None:
            K, D, N = self._lean(Xs)
            if np.ndim(K) == 0:
                K = np.full((Xs.shape[0], self.inputs.shape[0]), float(K))
            return K, D, N
        node = cross_covariance(self.kernel, Xs, self.inputs)
        return node.K, node.D, node.N

    @property
    def n_features(self) -> int:
        return int(self.meta["n_features"])

    def scale(self, X: np.ndarray) -> np.ndarray:
        return scale_inputs(X, self.transform, self.arrays, self._quantile, self._mirrored)

    def _checked_factor(self):
        """:func:`~wheelgp.surrogate.fast.variance_factor`, where it gives the triangular
        solves' std at the posterior's own inputs to :data:`~wheelgp.surrogate.fast.FACTOR_RTOL`
        (else None: prediction keeps the solves)."""
        factor = variance_factor(self.kind, self.L, self.LB)
        if factor is None:
            return None
        probe = self.inputs[:512]
        K, D, _ = self.covariance(probe)
        noise = noise_variance(self.noise)
        want = predictive_std(
            latent_variance(self.kind, K, D, self.L, self.LB), noise, self.target_scaling
        )
        prior = D if np.ndim(D) else np.full(len(probe), float(D))
        got = predictive_std(
            prior - factor_variance(np.array(K, order="C"), *factor), noise, self.target_scaling
        )
        if not np.all(np.abs(got - want) <= FACTOR_RTOL * want):
            return None
        return factor

    def _block(self, Xs: np.ndarray, work=None):
        """``(K, D, c)`` of scaled rows ``Xs``: the covariance is ``c * K``, C-ordered."""
        if self._stationary is not None:
            covariance, constant = self._stationary
            return covariance.block(Xs, work), constant, constant
        K, D, _ = self.covariance(Xs)
        return np.ascontiguousarray(K, dtype=float), D, 1.0

    def predict(
        self,
        X: np.ndarray,
        return_std: bool = True,
        chunk: int = 256,
        new_run: bool = True,
    ):
        """Predictive mean (and std, noise included) of model-input rows ``X`` (n, d).

        Rows go through the input transform 16384 at a time and through the
        covariance and the posterior ``chunk`` at a time (a block that stays in
        cache).
        """
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_features:
            raise PosteriorError(
                f"posterior: expected rows of {self.n_features} inputs, got shape {X.shape}"
            )
        n = len(X)
        mean = np.empty(n)
        std = np.empty(n) if return_std else None
        noise = noise_variance(self.noise, new_run) if return_std else 0.0
        y_std, y_mean = self.target_scaling["std"], self.target_scaling["mean"]
        work = None
        for outer in range(0, n, 16384):
            Xs_all = self.scale(X[outer : outer + 16384])
            for inner in range(0, len(Xs_all), chunk):
                Xs = Xs_all[inner : inner + chunk]
                rows = slice(outer + inner, outer + inner + len(Xs))
                K, D, c = self._block(Xs, work)
                if work is None and self._stationary is not None:
                    work = np.empty_like(K)
                m = K @ self.weights
                if c != 1.0:
                    m *= c
                mean[rows] = m * y_std + y_mean
                if not return_std:
                    continue
                if self.factor is not None:
                    latent = factor_variance(K, *self.factor)
                    if c != 1.0:
                        latent *= c * c
                    latent = D - latent
                else:
                    Kc = c * K if c != 1.0 else K
                    latent = latent_variance(self.kind, Kc, D, self.L, self.LB)
                std[rows] = predictive_std(latent, noise, self.target_scaling)
        if not return_std:
            return mean
        return mean, std


# --------------------------------------------------------------------------- a lean covariance
def compile_covariance(kernel, Z: np.ndarray):
    """``f(X) -> (K, D, N)`` equal to :func:`cross_covariance` (kernel, X, Z), with Z fixed.

    The same elementwise formulas (the registry's ``value`` functions, the same
    order of operations), without the gradient bookkeeping and with Z's scaled
    rows and norms computed once: what a one-row online step needs. Returns None
    for a kernel it does not cover (periodic parts); :class:`Posterior` then
    uses :func:`cross_covariance`.
    """
    from sklearn.gaussian_process import kernels as sk

    from wheelgp.kernels.on_dimension import OnDimension
    from wheelgp.kernels.registry import rational_quadratic_terms, spec_of

    def mul(a, b):
        if np.ndim(a) == 0 and np.ndim(b) == 0:
            return float(a) * float(b)
        return a * b

    def add(a, b):
        if np.ndim(a) == 0 and a == 0:
            return b
        if np.ndim(b) == 0 and b == 0:
            return a
        return a + b

    def build(k, cols):
        if isinstance(k, sk.Sum | sk.Product):
            f1, f2 = build(k.k1, cols), build(k.k2, cols)
            if f1 is None or f2 is None:
                return None
            if isinstance(k, sk.Sum):

                def total(X):
                    (K1, D1, N1), (K2, D2, N2) = f1(X), f2(X)
                    return add(K1, K2), add(D1, D2), N1 + N2

                return total

            def product(X):
                (K1, D1, N1), (K2, D2, N2) = f1(X), f2(X)
                N = (N1 * (float(D2) + N2) if N1 else 0.0) + (float(D1) * N2 if N2 else 0.0)
                return mul(K1, K2), mul(D1, D2), N

            return product
        if isinstance(k, OnDimension):
            if cols is not None:
                return None
            return build(k.kernel, [int(k.dim)])
        spec = spec_of(k)
        if spec is None:
            return None
        if spec.family == "constant":
            c = float(k.constant_value)
            return lambda X: (c, c, 0.0)
        if spec.family == "white":
            v = float(k.noise_level)
            return lambda X: (0.0, 0.0, v)
        Zc = Z if cols is None else Z[:, cols]
        if spec.family == "dot_product":
            s0sq = float(k.sigma_0) ** 2
            ZT = np.ascontiguousarray(Zc.T)

            def dot(X):
                Xc = X if cols is None else X[:, cols]
                return Xc @ ZT + s0sq, np.einsum("ij,ij->i", Xc, Xc) + s0sq, 0.0

            return dot
        if spec.family not in ("stationary", "rational_quadratic"):
            return None
        ls = np.atleast_1d(np.asarray(k.length_scale, dtype=float))
        if spec.family == "rational_quadratic" and ls.size > 1:
            return None
        Zs = Zc / ls
        ZsT = np.ascontiguousarray(Zs.T)
        zz = np.einsum("ij,ij->i", Zs, Zs)[None, :]
        alpha = float(k.alpha) if spec.family == "rational_quadratic" else None
        value = spec.value

        def stationary(X):
            Xs = (X if cols is None else X[:, cols]) / ls
            s = Xs @ ZsT
            s *= -2.0
            s += np.einsum("ij,ij->i", Xs, Xs)[:, None]
            s += zz
            np.maximum(s, 0.0, out=s)
            if alpha is not None:
                return rational_quadratic_terms(s, alpha)[0], 1.0, 0.0
            return value(s, np.sqrt(s))[0], 1.0, 0.0

        return stationary

    return build(kernel, None)


# --------------------------------------------------------------------------- files
def write_posterior(model, json_path, npz_path) -> None:
    """Write a fit's posterior as JSON + NPZ (atomically); a failed fit writes its status
    and no arrays, so the surrogate stage can pass it over."""
    from wheelgp.io import atomic_path, write_json

    if model is not None and model.ok:
        meta, arrays = export_posterior(model)
        meta["status"] = "ok"
    else:
        status = "missing" if model is None else model.status
        meta, arrays = {"format": POSTERIOR_FORMAT, "status": status}, {}
    with atomic_path(npz_path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)
    write_json(meta, json_path)


def read_posterior(json_path, npz_path) -> tuple[dict, dict[str, np.ndarray]]:
    """``(meta, arrays)`` as :func:`write_posterior` wrote them (no pickle)."""
    import json
    from pathlib import Path

    meta = json.loads(Path(json_path).read_text())
    with np.load(npz_path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    return meta, arrays
