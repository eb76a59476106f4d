"""Bekker and Wong–Reece closed forms for a rigid wheel (docs/simulator.md section 1).

Angles are measured from the downward vertical, positive forward; the exit
angle is 0 (sand). All functions are vectorised: parameters broadcast against
each other (typically one value per run).
"""

from __future__ import annotations

import numpy as np

_GL_NODES, _GL_WEIGHTS = (a.astype(np.float32) for a in np.polynomial.legendre.leggauss(16))


def bekker_load(sinkage, *, n, k_c, k_phi, radius, width):
    """Rigid-wheel load at static sinkage ``z`` (inverse of Bekker's sinkage formula).

    ``W(z) = (3 - n) / 3 * (k_c + b k_phi) * sqrt(2 r) * z^((2n + 1) / 2)``.
    """
    z = np.maximum(sinkage, 0.0)
    return (3 - n) / 3 * (k_c + width * k_phi) * np.sqrt(2 * radius) * z ** ((2 * n + 1) / 2)


def bekker_sinkage(load, *, n, k_c, k_phi, radius, width):
    """Static sinkage of a rigid wheel under ``load`` N: the inverse of :func:`bekker_load`."""
    coeff = (3 - n) / 3 * (k_c + width * k_phi) * np.sqrt(2 * radius)
    return (np.maximum(load, 0.0) / coeff) ** (2 / (2 * n + 1))


def traction_ratio(
    entry_angle,
    slip,
    *,
    n,
    k_c,
    k_phi,
    cohesion,
    friction_angle,
    shear_modulus,
    c1,
    c2,
    radius,
    width,
    stiffening=1.0,
):
    """Wong–Reece drawbar-pull-to-load ratio ``rho = DP / W`` of a rigid wheel.

    With entry angle ``theta_1``, exit angle 0 and max-stress angle
    ``theta_m = (c1 + c2 s) theta_1``, the normal stress is
    ``sigma(theta) = S (k_c / b + k_phi) r^n (cos theta - cos theta_1)^n`` in
    front of ``theta_m`` and the same at the mirrored angle
    ``theta* = theta_1 - theta (theta_1 - theta_m) / theta_m`` behind it
    (``S`` = ``stiffening``). The shear displacement is
    ``j = r [(theta_1 - theta) - (1 - s)(sin theta_1 - sin theta)]`` when driving
    (``s >= 0``) and ``r [(theta_1 - theta) - (sin theta_1 - sin theta) / (1 + s)]``
    when skidding, the shear stress Janosi–Hanamoto
    ``tau = (c + sigma tan phi)(1 - exp(-|j| / K)) sign(j)`` (thesis eq. 2.1 with
    its sign corrected), and

    ``W = r b int (sigma cos theta + tau sin theta)``,
    ``DP = r b int (tau cos theta - sigma sin theta)``,

    integrated over ``[0, theta_1]`` by 16-point Gauss–Legendre quadrature.

    Parameters broadcast; the result has their broadcast shape.
    """
    # float32 throughout: a ratio needs no more than 7 digits, and numpy's
    # float32 transcendental loops are several times faster than float64's
    # (this is most of the TerRA-like model's cost).
    f32 = np.float32
    theta1 = np.maximum(np.asarray(entry_angle, dtype=f32), f32(1e-3))[..., None]
    s = np.clip(np.asarray(slip, dtype=f32), f32(-0.999), f32(1.0))[..., None]
    radius, width = f32(radius), f32(width)

    def p(v):
        return np.asarray(v, dtype=f32)[..., None]

    n_, c1_, c2_ = p(n), p(c1), p(c2)
    theta = f32(0.5) * theta1 * (_GL_NODES + f32(1.0))
    weights = f32(0.5) * theta1 * _GL_WEIGHTS
    theta_m = np.clip(c1_ + c2_ * s, f32(0.05), f32(0.95)) * theta1
    theta_star = np.where(theta >= theta_m, theta, theta1 - theta * (theta1 - theta_m) / theta_m)
    cos1 = np.cos(theta1)
    scale = p(stiffening) * (p(k_c) / width + p(k_phi)) * radius**n_
    sigma = scale * np.maximum(np.cos(theta_star) - cos1, f32(0.0)) ** n_

    sin1 = np.sin(theta1)
    sin_t, cos_t = np.sin(theta), np.cos(theta)
    arc = theta1 - theta
    chord = sin1 - sin_t
    one = f32(1.0)
    j = radius * np.where(s >= 0, arc - (one - s) * chord, arc - chord / (one + s))
    tau_max = p(cohesion) + sigma * np.tan(p(friction_angle))
    tau = tau_max * -np.expm1(-np.abs(j) / p(shear_modulus)) * np.sign(j)

    load = np.sum(weights * (sigma * cos_t + tau * sin_t), axis=-1)
    pull = np.sum(weights * (tau * cos_t - sigma * sin_t), axis=-1)
    return (pull / np.maximum(load, f32(1e-9))).astype(float)
