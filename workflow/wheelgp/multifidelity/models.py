r"""Multi-fidelity GP models: a low-fidelity GP, AR1 and NARGP.

Notation: ``x`` are the inputs of the high-fidelity dataset (``d`` columns),
``f_L`` the low-fidelity latent function, ``m(x)`` and ``v(x)`` its GP
posterior mean and (noise-free) variance. Both high-fidelity models are
fitted as GPs, through :func:`wheelgp.gp.fit.fit_gp`, on the
augmented inputs ``z = (x, m(x))`` (``d + 1`` columns); a kernel found by the
search on ``x`` is put back on the first ``d`` columns with
:func:`on_input_columns`.

* :class:`LowFidelityGP`: the low-fidelity GP, fitted first (the recursive
  scheme of Le Gratiet 2013: each level is fitted given the level below).
* :class:`AR1` (Kennedy & O'Hagan 2000):
  :math:`f_H(x) = \rho(x) f_L(x) + \delta(x)`, with
  :math:`\rho(x) = g(x)^\top\beta_\rho` (``g = 1``: constant; ``g = (1, x)``:
  linear) and :math:`\delta` a GP with the high-fidelity search kernel and a
  constant mean :math:`\beta_\delta`. As in Le Gratiet's recursive co-kriging
  (2013), the coefficients :math:`\beta = (\beta_\rho, \beta_\delta)` have a
  flat prior: the model is universal kriging with the regression basis
  :math:`h(z) = (m\,g(x), 1)` (:class:`~wheelgp.gp.kriging.UniversalKrigingGPR`),
  :math:`\beta` is the generalized least-squares estimate with covariance
  :math:`(H^\top K_\delta^{-1} H)^{-1}`, and :math:`\delta`'s hyperparameters
  maximise the restricted likelihood. (A Gaussian prior
  :math:`\beta \sim N(0, \Sigma)` whose scale is fitted by marginal likelihood
  lets a flexible :math:`\delta` absorb :math:`\rho\,m` and drive
  :math:`\Sigma`, hence :math:`\rho`, to zero; a flat prior cannot.) The
  predictive variance is analytic:

  .. math:: \mathrm{Var}[y_H(x)] = \sigma^2_{UK}(z) + E[\rho(x)^2]\, v(x),

  the first term universal kriging's variance at ``z = (x, m(x))``
  (:math:`\delta`'s variance, noise and the uncertainty of :math:`\hat\beta`),
  the second the low-fidelity uncertainty carried through :math:`\rho`.
* :class:`NARGP` (Perdikaris et al. 2017):
  :math:`f_H(x) = g(x, f_L(x))` with
  :math:`k(z, z') = k_x(x, x')\, k_f(f, f') + k_\delta(x, x')`
  (``k_x`` the search kernel without its noise term, ``k_f`` an RBF on the
  low-fidelity value, ``k_\delta`` the search kernel). The prediction
  integrates over :math:`f_L(x) \sim N(m(x), v(x))` by seeded Monte Carlo:
  mean and variance of the mixture of ``n_samples`` GP predictions.

The low-fidelity values at the high-fidelity training inputs are the
posterior means ``m(x)``: the two datasets are paired by scenario, not by
input point, so the designs are not nested and the low-fidelity code is
never run at a high-fidelity input.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import partial

import numpy as np
from sklearn.gaussian_process import kernels as sk

from wheelgp.gp.fit import PROTOCOL, FitConfig, FittedGP, fit_gp, make_scaler, predict_gp
from wheelgp.gp.kriging import UniversalKrigingGPR
from wheelgp.gp.likelihood import FastGaussianProcessRegressor
from wheelgp.kernels import DEFAULT_BOUNDS, Base, KernelExpr, OnColumns, OnDimension, Sum

#: Forms of the AR1 scale factor rho(x).
RHO_FORMS = ("constant", "linear")


def as_expr(kernel) -> KernelExpr:
    """A ``KernelExpr`` from an expression or its JSON dict."""
    return kernel if isinstance(kernel, KernelExpr) else KernelExpr.from_json(kernel)


def on_input_columns(kernel, columns) -> sk.Kernel:
    """The sklearn kernel of ``kernel`` acting on ``columns`` of a wider input.

    A base kernel on all inputs becomes an :class:`OnColumns` wrapper; a base
    kernel on input ``d_j`` acts on ``columns[j]``; ``Constant`` and ``White``
    do not look at the inputs and stay as they are.
    """
    expr = as_expr(kernel)
    columns = tuple(int(c) for c in columns)

    def convert(node):
        if isinstance(node, Base):
            inner = node.to_sklearn(len(columns))
            if node.name in ("Constant", "White"):
                return inner
            if node.dim is None:
                return OnColumns(inner, columns)
            return OnDimension(inner.kernel, columns[node.dim])
        parts = [convert(child) for child in node.children]
        out = parts[0]
        for part in parts[1:]:
            out = out + part if isinstance(node, Sum) else out * part
        return out

    return convert(expr)


def without_noise(kernel) -> KernelExpr:
    """``kernel`` without its top-level ``White`` summands (the signal part)."""
    expr = as_expr(kernel)
    signal = [s for s in expr.summands() if not (isinstance(s, Base) and s.name == "White")]
    if not signal:
        raise ValueError(f"kernel {expr} has no signal term besides White noise")
    return signal[0] if len(signal) == 1 else Sum(signal)


def target_scale(y: np.ndarray, config: FitConfig) -> float:
    """The factor ``fit_gp`` divides the target by (sklearn's ``normalize_y`` std)."""
    if not config.normalize_y:
        return 1.0
    std = float(np.std(y))
    return std if std > 0 else 1.0


def white_noise_level(kernel: sk.Kernel) -> float:
    """Sum of the ``WhiteKernel`` noise levels in a fitted kernel (normalised units)."""
    if isinstance(kernel, sk.WhiteKernel):
        return float(kernel.noise_level)
    if isinstance(kernel, sk.Sum):
        return white_noise_level(kernel.k1) + white_noise_level(kernel.k2)
    return 0.0


def _require_ok(model: FittedGP, what: str) -> None:
    if not model.ok:
        raise RuntimeError(f"multifidelity: the {what} GP fit failed ({model.status})")


@dataclass
class LowFidelityGP:
    """The low-fidelity GP and its latent (noise-free) predictive variance.

    Attributes
    ----------
    model : FittedGP
    noise_variance : float
        observation-noise variance of the fitted ``White`` terms, in target
        units squared: subtracted from the predictive variance to get the
        variance of :math:`f_L` itself, which is what AR1 and NARGP propagate.
    """

    model: FittedGP
    noise_variance: float

    @classmethod
    def fit(
        cls, kernel, X, y, config: FitConfig = PROTOCOL, random_state=0, runs=None
    ) -> LowFidelityGP:
        """``runs``: the rows' :class:`~wheelgp.gp.runs.RowRuns` (``config.noise == "run"``)."""
        model = fit_gp(as_expr(kernel), X, y, config, random_state, runs=runs)
        _require_ok(model, "low-fidelity")
        # what a row of a new run adds beside f_L: white noise and the run term
        noise = white_noise_level(model.kernel_) * target_scale(y, config) ** 2
        return cls(model, noise + model.new_run_variance)

    def predict(self, X: np.ndarray, chunk: int = 2000) -> tuple[np.ndarray, np.ndarray]:
        """Posterior mean and latent variance of :math:`f_L` at ``X``."""
        mean, std = predict_gp(self.model, X, chunk)
        return mean, np.maximum(std**2 - self.noise_variance, 0.0)


def augment(X: np.ndarray, low_mean: np.ndarray) -> np.ndarray:
    """``z = (x, m(x))``: the inputs with the low-fidelity value as last column."""
    return np.column_stack([np.asarray(X, dtype=float), np.asarray(low_mean, dtype=float)])


class AR1Basis:
    r"""The AR1 regression basis on the (scaled) augmented inputs ``z = (x, m)``.

    Columns: :math:`m\,g(x)` (``g = 1`` for a constant rho, ``(1, x)`` for a
    linear one), then a constant for the mean of :math:`\delta`. A class, not
    a closure, so that a fitted model pickles.
    """

    def __init__(self, n_features: int, rho: str = "constant"):
        if rho not in RHO_FORMS:
            raise ValueError(f"AR1: rho must be one of {RHO_FORMS}, got {rho!r}")
        self.n_features, self.rho = int(n_features), rho

    def rho_basis(self, Zs: np.ndarray) -> np.ndarray:
        """``g(x)``: the rows that multiply the rho coefficients."""
        ones = np.ones((Zs.shape[0], 1))
        return ones if self.rho == "constant" else np.hstack([ones, Zs[:, : self.n_features]])

    @property
    def n_rho(self) -> int:
        return 1 if self.rho == "constant" else 1 + self.n_features

    def __call__(self, Zs: np.ndarray) -> np.ndarray:
        Zs = np.asarray(Zs, dtype=float)
        m = Zs[:, [self.n_features]]
        return np.hstack([m * self.rho_basis(Zs), np.ones((Zs.shape[0], 1))])


#: Input scalings under which ``rho * m`` stays linear in ``m`` (affine maps).
AFFINE_SCALINGS = ("standard", "robust", "none")


@dataclass
class AR1:
    """Kennedy-O'Hagan AR1, fitted recursively on a fitted low-fidelity GP.

    Parameters
    ----------
    delta_kernel : KernelExpr or its JSON dict
        kernel of the discrepancy :math:`\\delta(x)` (the high-fidelity
        search kernel; its hyperparameters are the starting point).
    rho : {"constant", "linear"}
        form of :math:`\\rho(x)`.
    config : FitConfig
        the fit protocol (an affine input scaling, target normalisation, restarts).
    random_state : int
    residual_start : bool
        start the REML fit of :math:`\\delta`'s hyperparameters from an ML
        fit of the search kernel to the residual :math:`y - \\hat\\rho m - c`
        (ordinary least squares), instead of from the search kernel's own
        hyperparameters (fitted to ``y`` itself).

    Attributes (after :meth:`fit`)
    ------------------------------
    model_ : FittedGP  (its regressor a :class:`~wheelgp.gp.kriging.UniversalKrigingGPR`)
    beta_mean_, beta_cov_ : GLS estimate of the rho coefficients and its
        covariance, in the fitted (scaled) units; :meth:`rho_posterior`
        converts to target units.
    """

    delta_kernel: object
    rho: str = "constant"
    config: FitConfig = PROTOCOL
    random_state: int = 0
    residual_start: bool = False
    model_: FittedGP | None = field(default=None, repr=False)

    def fit(self, X: np.ndarray, y: np.ndarray, low_mean: np.ndarray, runs=None) -> AR1:
        """``runs``: the rows' :class:`~wheelgp.gp.runs.RowRuns`, needed with
        ``config.noise == "run"`` (δ then has the run term beside its white noise)."""
        if self.config.input_scaling not in AFFINE_SCALINGS:
            raise ValueError(
                f"AR1: input scaling {self.config.input_scaling!r} is not affine, so rho * m "
                f"would not be linear in m (use one of {AFFINE_SCALINGS})"
            )
        d = X.shape[1]
        Z = augment(X, low_mean)
        self.basis_ = AR1Basis(d, self.rho)
        kernel = on_input_columns(self.delta_kernel, range(d))
        if self.residual_start:
            kernel = self._residual_kernel(kernel, Z, y, runs)
        regressor = partial(UniversalKrigingGPR, basis=self.basis_)
        self.model_ = fit_gp(
            kernel, Z, y, self.config, self.random_state, regressor=regressor, runs=runs
        )
        _require_ok(self.model_, "AR1")
        self.n_features_ = d
        gp = self.model_.pipeline[-1]
        self.y_scale_ = target_scale(y, self.config)
        scaler = self.model_.pipeline[0]
        # the change of the scaled low-fidelity column per unit of m
        probe = scaler.transform(np.vstack([np.zeros(d + 1), np.eye(d + 1)[d]]))
        self.m_scale_ = float(probe[1, d] - probe[0, d])
        p = self.basis_.n_rho
        self.beta_mean_ = gp.beta_[:p]
        self.beta_cov_ = gp.beta_cov_[:p, :p]
        return self

    def _residual_kernel(self, kernel: sk.Kernel, Z: np.ndarray, y: np.ndarray, runs) -> sk.Kernel:
        """The kernel fitted by ML to the least-squares residual of ``y`` on the basis."""
        Zs = make_scaler(self.config.input_scaling).fit_transform(Z)
        H = self.basis_(Zs)
        coef, *_ = np.linalg.lstsq(H, y, rcond=None)
        start = fit_gp(kernel, Z, y - H @ coef, self.config, self.random_state, runs=runs)
        return start.kernel_ if start.ok else kernel

    def _rho_moments(self, X: np.ndarray, low_mean: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Zs = self.model_.pipeline[0].transform(augment(X, low_mean))
        G = self.basis_.rho_basis(Zs)
        to_target = self.y_scale_ * self.m_scale_
        mean = G @ self.beta_mean_ * to_target
        var = np.einsum("ij,jk,ik->i", G, self.beta_cov_, G) * to_target**2
        return mean, np.maximum(var, 0.0)

    def rho_posterior(self, X: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """GLS estimate and std of :math:`\\rho` (target units per low-fidelity unit).

        Constant rho: arrays of one value. Linear rho: its value at each row
        of ``X`` (default: the training inputs' centre, the intercept).
        """
        if X is None:
            X = self.model_.pipeline[0].inverse_transform(np.zeros((1, self.n_features_ + 1)))
            X = X[:, : self.n_features_]
        mean, var = self._rho_moments(X, np.zeros(len(X)))
        return mean, np.sqrt(var)

    def predict(self, X, low_mean, low_var, chunk: int = 2000):
        """Mean and std of the observed high-fidelity target (noise included)."""
        mean, std = predict_gp(self.model_, augment(X, low_mean), chunk)
        rho_mean, rho_var = self._rho_moments(X, low_mean)
        var = std**2 + (rho_mean**2 + rho_var) * np.asarray(low_var, dtype=float)
        return mean, np.sqrt(var)


@dataclass
class NARGP:
    """Nonlinear autoregressive GP (Perdikaris et al. 2017).

    Parameters
    ----------
    kernel : KernelExpr or its JSON dict
        the high-fidelity search kernel: ``k_δ`` as it is, ``k_x`` without its
        ``White`` terms.
    n_samples : int
        Monte Carlo draws of :math:`f_L(x)` per prediction.
    config : FitConfig
    random_state : int
        seeds the fit's restarts and the Monte Carlo draws.
    linear_mean : bool
        add AR1's term :math:`\\rho f_L(x) + c` as a GLS mean (flat prior on
        :math:`\\rho, c`, restricted likelihood, as :class:`AR1`), so that
        ``g`` models only the departure from a linear map of the low fidelity.
    """

    kernel: object
    n_samples: int = 32
    config: FitConfig = PROTOCOL
    random_state: int = 0
    linear_mean: bool = False
    model_: FittedGP | None = field(default=None, repr=False)

    def _kernel(self, d: int) -> sk.Kernel:
        k_x = on_input_columns(without_noise(self.kernel), range(d))
        k_f = OnDimension(sk.RBF(1.0, DEFAULT_BOUNDS["length_scale"]), d)
        return k_x * k_f + on_input_columns(self.kernel, range(d))

    def fit(self, X: np.ndarray, y: np.ndarray, low_mean: np.ndarray, runs=None) -> NARGP:
        """``runs``: the rows' :class:`~wheelgp.gp.runs.RowRuns` (``config.noise == "run"``)."""
        d = X.shape[1]
        regressor = FastGaussianProcessRegressor
        if self.linear_mean:
            if self.config.input_scaling not in AFFINE_SCALINGS:
                raise ValueError(
                    f"NARGP: linear_mean needs an affine input scaling {AFFINE_SCALINGS}"
                )
            regressor = partial(UniversalKrigingGPR, basis=AR1Basis(d, "constant"))
        self.model_ = fit_gp(
            self._kernel(d),
            augment(X, low_mean),
            y,
            self.config,
            self.random_state,
            regressor=regressor,
            runs=runs,
        )
        _require_ok(self.model_, "NARGP")
        return self

    def predict(self, X, low_mean, low_var, chunk: int = 2000):
        """Mixture mean and std over ``n_samples`` draws of the low-fidelity value."""
        if self.n_samples < 1:
            raise ValueError(f"NARGP: n_samples must be >= 1, got {self.n_samples}")
        rng = np.random.default_rng(self.random_state)
        low_std = np.sqrt(np.asarray(low_var, dtype=float))
        means, second = np.zeros(len(X)), np.zeros(len(X))
        for _ in range(self.n_samples):
            f = low_mean + low_std * rng.standard_normal(len(X))
            mean, std = predict_gp(self.model_, augment(X, f), chunk)
            means += mean
            second += std**2 + mean**2
        mean = means / self.n_samples
        var = np.maximum(second / self.n_samples - mean**2, 1e-24)
        return mean, np.sqrt(var)
