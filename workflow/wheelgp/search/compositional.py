r"""Compositional kernel search (Duvenaud et al. 2013, "CKS"), on multi-dimensional inputs.

Base kernels act on one input dimension each (``RBF(d2)``, ``Periodic(d0)``,
``DotProduct(d1)``: CKS's SE, PER, LIN; add ``RationalQuadratic`` for CKS's
RQ via ``base_kernels``). The search is greedy by BIC:

* depth 1: every ``Constant × B(d) + White``;
* each further depth expands the best kernel S found so far with the grammar
  ``S → S + B`` (a new summand ``Constant × B(d)``), ``S → S × B`` (applied
  to each summand, and to the whole sum when it has several), and
  ``B → B'`` (a base kernel replaced by another family on the same
  dimension); candidates already tried (same canonical form) are skipped;
* it stops at ``max_depth`` or when a depth brings no BIC improvement.

As in CKS, hyperparameters inherited from the parent are reused as the
first optimiser start and ``restarts`` further starts redraw only the new
ones; with ``fresh_start`` one more start begins from default values (and a
new periodic kernel gets a start at the periodogram's period), which lets a
candidate leave its parent's basin. Noise is a White summand outside the grammar (CKS's Gaussian
likelihood). Differences from CKS, for cost: ``S × B`` and ``S + B`` apply to
the root and its summands rather than to every subexpression, and ``B → B'``
keeps the dimension. GPy-ABCD (pip) is 1-D only; this works on any number
of inputs (``dims`` limits the dimensions if set).
"""

from __future__ import annotations

from wheelgp.kernels import Base, Product, Sum
from wheelgp.search.selection import best_by_criterion, criterion_value
from wheelgp.search.settings import COMMON_SETTINGS
from wheelgp.search.terms import is_white, summand, white_of, with_white

DEFAULTS = {
    **COMMON_SETTINGS,
    # candidates per depth grow with inputs × base kernels (about 20, 45, 90 for
    # 7 inputs): 250 rows keep a depth-3 search near half a minute on 2 cores
    "subsample": 250,
    "restarts": 0,  # random restarts of new hyperparameters, besides the fresh start
    # CKS's SE, PER, LIN; RQ (CKS) is left out by default as in ABCD (Lloyd et al.
    # 2014): it adds a quarter more candidates and is rarely told apart from SE
    "base_kernels": ["RBF", "Periodic", "DotProduct"],
    "max_depth": 3,
    "dims": None,
    "criterion": "bic",
    "fresh_start": True,  # one more start per candidate from default values
    # Base kernels also offered on all inputs with one length scale per input (ARD), an
    # extension of CKS for multi-dimensional inputs: a smooth trend in every input is a
    # product of D one-input SEs in CKS's grammar, out of reach at a small depth, while one
    # SE-ARD atom is a depth-1 candidate. Off by default (CKS as published); on the default
    # study ["RBF"] lowered TerRA-like validation RMSE from 6.0 to 4.6 but raised SCM-like
    # from 5.7 to 6.6 (BIC on 250 rows then picks an over-structured product).
    "ard_bases": [],
}


def _terms(expr):
    return [t for t in expr.summands() if not is_white(t)]


def _replace_base(expr, index, new):
    counter = [-1]

    def walk(node):
        if isinstance(node, Base):
            counter[0] += 1
            return new if counter[0] == index else node
        return type(node)([walk(c) for c in node.children])

    return walk(expr)


def atoms(bases, dims, ard_bases=()):
    """The grammar's base kernels: each of ``bases`` on each input, plus ``ard_bases`` (ARD)."""
    return [Base(b, d) for b in bases for d in dims] + [Base(b, None, ard=True) for b in ard_bases]


def new_summands(bases, dims, ard_bases=()):
    """Terms ``S → S + B`` may add, each with its own amplitude."""
    return [summand(b, d) for b in bases for d in dims] + [
        Base("Constant") * Base(b, None, ard=True) for b in ard_bases
    ]


def expansions(expr, bases, dims, ard_bases=()):
    """All grammar expansions of ``expr`` (fitted values kept, new bases unfitted)."""
    terms, white = _terms(expr), white_of(expr)
    grammar = atoms(bases, dims, ard_bases)
    out = [with_white([*terms, t], white) for t in new_summands(bases, dims, ard_bases)]
    for i, term in enumerate(terms):
        for atom in grammar:
            out.append(with_white([*terms[:i], term * atom, *terms[i + 1 :]], white))
    if len(terms) > 1:
        for atom in grammar:
            out.append(with_white([Product([Sum(terms), atom])], white))
    sum_of_terms = Sum(terms) if len(terms) > 1 else terms[0] if terms else None
    if sum_of_terms is not None:
        for i, base in enumerate(sum_of_terms.bases()):
            if base.name == "Constant" or base.dim is None:
                continue
            for b in bases:
                if b != base.name:
                    replaced = _replace_base(sum_of_terms, i, Base(b, base.dim))
                    out.append(with_white(replaced.summands(), white))
    return out


def run(data, settings, runner, random_state):
    criterion = settings["criterion"]
    if criterion not in ("bic", "aic"):
        raise ValueError(
            f"search method 'compositional': setting 'criterion' must be 'bic' or 'aic', "
            f"got {criterion!r}"
        )
    dims = list(range(data.n_features)) if settings["dims"] is None else list(settings["dims"])
    bad = [d for d in dims if not 0 <= int(d) < data.n_features]
    if bad:
        raise ValueError(
            f"search method 'compositional': setting 'dims' has {bad}, "
            f"but the inputs have {data.n_features} columns"
        )
    bases = settings["base_kernels"]
    ard_bases = list(settings["ard_bases"])
    seen = set()

    def fresh(exprs):
        out = []
        for e in exprs:
            key = e.key
            if key not in seen:
                seen.add(key)
                out.append(e)
        return out

    first = [with_white([t]) for t in new_summands(bases, dims, ard_bases)]
    level = runner.fit(fresh(first), step=1)
    best = best_by_criterion(level, criterion)
    info = {"criterion": criterion, "depth_reached": 1}
    if best.row["status"] != "ok":
        return None, None, {**info, "fallback": "every depth-1 candidate failed"}
    runner.log(f"[compositional] depth 1 best: {best.row['expression']}")
    for depth in range(2, int(settings["max_depth"]) + 1):
        candidates = fresh(expansions(best.expr, bases, dims, ard_bases))
        if not candidates:
            break
        level = runner.fit(candidates, step=depth)
        top = best_by_criterion(level, criterion)
        info["depth_reached"] = depth
        if criterion_value(top.row, criterion) < criterion_value(best.row, criterion):
            best = top
            runner.log(f"[compositional] depth {depth} best: {best.row['expression']}")
        else:
            runner.log(f"[compositional] depth {depth}: no expansion improves {criterion}")
            break
    return best.row["candidate"], best.expr, info
