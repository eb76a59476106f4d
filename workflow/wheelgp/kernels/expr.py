"""Kernel expressions: trees of base kernels combined by ``+`` and ``×``.

A :class:`KernelExpr` is the project's representation of a kernel *family*
(its structure) plus, optionally, fitted hyperparameters. It converts to an
sklearn kernel (the representation of record for fitting), back from one,
to and from JSON, and to a readable string such as
``Constant × RBF(d2) × Periodic(d0) + White``.

Semantics: the expression is exactly the sklearn kernel it converts to. Base
kernels carry no hidden signal variance, so an amplitude is an explicit
``Constant`` factor (``Constant × RBF`` is sklearn's ``ConstantKernel() *
RBF()``). The search methods put one ``Constant`` on every summand they
build, because a sum of bare unit-variance kernels (as the thesis printed,
``RBF() + DotProduct() + WhiteKernel()``) cannot weight its terms.

The base kernels (names, sklearn classes, hyperparameters, bounds and
formulas) are the entries of :data:`wheelgp.kernels.registry.REGISTRY`.

Each base kernel acts on all inputs (isotropic; ``RBF(ard)`` for one length
scale per input) or on one input column (``RBF(d2)``, an
:class:`~wheelgp.kernels.on_dimension.OnDimension` wrapper in sklearn).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator

import numpy as np
from sklearn.gaussian_process import kernels as sk

from wheelgp.kernels.on_dimension import OnDimension
from wheelgp.kernels.registry import (
    BASE_KERNELS,
    DEFAULT_BOUNDS,
    REGISTRY,
    base_kernel_name,
    spec_of,
)

__all__ = [
    "BASE_KERNELS",
    "DEFAULT_BOUNDS",
    "JSON_FORMAT",
    "Base",
    "KernelExpr",
    "Product",
    "Sum",
    "base_kernel_name",
    "parse_kernel",
]

JSON_FORMAT = "wheelgp.kernel/1"


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return [float(v) for v in value.ravel()]
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.floating, float, int, np.integer)):
        return float(value)
    return value


class KernelExpr:
    """A kernel expression (abstract). Build with :class:`Base`, ``+`` and ``*``.

    Equality and hashing are *structural*: two expressions are equal when
    their canonical forms describe the same kernel family (``A + B == B + A``);
    fitted hyperparameter values are not compared. Use :meth:`params_equal`
    to compare values too.
    """

    # -- construction ---------------------------------------------------------
    def __add__(self, other: KernelExpr) -> KernelExpr:
        return Sum([self, other])

    def __mul__(self, other: KernelExpr) -> KernelExpr:
        return Product([self, other])

    # -- interface ------------------------------------------------------------
    def to_sklearn(self, n_features: int | None = None) -> sk.Kernel:  # pragma: no cover
        """The sklearn kernel, with the fitted hyperparameters where known.

        ``n_features`` is needed only for ``(ard)`` kernels that are not fitted yet.
        """
        raise NotImplementedError

    def _tree(self) -> dict:  # pragma: no cover
        raise NotImplementedError

    def _key(self) -> tuple:  # pragma: no cover
        raise NotImplementedError

    def bases(self) -> Iterator[Base]:  # pragma: no cover
        """The base kernels, left to right (sklearn's theta order)."""
        raise NotImplementedError

    def canonical(self) -> KernelExpr:  # pragma: no cover
        """Canonical form: nested sums/products flattened, operands sorted,
        repeated ``Constant`` factors (and repeated ``Constant``/``White``
        summands) merged. Hyperparameter values are kept."""
        raise NotImplementedError

    # -- shared behaviour -----------------------------------------------------
    @property
    def key(self) -> str:
        """Structural canonical key (the string of :meth:`canonical`)."""
        return str(self.canonical())

    def __eq__(self, other) -> bool:
        return isinstance(other, KernelExpr) and self.canonical()._key() == other.canonical()._key()

    def __hash__(self) -> int:
        return hash(self.canonical()._key())

    def __lt__(self, other: KernelExpr) -> bool:
        return str(self) < str(other)

    def __repr__(self) -> str:
        return f"parse_kernel({str(self)!r})"

    @property
    def n_hyperparameters(self) -> int:
        """Number of free (non-fixed) hyperparameters: sklearn's ``kernel.n_dims``,
        the k of BIC/AIC. ``(ard)`` kernels count one per input once fitted."""
        return sum(b._n_free() for b in self.bases())

    def count_hyperparameters(self, n_features: int) -> int:
        """Free hyperparameters for ``n_features`` inputs (resolves unfitted ``(ard)``)."""
        return int(self.to_sklearn(n_features).n_dims)

    @property
    def is_fitted(self) -> bool:
        """True when every base kernel carries hyperparameter values."""
        return all(b.params is not None for b in self.bases())

    def summands(self) -> list[KernelExpr]:
        """Top-level terms of the sum (one element when the root is not a Sum)."""
        return [self]

    def factors(self) -> list[KernelExpr]:
        """Top-level factors of the product (one element when the root is not a Product)."""
        return [self]

    def unfitted(self) -> KernelExpr:
        """The same structure with default hyperparameters."""
        return _map_bases(self, lambda b: Base(b.name, b.dim, None, b.bounds, b.ard))

    def params_equal(self, other: KernelExpr, rtol: float = 1e-12) -> bool:
        """Structure in the same order and hyperparameters equal to ``rtol``."""
        mine, theirs = list(self.bases()), list(other.bases())
        if str(self) != str(other) or len(mine) != len(theirs):
            return False
        for a, b in zip(mine, theirs, strict=True):
            pa, pb = a.resolved_params(), b.resolved_params()
            for name in pa:
                if not np.allclose(pa[name], pb[name], rtol=rtol, atol=0):
                    return False
        return True

    def to_json(self) -> dict:
        """JSON-ready dict: structure, hyperparameter values and bounds, and the string."""
        return {"format": JSON_FORMAT, "expression": str(self), "tree": self._tree()}

    @classmethod
    def from_json(cls, data: dict) -> KernelExpr:
        """Inverse of :meth:`to_json` (also accepts the bare ``tree`` dict)."""
        if "tree" in data:
            if data.get("format", JSON_FORMAT) != JSON_FORMAT:
                raise ValueError(f"kernel JSON format {data.get('format')!r} is not {JSON_FORMAT}")
            data = data["tree"]
        return _from_tree(data)

    @classmethod
    def from_sklearn(cls, kernel: sk.Kernel) -> KernelExpr:
        """Expression of an sklearn kernel built from the base set (values and bounds kept)."""
        return _from_sklearn(kernel)


class Base(KernelExpr):
    """One base kernel.

    Parameters
    ----------
    name : str
        One of :data:`BASE_KERNELS` (aliases such as ``Linear`` accepted).
    dim : int or None
        Input column it acts on; None for all inputs.
    params : dict or None
        Hyperparameter values by sklearn name (``length_scale`` ...); None for
        the defaults of an unfitted candidate. Missing names take defaults.
    bounds : dict or None
        Bounds by hyperparameter name, ``(low, high)`` or ``"fixed"``;
        missing names take :data:`DEFAULT_BOUNDS`.
    ard : bool
        One length scale per input (only for RBF/Matern on all inputs).
    """

    def __init__(self, name, dim=None, params=None, bounds=None, ard=False):
        self.name = base_kernel_name(name)
        self.dim = None if dim is None else int(dim)
        self.params = None if params is None else dict(params)
        self.bounds = {k: (v if v == "fixed" else tuple(v)) for k, v in (bounds or {}).items()}
        # a vector of length scales on all inputs is ARD (as from_sklearn reads it)
        vector = self.params is not None and np.ndim(self.params.get("length_scale", 0.0)) > 0
        self.ard = bool(ard) or (vector and self.dim is None)
        if self.ard and (self.dim is not None or not REGISTRY[self.name].ard_capable):
            raise ValueError(f"{self.name}: (ard) needs RBF/Matern on all inputs")
        names = REGISTRY[self.name].parameter_names
        for k in list(self.params or {}) + list(self.bounds):
            if k not in names:
                raise ValueError(f"{self.name} has no hyperparameter {k!r} (has {names})")

    def resolved_params(self) -> dict:
        defaults = REGISTRY[self.name].defaults
        defaults.update(self.params or {})
        return defaults

    def resolved_bounds(self) -> dict:
        return {
            n: self.bounds.get(n, DEFAULT_BOUNDS[n]) for n in REGISTRY[self.name].parameter_names
        }

    def _n_free(self) -> int:
        n = 0
        params = self.resolved_params()
        for name, b in self.resolved_bounds().items():
            if b == "fixed":
                continue
            n += int(np.size(params[name])) if name == "length_scale" else 1
        if self.ard and self.params is None:
            raise ValueError(f"{self}: count of an unfitted (ard) kernel needs n_features")
        return n

    def to_sklearn(self, n_features=None):
        spec = REGISTRY[self.name]
        params = self.resolved_params()
        if self.ard and np.ndim(params["length_scale"]) == 0:
            if n_features is None:
                raise ValueError(f"{self}: an unfitted (ard) kernel needs n_features")
            params["length_scale"] = np.full(n_features, float(params["length_scale"]))
        kwargs = {}
        for name in spec.parameter_names:
            value = params[name]
            kwargs[name] = np.asarray(value, dtype=float) if np.ndim(value) else float(value)
            kwargs[name + "_bounds"] = self.resolved_bounds()[name]
        kernel = spec.make(**kwargs)
        return kernel if self.dim is None else OnDimension(kernel, self.dim)

    def _label(self) -> str:
        if self.dim is not None:
            return f"{self.name}(d{self.dim})"
        return f"{self.name}(ard)" if self.ard else self.name

    def __str__(self) -> str:
        return self._label()

    def _key(self):
        return ("base", self._label())

    def _tree(self):
        tree = {"type": "base", "name": self.name, "dim": self.dim}
        if self.ard:
            tree["ard"] = True
        if self.params is not None:
            tree["params"] = {k: _jsonable(v) for k, v in self.params.items()}
        if self.bounds:
            tree["bounds"] = {k: _jsonable(v) for k, v in self.bounds.items()}
        return tree

    def bases(self):
        yield self

    def canonical(self):
        return self


class _Composite(KernelExpr):
    _symbol = "?"
    _type = "?"

    def __init__(self, children):
        children = list(children)
        if len(children) < 2:
            raise ValueError(f"a {type(self).__name__} needs at least two operands")
        flat = []
        for child in children:
            if not isinstance(child, KernelExpr):
                raise TypeError(f"{child!r} is not a KernelExpr")
            # associativity: (a + b) + c is stored as one Sum a + b + c
            flat.extend(child.children if type(child) is type(self) else [child])
        self.children = tuple(flat)

    def bases(self):
        for child in self.children:
            yield from child.bases()

    def _key(self):
        return (self._type, tuple(c._key() for c in self.children))

    def _tree(self):
        return {"type": self._type, "children": [c._tree() for c in self.children]}

    def to_sklearn(self, n_features=None):
        kernels = [c.to_sklearn(n_features) for c in self.children]
        out = kernels[0]
        for k in kernels[1:]:
            out = self._combine(out, k)
        return out


class Sum(_Composite):
    """Sum of kernels: :math:`k = \\sum_i k_i`."""

    _symbol = " + "
    _type = "sum"

    @staticmethod
    def _combine(a, b):
        return sk.Sum(a, b)

    def __str__(self):
        return " + ".join(str(c) for c in self.children)

    def summands(self):
        return list(self.children)

    def canonical(self):
        terms = [c.canonical() for c in self.children]
        flat = []
        for t in terms:
            flat.extend(t.children if isinstance(t, Sum) else [t])
        merged = []
        for name in ("Constant", "White"):
            # Constant + Constant is one Constant (and White + White one White):
            # identical families with one identifiable variance.
            same = [t for t in flat if isinstance(t, Base) and t.name == name and t.dim is None]
            if len(same) > 1:
                flat = [t for t in flat if not any(t is s for s in same)]
                merged.append(_merge_variances(same, name, sum))
        flat.extend(merged)
        # noise last, so the canonical string reads like the thesis's kernels
        flat.sort(key=lambda t: (isinstance(t, Base) and t.name == "White", str(t)))
        return flat[0] if len(flat) == 1 else Sum(flat)


class Product(_Composite):
    """Elementwise product of kernels: :math:`k = \\prod_i k_i`."""

    _symbol = " × "
    _type = "product"

    @staticmethod
    def _combine(a, b):
        return sk.Product(a, b)

    def __str__(self):
        return " × ".join(f"({c})" if isinstance(c, Sum) else str(c) for c in self.children)

    def factors(self):
        return list(self.children)

    def canonical(self):
        factors = [c.canonical() for c in self.children]
        flat = []
        for f in factors:
            flat.extend(f.children if isinstance(f, Product) else [f])
        constants = [f for f in flat if isinstance(f, Base) and f.name == "Constant"]
        if len(constants) > 1:
            # C1 × C2 × k has one identifiable amplitude
            flat = [f for f in flat if not (isinstance(f, Base) and f.name == "Constant")]
            flat.append(_merge_variances(constants, "Constant", math.prod))
        flat.sort(key=lambda t: (not (isinstance(t, Base) and t.name == "Constant"), str(t)))
        return flat[0] if len(flat) == 1 else Product(flat)


_VARIANCE_PARAM = {"Constant": "constant_value", "White": "noise_level"}


def _merge_variances(kernels, name, combine):
    pname = _VARIANCE_PARAM[name]
    if all(k.params is None for k in kernels):
        params = None
    else:
        params = {pname: float(combine(k.resolved_params()[pname] for k in kernels))}
    return Base(name, None, params, kernels[0].bounds)


def _map_bases(expr, fn):
    if isinstance(expr, Base):
        return fn(expr)
    return type(expr)([_map_bases(c, fn) for c in expr.children])


def _from_tree(tree: dict) -> KernelExpr:
    kind = tree.get("type")
    if kind == "base":
        return Base(
            tree["name"], tree.get("dim"), tree.get("params"), tree.get("bounds"), tree.get("ard")
        )
    if kind == "sum":
        return Sum([_from_tree(c) for c in tree["children"]])
    if kind == "product":
        return Product([_from_tree(c) for c in tree["children"]])
    raise ValueError(f"kernel JSON node type {kind!r} is not base/sum/product")


def _from_sklearn(kernel, dim=None) -> KernelExpr:
    if isinstance(kernel, sk.Sum):
        return Sum([_from_sklearn(kernel.k1, dim), _from_sklearn(kernel.k2, dim)])
    if isinstance(kernel, sk.Product):
        return Product([_from_sklearn(kernel.k1, dim), _from_sklearn(kernel.k2, dim)])
    if isinstance(kernel, OnDimension):
        if dim is not None:
            raise ValueError("nested OnDimension kernels are not in the base set")
        return _from_sklearn(kernel.kernel, kernel.dim)
    spec = spec_of(kernel)
    if spec is None:
        if isinstance(kernel, sk.Matern):
            raise ValueError(f"Matern(nu={kernel.nu}) is not in the base set (nu=0.5, 1.5, 2.5)")
        raise ValueError(f"{kernel!r} is not built from the base set {BASE_KERNELS}")
    name, names = spec.name, spec.parameter_names
    params, bounds = {}, {}
    for pname in names:
        value = getattr(kernel, pname)
        params[pname] = np.asarray(value, float).tolist() if np.ndim(value) else float(value)
        b = getattr(kernel, pname + "_bounds")
        b = b if isinstance(b, str) else tuple(float(v) for v in np.ravel(b)[:2])
        if b != DEFAULT_BOUNDS[pname]:
            bounds[pname] = b
    ard = "length_scale" in params and np.ndim(params["length_scale"]) > 0
    return Base(name, dim, params, bounds, ard)


_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-z_][A-Za-z0-9_]*)(?P<arg>\([^()]*\))?|(?P<op>[+*×()]))")


def parse_kernel(text: str) -> KernelExpr:
    """Parse a readable kernel string.

    Grammar: ``sum := product ('+' product)*``, ``product := atom (('*'|'×') atom)*``,
    ``atom := NAME ['(' ('d' INT | 'ard' | '') ')'] | '(' sum ')'``. Names are
    :data:`BASE_KERNELS` or aliases (``Linear``, ``SE``, ``WhiteKernel``, ``C``).

    >>> str(parse_kernel("RBF(d2) * Periodic(d0) + White"))
    'RBF(d2) × Periodic(d0) + White'
    """
    tokens, pos = [], 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise ValueError(f"kernel {text!r}: cannot read from position {pos}: {text[pos:]!r}")
        tokens.append(m)
        pos = m.end()
        while pos < len(text) and text[pos].isspace():
            pos += 1
    i = 0

    def peek():
        return tokens[i] if i < len(tokens) else None

    def parse_sum():
        nonlocal i
        terms = [parse_product()]
        while peek() is not None and peek().group("op") == "+":
            i += 1
            terms.append(parse_product())
        return terms[0] if len(terms) == 1 else Sum(terms)

    def parse_product():
        nonlocal i
        factors = [parse_atom()]
        while peek() is not None and peek().group("op") in ("*", "×"):
            i += 1
            factors.append(parse_atom())
        return factors[0] if len(factors) == 1 else Product(factors)

    def parse_atom():
        nonlocal i
        tok = peek()
        if tok is None:
            raise ValueError(f"kernel {text!r}: ends where a kernel name was expected")
        i += 1
        if tok.group("op") == "(":
            inner = parse_sum()
            if peek() is None or peek().group("op") != ")":
                raise ValueError(f"kernel {text!r}: missing ')'")
            i += 1
            return inner
        if tok.group("name") is None:
            raise ValueError(f"kernel {text!r}: unexpected {tok.group('op')!r}")
        arg = (tok.group("arg") or "()")[1:-1].strip().lower()
        dim, ard = None, False
        if re.fullmatch(r"d\d+", arg):
            dim = int(arg[1:])
        elif arg == "ard":
            ard = True
        elif arg:
            raise ValueError(
                f"kernel {text!r}: {tok.group(0).strip()!r}: argument must be d<column> or ard"
            )
        return Base(tok.group("name"), dim, ard=ard)

    expr = parse_sum()
    if i != len(tokens):
        raise ValueError(f"kernel {text!r}: unexpected text from {tokens[i].group(0)!r}")
    return expr
