r"""Greedy search over sums of base kernels with an information criterion (thesis §3.5.3, Alg. 3).

*Backward* (Alg. 3, ``greedy_bic``): start from the sum of all base kernels
(each ``Constant × B`` on all inputs) plus White; in each round fit every
model with one summand removed and keep the removal that lowers the
criterion most; stop when no removal lowers it.

The thesis's future work, as further methods:

* ``greedy_aic``: the same with AIC :math:`-2\ln L + 2k` instead of BIC;
* ``forward_bic``: from the null model (White alone) add, per round, the
  summand that lowers BIC most; stop when none does;
* ``subset_bic``: backward, but a round also tries removing any subset of up
  to ``max_subset`` summands at once (escapes a local minimum where two
  redundant terms, e.g. Matern52 and RBF, each look necessary alone).

BIC :math:`= -2\ln L + k\ln n` with L the maximised marginal likelihood and
k the free hyperparameters; Eq. 3.3 of the thesis prints :math:`+2\ln L`,
a sign slip (minimising it would prefer worse fits). White stays in every
model (it is the observation noise; the thesis's kernels all keep it).
Surviving summands start from the hyperparameters fitted in the previous
round (a warm start: fewer iterations, and the same optimum basin).
"""

from __future__ import annotations

from wheelgp.search.selection import best_by_criterion, criterion_value
from wheelgp.search.settings import COMMON_SETTINGS, THESIS_METHOD_BASES
from wheelgp.search.terms import (
    is_white,
    subsets_up_to,
    summand,
    white_of,
    with_white,
)

DEFAULTS = {
    **COMMON_SETTINGS,
    # 400 rows: a round refits every model with one summand fewer (up to 8
    # fits of up to 18 hyperparameters), so n costs here more than elsewhere
    "subsample": 400,
    "restarts": 0,
    "base_kernels": list(THESIS_METHOD_BASES),
    "start_restarts": 1,  # restarts for the first model (nothing to warm-start from)
    "max_subset": 1,
    "max_rounds": 20,
}


def _terms(expr):
    return [t for t in expr.summands() if not is_white(t)]


def run_backward(data, settings, runner, random_state, criterion):
    start = with_white([summand(b, None, data.n_features) for b in settings["base_kernels"]])
    (current,) = runner.fit([start], step=0, restarts=settings["start_restarts"])

    def removals(expr):
        terms, noise = _terms(expr), white_of(expr)
        moves = []
        for subset in subsets_up_to(terms, int(settings["max_subset"])):
            kept = [t for i, t in enumerate(terms) if i not in subset]
            label = " + ".join(str(terms[i].unfitted()) for i in subset)
            moves.append((with_white(kept, noise), label))
        return moves

    return _rounds(runner, settings, criterion, current, removals, "removed", "removal")


def run_forward(data, settings, runner, random_state, criterion):
    (current,) = runner.fit([with_white([])], step=0)

    def additions(expr):
        terms, noise = _terms(expr), white_of(expr)
        have = {t.key for t in terms}
        new = [summand(b, None, data.n_features) for b in settings["base_kernels"]]
        new = [a for a in new if a.key not in have]
        return [(with_white([*terms, a], noise), str(a)) for a in new]

    return _rounds(runner, settings, criterion, current, additions, "added", "addition")


def _rounds(runner, settings, criterion, current, moves, column, noun):
    """Greedy rounds from ``current``: fit every ``moves(best)`` candidate, keep the one
    that lowers ``criterion`` most, stop when none does (or no move is left).

    ``moves(expr)`` lists ``(candidate, label)``; the label goes to the trace
    column ``column`` (``removed``/``added``).
    """
    best_row, best_expr = current.row, current.expr
    for step in range(1, int(settings["max_rounds"]) + 1):
        options = moves(best_expr)
        if not options:
            break
        extra = [{column: label} for _, label in options]
        results = runner.fit([c for c, _ in options], step=step, extra=extra)
        best = best_by_criterion(results, criterion)
        if criterion_value(best.row, criterion) < criterion_value(best_row, criterion):
            best_row, best_expr = best.row, best.expr
            runner.log(f"[{runner.method}] round {step}: {column} {best.row[column]}")
        else:
            runner.log(f"[{runner.method}] round {step}: no {noun} improves {criterion.upper()}")
            break
    return _finish(best_row, best_expr, criterion)


def _finish(best_row, best_expr, criterion):
    info = {"criterion": criterion}
    if best_row["status"] != "ok":
        return None, None, {**info, "fallback": "every candidate failed"}
    return best_row["candidate"], best_expr, info
