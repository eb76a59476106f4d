"""Data-driven optimiser starts for a candidate's new hyperparameters.

A candidate of the compositional search inherits its parent's fitted values;
its new base kernels have none. Starting them from sklearn's defaults (every
length scale 1, every period 1) leaves the optimiser in whichever basin that
happens to lie in; periodic kernels in particular have a likelihood with one
local optimum per sub-harmonic of the period. :func:`data_driven_theta` gives
each new base kernel values read from the data instead:

* length scales from the input's spread: the median absolute pairwise difference
  of the column (for an ARD kernel on D inputs, each column's median times
  ``sqrt(D)``, so the scaled squared distance is about one);
* periods from the Lomb-Scargle periodogram against the input of the parent's
  residual (for a new summand: what it is to explain) or of the target (for a new
  factor of a fitted term), periodic length scale 1; :func:`subharmonic_theta`
  gives a second start at twice that period, because the periodogram of a cycle
  that is not a sinusoid can peak at its second harmonic;
* the amplitude of a new summand from the residual's variance over the target's
  (the target is normalised, so that is the share of the variance left over);
* a new noise level at a tenth of the residual variance.
"""

from __future__ import annotations

import numpy as np

from wheelgp.kernels import Base, KernelExpr
from wheelgp.kernels.expr import _map_bases

_STATIONARY = {"RBF", "Matern12", "Matern32", "Matern52", "RationalQuadratic"}


def median_spread(x, max_points: int = 300) -> float:
    """Median absolute pairwise difference of ``x`` (first ``max_points`` values); 1 if zero."""
    x = np.asarray(x, dtype=float)[:max_points]
    if len(x) < 2:
        return 1.0
    diff = np.abs(x[:, None] - x[None, :])[np.triu_indices(len(x), 1)]
    value = float(np.median(diff))
    return value if value > 0 else 1.0


def sample_spacing(x) -> float:
    """Median gap between consecutive distinct values of ``x``; 0 for a constant column."""
    values = np.unique(np.asarray(x, dtype=float))
    return float(np.median(np.diff(values))) if len(values) > 1 else 0.0


def residual_period(x, residual) -> float | None:
    """Period (units of x) at the Lomb-Scargle peak of ``residual`` against ``x``.

    Periods searched: four median sample spacings (above the Nyquist limit of an
    even grid) to half the range of x (a longer one is a trend, not a cycle).
    """
    x = np.asarray(x, dtype=float)
    r = np.asarray(residual, dtype=float)
    span = float(x.max() - x.min()) if len(x) else 0.0
    if span <= 0 or len(x) < 8 or not np.any(r != r[0]):
        return None
    spacing = sample_spacing(x) or span
    low, high = max(4.0 * spacing, span / 200.0), span / 2.0
    if not low < high:
        return None
    return periodogram_peak(x, r, low, high, 400)


def periodogram_peak(x, y, low: float, high: float, n: int) -> float:
    """The period, of ``n`` log-spaced from ``low`` to ``high`` (units of x), at the peak
    of the Lomb-Scargle periodogram of ``y`` (centred) against ``x``.

    The one periodogram of the search: :func:`residual_period` (data-driven starts:
    four sample spacings to half the range, on a candidate's residual) and
    :func:`wheelgp.search.candidates.periodogram_period` (the period start every new
    Periodic gets: 1/50 of the range to the range, on the target).
    """
    from scipy.signal import lombscargle

    periods = np.geomspace(low, high, n)
    power = lombscargle(x, y - y.mean(), 2.0 * np.pi / periods)
    return float(periods[int(np.argmax(power))])


def data_driven_values(
    base: Base, X, residual, y_var: float, new_summand: bool, period_factor: float = 1.0
) -> dict:
    """Hyperparameter values for an unfitted ``base`` read from (X, residual); a
    periodogram period is multiplied by ``period_factor``."""
    n_features = X.shape[1]
    share = float(np.var(residual) / y_var) if y_var > 0 else 1.0
    share = min(max(share, 1e-3), 1.0)
    name = base.name
    if name == "Constant":
        return {"constant_value": share if new_summand else 1.0}
    if name == "White":
        return {"noise_level": max(0.1 * share, 1e-4)}
    if name == "DotProduct":
        return {"sigma_0": 1.0}
    if name == "Periodic":
        column = base.dim if base.dim is not None else 0
        period = residual_period(X[:, column], residual)
        spread = float(np.ptp(X[:, column])) or 1.0
        period = period_factor * period if period else spread / 4.0
        return {"length_scale": 1.0, "periodicity": period}
    if name in _STATIONARY:
        if base.ard:
            scale = np.sqrt(n_features)
            ls = [median_spread(X[:, d]) * scale for d in range(n_features)]
        else:
            one = base.dim if base.dim is not None else (0 if n_features == 1 else None)
            ls = median_spread(X[:, one]) if one is not None else float(np.sqrt(n_features))
        out = {"length_scale": ls}
        if name == "RationalQuadratic":
            out["alpha"] = 1.0
        return out
    return {}  # pragma: no cover - every base kernel is handled above


def with_data_driven_values(
    expr: KernelExpr, X, residual, y, period_factor: float = 1.0
) -> KernelExpr:
    """``expr`` with every unfitted base kernel at data-driven values (fitted ones kept).

    Base kernels of a new summand read the parent's ``residual`` (what the summand
    is to explain; its ``Constant`` takes the residual's share of the variance);
    a new factor of a fitted term reads the centred target. The structure and
    the order of base kernels are unchanged.
    """
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    y_var = float(np.var(y))
    in_new_term = set()  # bases of summands that are new as a whole
    for term in expr.summands():
        if all(b.params is None for b in term.bases()):
            in_new_term.update(id(b) for b in term.bases())

    def fill(base):
        if base.params is not None:
            return base
        # a new summand explains what its parent left (the residual); a new factor
        # reshapes a fitted term, so its period and scale come from the target itself
        new_term = id(base) in in_new_term
        source = residual if new_term else y - y.mean()
        params = data_driven_values(base, X, source, y_var, new_term, period_factor)
        return Base(base.name, base.dim, params, base.bounds, base.ard)

    return _map_bases(expr, fill)


def data_driven_theta(expr: KernelExpr, X, residual, y, period_factor: float = 1.0) -> np.ndarray:
    """sklearn theta of :func:`with_data_driven_values` (``expr`` in the fit's order)."""
    X = np.asarray(X, dtype=float)
    filled = with_data_driven_values(expr, X, residual, y, period_factor)
    return filled.to_sklearn(X.shape[1]).theta


def subharmonic_theta(expr: KernelExpr, X, residual, y) -> np.ndarray | None:
    """:func:`data_driven_theta` with every periodogram period doubled; None when
    ``expr`` has no unfitted ``Periodic``.

    A periodic function that is not a sinusoid has power at its harmonics. In one
    sample the second harmonic (half the period) can carry more of it than the
    fundamental: on the recovery benchmark's trend + Periodic × SE draw 9 the
    periodogram peaked at half the true period, and every fit started there kept
    that period, adding a second Periodic for the fundamental. The likelihood has one
    basin per sub-harmonic; a start in each of the two likeliest lets it choose.
    """
    if not any(b.name == "Periodic" and b.params is None for b in expr.bases()):
        return None
    return data_driven_theta(expr, X, residual, y, period_factor=2.0)
