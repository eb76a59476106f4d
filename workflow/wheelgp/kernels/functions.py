r"""The project's own kernel functions :math:`x \mapsto k(x, 0)` (thesis Alg. 2).

Algorithm 2 maps each standardised principal component through "the kernel
function" and compares the result with the target. With sklearn's kernels
three of the nine base kernels are degenerate at the reference point 0:
``DotProduct`` gives the constant :math:`\sigma_0^2 + x \cdot 0`,
``ConstantKernel`` a constant and ``WhiteKernel`` zero for every x ≠ 0. The
thesis wrote its own functions for this reason (§3.6.2); ours, with unit
hyperparameters on standardised inputs (one input, scalar x):

==================  ===================================================  =====================
name                :math:`f(x)`                                          note
==================  ===================================================  =====================
RBF                 :math:`\exp(-x^2/2)`                                  k(x, 0), ℓ = 1
Matern12            :math:`\exp(-|x|)`
Matern32            :math:`(1+\sqrt3|x|)\exp(-\sqrt3|x|)`
Matern52            :math:`(1+\sqrt5|x|+\tfrac53x^2)\exp(-\sqrt5|x|)`
RationalQuadratic   :math:`(1 + x^2/2)^{-1}`                              α = 1
Periodic            :math:`\exp(-2\sin^2(\pi x))`                          period 1
DotProduct          :math:`x`                                             k(x, 1) − σ0²: the
                                                                          linear kernel's profile
                                                                          through the unit point
Constant            :math:`1`                                             the constant function
White               :math:`0`                                             white noise has no
                                                                          mean structure
==================  ===================================================  =====================

Only ``DotProduct``, ``Constant`` and ``White`` differ from sklearn's
``k(x, 0)``; the stationary kernels are exactly sklearn's profile.
"""

from __future__ import annotations

import numpy as np

_S3, _S5 = np.sqrt(3.0), np.sqrt(5.0)


def _matern32(x):
    a = _S3 * np.abs(x)
    return (1.0 + a) * np.exp(-a)


def _matern52(x):
    a = _S5 * np.abs(x)
    return (1.0 + a + a * a / 3.0) * np.exp(-a)


#: name -> f(x) = k(x, 0) as described in the module docstring.
KERNEL_FUNCTIONS = {
    "RBF": lambda x: np.exp(-0.5 * x * x),
    "Matern12": lambda x: np.exp(-np.abs(x)),
    "Matern32": _matern32,
    "Matern52": _matern52,
    "RationalQuadratic": lambda x: 1.0 / (1.0 + 0.5 * x * x),
    "Periodic": lambda x: np.exp(-2.0 * np.sin(np.pi * x) ** 2),
    "DotProduct": lambda x: np.asarray(x, dtype=float).copy(),
    "Constant": lambda x: np.ones_like(x, dtype=float),
    "White": lambda x: np.zeros_like(x, dtype=float),
}


def kernel_function(name: str):
    """The function :math:`k(x, 0)` of base kernel ``name`` (see the table above)."""
    from wheelgp.kernels.expr import base_kernel_name

    return KERNEL_FUNCTIONS[base_kernel_name(name)]
