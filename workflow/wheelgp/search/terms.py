"""Kernel terms the search methods build: ``Constant × B`` summands and the White noise term."""

from __future__ import annotations

import itertools

from wheelgp.kernels import BASE_KERNELS, Base, KernelExpr, Sum

#: Base kernels the methods combine (White is the noise term every model keeps).
SEARCH_BASES = tuple(b for b in BASE_KERNELS if b != "White")


def summand(name: str, dim: int | None = None) -> KernelExpr:
    """A search term with its own amplitude: ``Constant × B`` (``Constant`` alone stays)."""
    if name == "Constant":
        return Base("Constant")
    if name == "White":
        return Base("White")
    return Base("Constant") * Base(name, dim)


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
