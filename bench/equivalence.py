"""When two kernel structures are the same family: the key that structure recovery compares.

:meth:`KernelExpr.canonical` sorts operands and merges repeated amplitudes; it
keeps every base kernel as written. Some different expressions are nevertheless
the same set of covariance functions, and a recovery check that called them
different would count a correct answer as a miss. :func:`family_key` maps an
expression to a key that is equal exactly for these cases (rules in
``docs/compositional.md``):

1. *Products of squared exponentials are one squared exponential on the union of
   their inputs.* ``SE(d0) × SE(d0)`` is an SE on d0 (the inverse squared length
   scales add); ``SE(d0) × SE(d1)`` is an SE-ARD on {d0, d1}; ``SE(ard)`` on D
   inputs is ``SE(d0) × … × SE(d{D−1})`` (an identity, not an approximation).
   An isotropic SE on several inputs (one shared length scale) is a smaller
   family and stays distinct.
2. *An input whose ARD length scale is too long to shape the kernel is
   irrelevant.* The search standardises its inputs, so the data lie within
   about ±1.75 of 0 on every input (a uniform input spans ±√3). A length scale
   of at least 25 (:data:`IRRELEVANT_LENGTH_SCALE`) moves an SE factor by less
   than 1 % over that span (3.5² / (2·25²) < 0.01; a Matern-5/2 factor by less
   than 1.7 %), below the noise of every benchmark draw; so does one at 99 % of
   its upper bound. Such an input is dropped from the kernel: an SE-ARD with two
   such inputs is an SE on the others (rule 1 then applies), a Matern-ARD one is
   a Matern-ARD on the others, and an ARD kernel with no relevant input is the
   constant 1. (An optimiser on a flat likelihood stops anywhere past that
   length, not necessarily at the bound.)
3. *A rational quadratic whose alpha is at its upper bound is a squared
   exponential* (the limit α → ∞).
4. *Amplitudes:* ``Constant × Constant`` is one Constant, a sum of Constants one
   Constant, a sum of Whites one White (as in the canonical form).
5. *On one input* dimension labels carry nothing: ``Periodic(d0)`` is ``Periodic``
   and an ARD kernel is the one-input kernel.

6. *A product distributes over a sum whose terms keep their own amplitudes.*
   ``(C·a + C·b) × c`` is ``C·a×c + C·b×c``, and so is ``C × (a + C·b) × c``
   (the outer amplitude scales ``a``): every term of the expansion still has an
   amplitude of its own, so both sides are the same set of covariances. Where
   two terms would share one amplitude (``C × (a + b)``) the product stays as
   it is: that is a smaller family.

7. *A Periodic whose period is at its upper bound is a squared exponential* with
   the length scale ``p·ℓ / 2π`` (the limit p → ∞ at fixed p·ℓ, where
   ``sin(πr/p) → πr/p``). At the bound (100) and over standardised data
   (|r| below about 3.5) the exponents differ by less than 0.5 %
   (``1 − sin²u / u²`` with ``u = 3.5π / 100``). That SE follows rules 1 and 2:
   past :data:`IRRELEVANT_LENGTH_SCALE` its input is irrelevant.

Nothing else is identified: ``Matern52(d0) × Matern52(d1)`` is not a
``Matern52(ard)``, ``Linear × Linear`` is not ``Linear``, ``C × (a + b)`` (one
amplitude) is not ``C·a + C·b`` (two).
"""

from __future__ import annotations

import numpy as np

from wheelgp.kernels import Base, KernelExpr, Product, Sum
from wheelgp.search.terms import periodic_local_length_scale

#: A length scale (or RQ alpha) at or above this share of its upper bound is "at the bound".
AT_BOUND = 0.99
#: An ARD length scale at or above this, on standardised inputs, leaves its input irrelevant.
IRRELEVANT_LENGTH_SCALE = 25.0

_ONE = ("one",)  # the constant-1 factor (an ARD kernel without a relevant input)


def _at_bound(base: Base, name: str, value) -> np.ndarray:
    bound = base.resolved_bounds()[name]
    value = np.atleast_1d(np.asarray(value, dtype=float))
    if bound == "fixed":
        return np.zeros(value.shape, dtype=bool)
    return value >= AT_BOUND * float(bound[1])


def _relevant_inputs(base: Base, n_features):
    """Inputs an ARD kernel depends on (None when unknown: unfitted, inputs unknown)."""
    if base.params is None or "length_scale" not in base.params:
        return None if n_features is None else frozenset(range(n_features))
    ls = np.atleast_1d(np.asarray(base.params["length_scale"], dtype=float))
    if ls.size == 1 and n_features is not None and n_features > 1:
        ls = np.full(n_features, float(ls[0]))
    irrelevant = _at_bound(base, "length_scale", ls) | (ls >= IRRELEVANT_LENGTH_SCALE)
    return frozenset(int(d) for d in np.flatnonzero(~irrelevant))


def _base_factors(base: Base, n_features) -> list:
    """The factor tokens of one base kernel (an SE token is ("SE", inputs))."""
    one_input = n_features == 1
    name = base.name
    if name in ("Constant", "White"):
        return [(name,)]
    if name == "RationalQuadratic" and base.params is not None and "alpha" in base.params:
        if bool(_at_bound(base, "alpha", base.params["alpha"]).all()):
            name = "RBF"  # rule 3: RQ with alpha -> infinity
    if name == "Periodic" and base.params is not None and "periodicity" in base.params:
        if bool(_at_bound(base, "periodicity", base.params["periodicity"]).all()):
            # rule 7: a period at its bound is an SE with length scale p·ℓ / 2π
            if periodic_local_length_scale(base) >= IRRELEVANT_LENGTH_SCALE:
                return [_ONE]
            name = "RBF"
    if base.ard:
        inputs = _relevant_inputs(base, n_features)
        if inputs is None:
            return [(name, "ard")]
        if not inputs:
            return [_ONE]
        if name == "RBF":
            return [("RBF", inputs)]
        if one_input or len(inputs) == 1:
            return [(name, "d", min(inputs) if not one_input else 0)]
        return [(name, "ard", tuple(sorted(inputs)))]
    if base.dim is None and not one_input:
        return [(name, "all")]  # isotropic on every input: its own family
    dim = 0 if (one_input or base.dim is None) else base.dim
    if name == "RBF":
        return [("RBF", frozenset([dim]))]
    return [(name, "d", dim)]


def _product_key(tokens: list):
    se = [t for t in tokens if t[0] == "RBF" and isinstance(t[1], frozenset)]
    rest = [t for t in tokens if t not in se and t != _ONE]
    constants = [t for t in rest if t == ("Constant",)]
    rest = [t for t in rest if t != ("Constant",)]
    if se:  # rule 1: one SE on the union of the inputs
        rest.append(("RBF", tuple(sorted(frozenset().union(*(t[1] for t in se))))))
    if constants:
        rest.append(("Constant",))
    if not rest:
        return ("Constant",) if constants else _ONE
    return rest[0] if len(rest) == 1 else ("product", tuple(sorted(rest, key=repr)))


def _key(expr: KernelExpr, n_features):
    if isinstance(expr, Base):
        return _product_key(_base_factors(expr, n_features))
    if isinstance(expr, Product):
        tokens = []
        for child in expr.children:
            if isinstance(child, Base):
                tokens += _base_factors(child, n_features)
            else:
                key = _key(child, n_features)
                tokens += list(key[1]) if key[0] == "product" else [key]
        return _product_key(tokens)
    if isinstance(expr, Sum):
        terms = []
        for child in expr.children:
            key = _key(child, n_features)
            terms += list(key[1]) if key[0] == "sum" else [key]
        merged = []
        for name in ("Constant", "White"):
            if (name,) in terms:
                terms = [t for t in terms if t != (name,)]
                merged.append((name,))
        terms += merged
        return terms[0] if len(terms) == 1 else ("sum", tuple(sorted(terms, key=repr)))
    raise TypeError(f"{expr!r} is not a kernel expression")  # pragma: no cover


def _is_constant(expr: KernelExpr) -> bool:
    return isinstance(expr, Base) and expr.name == "Constant"


def _own_amplitude(term: KernelExpr) -> bool:
    """``term`` is a Constant or a product with a Constant factor."""
    return _is_constant(term) or (
        isinstance(term, Product) and any(_is_constant(c) for c in term.children)
    )


def _distribute(expr: KernelExpr) -> KernelExpr:
    """Rule 6: products over sums expanded wherever every term keeps its own amplitude."""
    if isinstance(expr, Base):
        return expr
    children = [_distribute(c) for c in expr.children]
    if isinstance(expr, Sum):
        return Sum(children)
    sums = [c for c in children if isinstance(c, Sum)]
    for inner in sums:
        others = [c for c in children if c is not inner]
        # the outer amplitude can serve one term that has none of its own
        spare = 1 if any(_is_constant(c) for c in others) else 0
        if sum(not _own_amplitude(t) for t in inner.children) <= spare:
            return _distribute(Sum([Product([*others, t]) for t in inner.children]))
    return Product(children)


def family_key(expr: KernelExpr, n_features: int | None = None):
    """A hashable key, equal for two expressions exactly when the rules above make them
    the same kernel family (values matter only through rules 2, 3 and 7)."""
    return _key(_distribute(expr), n_features)


def same_family(a: KernelExpr, b: KernelExpr, n_features: int | None = None) -> bool:
    """``family_key(a) == family_key(b)``."""
    return family_key(a, n_features) == family_key(b, n_features)


__all__ = ["AT_BOUND", "family_key", "same_family"]
