r"""The base kernels: one entry each, read by everything that handles kernels.

Each :class:`BaseKernelSpec` gives a base kernel's name, aliases, sklearn
class, hyperparameters (sklearn's theta order, defaults, bounds), its
covariance formula (in the entry's ``formula``) and the elementwise
covariance and log-space derivatives as functions of precomputed geometry.
Parsing and JSON (:mod:`wheelgp.kernels.expr`), the fast likelihood's
builder and support check (:mod:`wheelgp.gp.likelihood`) and the cross
covariance (:func:`wheelgp.gp.cross_covariance`) all dispatch through
:func:`spec_of` / :func:`get_spec`. Adding a base kernel of an existing
``family`` is one entry in :data:`REGISTRY`.

Notation: :math:`d = x - z` (one input column, or all of them),
:math:`s = \lVert d \rVert^2/\ell^2` (ARD: :math:`\sum_k d_k^2/\ell_k^2`),
:math:`r = \sqrt s`. Every elementwise function below takes arrays of any
shape, so it serves a square training covariance K(X, X) and a cross
covariance K(X, Z) alike. Derivatives are with respect to the *logarithm*
of each hyperparameter, as sklearn's ``theta``.

Stationary kernels (``family="stationary"``) are described by
:math:`k(s)` and the weight :math:`\phi = -2\,k'(s)`:

* :math:`\partial K/\partial \log\ell = \phi\, s` (one length scale);
* :math:`\partial K/\partial \log\ell_k = \phi\, d_k^2/\ell_k^2` (ARD).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from sklearn.gaussian_process import kernels as sk

_SQRT3, _SQRT5 = math.sqrt(3.0), math.sqrt(5.0)


@dataclass(frozen=True)
class Hyperparameter:
    """One hyperparameter of a base kernel (sklearn's attribute name)."""

    name: str
    default: float
    bounds: tuple[float, float]


@dataclass(frozen=True)
class BaseKernelSpec:
    r"""A base kernel.

    Attributes
    ----------
    name : str
        canonical name (``RBF``, ``Matern52`` ...).
    sklearn_class : type
        the sklearn kernel class; ``fixed`` holds constructor arguments that
        select this kernel within the class (``Matern(nu=2.5)``).
    hyperparameters : tuple of Hyperparameter
        in sklearn's theta order (alphabetical), with defaults and bounds for
        standardised inputs and a normalised target.
    family : str
        how the fast likelihood computes it: ``stationary``,
        ``rational_quadratic``, ``periodic``, ``dot_product``, ``constant``,
        ``white``.
    formula : str
        the covariance :math:`k(x, z)`.
    ard_capable : bool
        may carry one length scale per input (``RBF(ard)``).
    aliases : tuple of str
        other accepted spellings (compared lower-case, without ``_``/spaces).
    value, weight, weight_times_s : callables
        stationary family only: :math:`k` and :math:`\phi`, :math:`\phi s` as
        functions ``(s, r) -> (K, aux)`` and ``(K, s, r, aux) -> array``
        (``aux`` holds intermediates such as :math:`e^{-\sqrt3 r}`).
    """

    name: str
    sklearn_class: type
    hyperparameters: tuple[Hyperparameter, ...]
    family: str
    formula: str
    fixed: dict = field(default_factory=dict)
    ard_capable: bool = False
    aliases: tuple[str, ...] = ()
    value: Callable | None = None
    weight: Callable | None = None
    weight_times_s: Callable | None = None

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(h.name for h in self.hyperparameters)

    @property
    def defaults(self) -> dict:
        return {h.name: h.default for h in self.hyperparameters}

    def make(self, **kwargs) -> sk.Kernel:
        """The sklearn kernel with ``kwargs`` (values and ``*_bounds``)."""
        return self.sklearn_class(**self.fixed, **kwargs)

    def matches(self, kernel: sk.Kernel) -> bool:
        """Whether the sklearn kernel ``kernel`` is this base kernel."""
        if type(kernel) is not self.sklearn_class:
            return False
        return all(getattr(kernel, k) == v for k, v in self.fixed.items())


# --------------------------------------------------------------------------- stationary
def _rbf_value(s, r):
    return np.exp(-0.5 * s), None


def _rbf_weight(K, s, r, aux):
    return K


def _rbf_weight_s(K, s, r, aux):
    return K * s


def _m12_value(s, r):
    return np.exp(-r), None


def _m12_weight(K, s, r, aux):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(r > 0, K / r, 0.0)


def _m12_weight_s(K, s, r, aux):
    return K * r


def _m32_value(s, r):
    a = _SQRT3 * r
    e = np.exp(-a)
    return (1.0 + a) * e, (a, e)


def _m32_weight(K, s, r, aux):
    return 3.0 * aux[1]


def _m32_weight_s(K, s, r, aux):
    a, e = aux
    return (a * a) * e


def _m52_value(s, r):
    a = _SQRT5 * r
    e = np.exp(-a)
    return (1.0 + a + a * a / 3.0) * e, (a, e)


def _m52_weight(K, s, r, aux):
    a, e = aux
    return (5.0 / 3.0) * (1.0 + a) * e


def _m52_weight_s(K, s, r, aux):
    a, e = aux
    return (a * a / 3.0) * (1.0 + a) * e


# --------------------------------------------------------------------------- others
def rational_quadratic_terms(s, alpha):
    r"""``(K, log_base, s_over_base)`` with base :math:`= 1 + s/2\alpha`."""
    base = 1.0 + s / (2.0 * alpha)
    log_base = np.log(base)
    return np.exp(-alpha * log_base), log_base, s / base


def rational_quadratic_gradient(K, log_base, s_over_base, alpha):
    r""":math:`\partial K/\partial\log\alpha`, :math:`\partial K/\partial\log\ell` (theta order).

    :math:`\partial K/\partial\log\alpha = K(-\alpha\log b + s/2b)`,
    :math:`\partial K/\partial\log\ell = K s / b`.
    """
    return [K * (-alpha * log_base + 0.5 * s_over_base), K * s_over_base]


def periodic_value(sin2, length_scale):
    r""":math:`\exp(-2\sin^2(\pi d/p)/\ell^2)` from :math:`\sin^2(\pi d/p)`."""
    return np.exp((-2.0 / length_scale**2) * sin2)


def periodic_gradient(K, sin2, arg_sin_cos, length_scale):
    r""":math:`\partial K/\partial\log\ell = 4\sin^2/\ell^2\,K`,
    :math:`\partial K/\partial\log p = 4 (\pi d/p)\sin\cos/\ell^2\,K` (theta order)."""
    c = 4.0 / length_scale**2
    return [c * sin2 * K, c * arg_sin_cos * K]


_LS = Hyperparameter("length_scale", 1.0, (1e-3, 1e3))


def _one_parameter(name, sklearn_class, parameter, family, formula, aliases):
    """An entry with one hyperparameter ``(name, bounds)``, default 1."""
    hyper = Hyperparameter(parameter[0], 1.0, parameter[1])
    return BaseKernelSpec(name, sklearn_class, (hyper,), family, formula, aliases=aliases)


def _stationary(name, formula, functions, nu=None, aliases=()):
    """A stationary, ARD-capable entry: RBF (``nu=None``) or Matern with ``nu``."""
    value, weight, weight_times_s = functions
    return BaseKernelSpec(
        name,
        sk.RBF if nu is None else sk.Matern,
        (_LS,),
        "stationary",
        formula,
        fixed={} if nu is None else {"nu": nu},
        ard_capable=True,
        aliases=aliases,
        value=value,
        weight=weight,
        weight_times_s=weight_times_s,
    )


#: Every base kernel, in the order the thesis lists them. Bounds are for inputs
#: standardised to unit variance and a target normalised by ``normalize_y``:
#: sklearn's 1e-5..1e5 everywhere lets length scales run to 1e5 (a "close to
#: the bound" warning per irrelevant input) and periodicities to 1e-5 (a
#: numerically singular matrix); these ranges cover every scale a unit-variance
#: input can express.
REGISTRY: dict[str, BaseKernelSpec] = {
    spec.name: spec
    for spec in (
        _stationary(
            "RBF",
            r"k = \exp(-s/2)",
            (_rbf_value, _rbf_weight, _rbf_weight_s),
            aliases=("se", "squaredexponential"),
        ),
        _stationary("Matern12", r"k = \exp(-r)", (_m12_value, _m12_weight, _m12_weight_s), 0.5),
        _stationary(
            "Matern32",
            r"k = (1 + \sqrt3 r)\exp(-\sqrt3 r)",
            (_m32_value, _m32_weight, _m32_weight_s),
            1.5,
            # sklearn's Matern() default is nu=1.5, as the thesis used
            aliases=("matern",),
        ),
        _stationary(
            "Matern52",
            r"k = (1 + \sqrt5 r + 5r^2/3)\exp(-\sqrt5 r)",
            (_m52_value, _m52_weight, _m52_weight_s),
            2.5,
        ),
        BaseKernelSpec(
            "RationalQuadratic",
            sk.RationalQuadratic,
            (Hyperparameter("alpha", 1.0, (1e-3, 1e3)), _LS),
            "rational_quadratic",
            r"k = (1 + s/2\alpha)^{-\alpha}",
            aliases=("rq",),
        ),
        BaseKernelSpec(
            "Periodic",
            sk.ExpSineSquared,
            (_LS, Hyperparameter("periodicity", 1.0, (1e-2, 1e2))),
            "periodic",
            r"k = \exp(-2\sin^2(\pi\lVert d\rVert/p)/\ell^2)",
            aliases=("per", "expsinesquared"),
        ),
        _one_parameter(
            "DotProduct",
            sk.DotProduct,
            ("sigma_0", (1e-5, 1e3)),
            "dot_product",
            r"k = \sigma_0^2 + x \cdot z",
            ("linear", "lin"),
        ),
        _one_parameter(
            "Constant",
            sk.ConstantKernel,
            ("constant_value", (1e-5, 1e5)),
            "constant",
            r"k = c",
            ("constantkernel", "c"),
        ),
        _one_parameter(
            "White",
            sk.WhiteKernel,
            ("noise_level", (1e-8, 1e1)),
            "white",
            r"k = v\,[x = z]\ (\text{only on the training covariance's diagonal})",
            ("whitekernel", "wn", "noise"),
        ),
    )
}

#: Names of the base kernels, in the order the thesis lists them.
BASE_KERNELS: tuple[str, ...] = tuple(REGISTRY)

#: Default bounds by hyperparameter name (every base kernel's, merged).
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    h.name: h.bounds for spec in REGISTRY.values() for h in spec.hyperparameters
}

_ALIASES = {
    alias: spec.name for spec in REGISTRY.values() for alias in (spec.name.lower(), *spec.aliases)
}


def base_kernel_name(name: str) -> str:
    """Canonical base-kernel name for ``name`` or an alias (``Linear``, ``SE``, ...)."""
    canonical = _ALIASES.get(name.replace("_", "").replace(" ", "").lower())
    if canonical is None:
        raise ValueError(f"unknown base kernel {name!r}; known: {', '.join(BASE_KERNELS)}")
    return canonical


def get_spec(name: str) -> BaseKernelSpec:
    """The entry of base kernel ``name`` (aliases accepted)."""
    return REGISTRY[base_kernel_name(name)]


def spec_of(kernel: sk.Kernel) -> BaseKernelSpec | None:
    """The entry an sklearn (non-composite) kernel is, or None if it is not a base kernel.

    ``Matern(nu=inf)`` is sklearn's RBF under another class and maps to ``RBF``.
    """
    for spec in REGISTRY.values():
        if spec.matches(kernel):
            return spec
    if type(kernel) is sk.Matern and kernel.nu == np.inf:
        return REGISTRY["RBF"]
    return None
