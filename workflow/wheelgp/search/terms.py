"""Kernel terms the search methods build: ``Constant × B`` summands and the White noise term."""

from __future__ import annotations

import itertools
import math

from wheelgp.kernels import BASE_KERNELS, Base, KernelExpr, Product, Sum

#: Base kernels the methods combine (White is the noise term every model keeps).
SEARCH_BASES = tuple(b for b in BASE_KERNELS if b != "White")


def summand(name: str, dim: int | None = None, n_features: int | None = None) -> KernelExpr:
    """A search term with its own amplitude: ``Constant × B`` (``Constant`` alone stays).

    ``Periodic`` on all of ``n_features`` ≥ 2 inputs becomes the product of one-input
    periodic factors, ``Constant × Periodic(d0) × … × Periodic(d{D-1})``: sklearn's
    ``ExpSineSquared`` on several inputs uses the Euclidean distance and is not
    positive semi-definite (see :func:`valid_base`).
    """
    if name == "Constant":
        return Base("Constant")
    if name == "White":
        return Base("White")
    if not valid_base(name, dim, n_features):
        return Product([Base("Constant"), *(Base(name, d) for d in range(int(n_features)))])
    return Base("Constant") * Base(name, dim)


def valid_base(name: str, dim: int | None, n_features: int | None) -> bool:
    """Whether base kernel ``name`` on ``dim`` (None: all inputs) is a valid covariance.

    Every base kernel is positive semi-definite on one input; on several inputs all
    are except ``Periodic``: ``exp(-2 sin²(π‖x − x'‖/p)/ℓ²)`` of the Euclidean distance
    has negative eigenvalues (−1.3 to −19 on 300 standardised points of 2 to 7
    inputs), so a search may use it only on one input or as a product of one-input
    factors.
    """
    return not (name == "Periodic" and dim is None and n_features is not None and n_features > 1)


def periodic_local_length_scale(base: Base) -> float:
    """A fitted Periodic's length scale near zero distance, ``p·ℓ / 2π``.

    ``exp(−2 sin²(πr/p) / ℓ²)`` is ``exp(−r² / 2λ²)`` with ``λ = p·ℓ / 2π`` to second
    order in r, and exactly so in the limit p → ∞ at fixed p·ℓ.
    """
    return float(base.params["periodicity"]) * float(base.params["length_scale"]) / (2 * math.pi)


def is_white(term: KernelExpr) -> bool:
    return isinstance(term, Base) and term.name == "White" and term.dim is None


def white_of(expr: KernelExpr | None) -> KernelExpr:
    """The (fitted) White summand of ``expr``, or a new one."""
    for t in expr.summands() if expr is not None else []:
        if is_white(t):
            return t
    return Base("White")


def with_white(terms: list[KernelExpr], white: KernelExpr | None = None) -> KernelExpr:
    """Sum of ``terms`` plus a White noise term; the null model ``White`` if no terms.

    ``white`` is the noise term to reuse (with its fitted level), default a new one.
    """
    terms = [t for t in terms if not is_white(t)]
    white = Base("White") if white is None else white
    return Sum([*terms, white]) if terms else white


def subsets_up_to(items: list, max_size: int):
    """Non-empty subsets of ``items`` of at most ``max_size`` elements, in a fixed order."""
    for size in range(1, max_size + 1):
        yield from itertools.combinations(range(len(items)), size)
