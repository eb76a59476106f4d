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
from wheelgp.search.settings import COMMON_SETTINGS
from wheelgp.search.terms import (
    SEARCH_BASES,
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
    "base_kernels": list(SEARCH_BASES),
    "start_restarts": 1,  # restarts for the first model (nothing to warm-start from)
    "max_subset": 1,
    "max_rounds": 20,
}


def _terms(expr):
    return [t for t in expr.summands() if not is_white(t)]


def run_backward(data, settings, runner, random_state, criterion):
    start = with_white([summand(b) for b in settings["base_kernels"]])
    (current,) = runner.fit([start], step=0, restarts=settings["start_restarts"])
    best_row, best_expr = current.row, current.expr
    for step in range(1, int(settings["max_rounds"]) + 1):
        terms = _terms(best_expr)
        if not terms:
            break
        candidates, removed = [], []
        for subset in subsets_up_to(terms, int(settings["max_subset"])):
            kept = [t for i, t in enumerate(terms) if i not in subset]
            candidates.append(with_white(kept, white_of(best_expr)))
            removed.append(" + ".join(str(terms[i].unfitted()) for i in subset))
        results = runner.fit(candidates, step=step, extra=[{"removed": r} for r in removed])
        best = best_by_criterion(results, criterion)
        if criterion_value(best.row, criterion) < criterion_value(best_row, criterion):
            best_row, best_expr = best.row, best.expr
            runner.log(f"[{runner.method}] round {step}: removed {best.row['removed']}")
        else:
            runner.log(f"[{runner.method}] round {step}: no removal improves {criterion.upper()}")
            break
    return _finish(best_row, best_expr, criterion)


def run_forward(data, settings, runner, random_state, criterion):
    (current,) = runner.fit([with_white([])], step=0)
    best_row, best_expr = current.row, current.expr
    for step in range(1, int(settings["max_rounds"]) + 1):
        have = {t.key for t in _terms(best_expr)}
        additions = [summand(b) for b in settings["base_kernels"] if summand(b).key not in have]
        if not additions:
            break
        noise = white_of(best_expr)
        candidates = [with_white([*_terms(best_expr), a], noise) for a in additions]
        results = runner.fit(candidates, step=step, extra=[{"added": str(a)} for a in additions])
        best = best_by_criterion(results, criterion)
        if criterion_value(best.row, criterion) < criterion_value(best_row, criterion):
            best_row, best_expr = best.row, best.expr
            runner.log(f"[{runner.method}] round {step}: added {best.row['added']}")
        else:
            runner.log(f"[{runner.method}] round {step}: no addition improves {criterion.upper()}")
            break
    return _finish(best_row, best_expr, criterion)


def _finish(best_row, best_expr, criterion):
    info = {"criterion": criterion}
    if best_row["status"] != "ok":
        return None, None, {**info, "fallback": "every candidate failed"}
    return best_row["candidate"], best_expr, info
