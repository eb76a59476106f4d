r"""Compositional kernel search (after Duvenaud et al. 2013, "CKS"), as a beam search.

The grammar (CKS's) acts on every subexpression S of a kernel:

* ``S → S + B``: a new term ``Constant × B`` beside S (at the root: a new summand;
  inside a product: ``F × S → F × (S + C·B)``);
* ``S → S × B``: S multiplied by B;
* ``B → B'``: a base kernel replaced by another family on the same input (an ARD
  kernel by another ARD family), or an ARD kernel by the same family on one input
  and back.

B ranges over the *atoms*: each of ``base_kernels`` (default SE, Periodic, Linear,
RQ — CKS's four) on each input, plus ``ard_bases`` (default SE-ARD and
Matern-5/2-ARD) on all inputs with one length scale per input, and
``all_input_bases`` (default Linear: a linear function of every input, Bayesian
ridge regression on standardised inputs) on all inputs with shared
hyperparameters. An ARD atom is a depth-1 candidate, where CKS would need a
product of D one-input SEs, and the all-input Linear one where CKS would need a
sum of D terms, each charged by BIC; on one input these atoms repeat the
one-input atoms and are left out. Noise is a ``White``
summand outside the grammar (CKS's Gaussian likelihood). Every kernel the
grammar emits is a valid covariance: Periodic acts on one input only.

The search (:class:`CompositionalSearch`), depth by depth:

1. *expand* (:meth:`~CompositionalSearch.expand`): depth 1 is every
   ``Constant × B + White``; each further depth is every grammar expansion of each
   of the ``beam`` kernels of the previous depth, better ones first, skipping
   structures already tried (same canonical form), invalid or redundant ones, and
   cut to what is left of the ``max_candidates`` budget (so a budget cuts the least
   promising expansions).
2. *screen* (:meth:`~CompositionalSearch.screen`): every expansion is fitted once by
   ML-II (:mod:`wheelgp.search.starts`), from its parent's fitted values with
   data-driven values for the new hyperparameters (length scales from the input
   spreads, periods from a periodogram, amplitudes from the residual variance) and,
   with ``data_fresh_start``, from data-driven values for all of them (a way out of
   the parent's basin); depth-1 kernels from data-driven values, sklearn's defaults
   and ``restarts`` random draws. A new Periodic also starts, in the depth-1 and
   the fresh starts, from twice its periodogram period
   (:func:`~wheelgp.search.starts.subharmonic_theta`: the periodogram can peak at
   the second harmonic).
3. *fit* (:meth:`~CompositionalSearch.fit`): the screen, then the *polish* of the
   ``beam`` best by BIC (CKS's criterion), again from their optimum and
   ``restarts`` random draws of their new hyperparameters.
4. *veto* (:meth:`~CompositionalSearch.veto`): from depth 2 on, ``val_guard``
   vetoes a candidate the validation rows reject against the incumbent or against
   the best validation fit so far (a significantly lower per-row log predictive
   density, or a loss on the validation rows larger than its BIC gain;
   :func:`worse_on_validation`): it is neither chosen nor kept in the beam. At
   depth 1 the veto only chooses the first incumbent (the best atom the validation
   champion does not reject); the beam is BIC's best atoms, the incumbent among
   them. With a label per validation row (``groups_val``: its simulation run) both
   tests of the veto count runs, not rows (:func:`~wheelgp.evaluate.compare.paired_evidence`).
5. *path*: the best kept candidate of a depth becomes the incumbent and joins the
   path when its BIC is below the incumbent's; otherwise the search stops (also at
   ``max_depth``, when no expansion is left, or when the budget is spent).

The trace holds BIC, AIC and the validation NLPD and RMSE of every fit (``stage``:
screen or polish; ``parent``: the candidate expanded).
With ``periodic_resolution`` (default) a fit whose Periodic varies faster than the
median spacing of its input can show (:func:`unresolved_periodic`, a comb) is traced
with status ``unresolved`` and is never chosen, kept in the beam or put on the path.

The best fit of each ARD atom and the incumbents of the depths
(``info["path_candidates"]``, simplest first) are the search's *path*:
``kernel.json`` records them, and the evaluation's final model may choose among
them on the validation split with every training row (evaluation settings
``tuning.search_path`` and ``tuning.prefer_simpler``): the search chooses on a
few hundred rows, where a second term can help that does not help the deployed
model, and the plain SE-ARD kernel a user would write stays one of the options.

Differences from CKS: a beam instead of one path, data-driven starts, atoms on
all inputs (ARD and Linear), RQ kept (ABCD drops it), and ``B → B'`` keeps the
input (or trades a kernel on all inputs for one input of it). GPy-ABCD (pip) is
1-D only; this works on any number of inputs.
"""

from __future__ import annotations

import numpy as np

from wheelgp.evaluate.compare import paired_evidence
from wheelgp.gp.fit import random_starts
from wheelgp.kernels import Base, KernelExpr, Product, Sum, base_kernel_name
from wheelgp.search.candidates import candidate_seed, new_parameter_mask
from wheelgp.search.selection import criterion_value
from wheelgp.search.settings import COMMON_SETTINGS
from wheelgp.search.starts import (
    data_driven_theta,
    sample_spacing,
    subharmonic_theta,
    with_data_driven_values,
)
from wheelgp.search.terms import (
    is_white,
    periodic_local_length_scale,
    valid_base,
    white_of,
    with_white,
)

#: what ranks the candidates (CKS's): the validation rows act through the veto
CRITERION = "bic"

DEFAULTS = {
    **COMMON_SETTINGS,
    "subsample": 250,
    # random draws: of every hyperparameter at depth 1, of the new ones of each depth's
    # beam (the polish); the other expansions start once, from inherited + data-driven values
    "restarts": 1,
    "base_kernels": ["RBF", "Periodic", "DotProduct", "RationalQuadratic"],
    "ard_bases": ["RBF", "Matern52"],
    # isotropic atoms on every input; DotProduct: a linear function of all inputs (on
    # standardised inputs, Bayesian ridge regression)
    "all_input_bases": ["DotProduct"],
    "beam": 3,
    "max_depth": 8,
    # a deterministic budget: about 30 s per dataset of the default study on 2 cores
    "max_candidates": 150,
    # a kernel the validation rows reject against the incumbent or the best validation
    # fit so far (per-row log predictive density below the reference's by more than
    # val_guard paired standard errors, or a validation loss beyond its BIC gain plus
    # EVIDENCE_MARGIN) is neither chosen nor kept in the beam; None: the criterion alone
    "val_guard": 2.0,
    "data_starts": True,  # the data-driven start for each candidate
    # screen each expansion also from data-driven values for every hyperparameter
    # (not only the new ones); without it, from the inherited values alone
    "data_fresh_start": False,
    # reject a fit whose Periodic varies faster than the design resolves in its input
    # (a comb: correlates rows a whole number of periods apart; unresolved_periodic)
    "periodic_resolution": True,
}

#: nats by which the validation rows must take back more than a candidate's BIC gain
#: for :func:`worse_on_validation`'s evidence test to veto it
EVIDENCE_MARGIN = 5.0

_FAMILIES_ARD = ("RBF", "Matern12", "Matern32", "Matern52")


# --------------------------------------------------------------------------- grammar
def atoms(bases, dims, ard_bases=(), n_features=None, all_input_bases=()):
    """The grammar's base kernels: each of ``bases`` on each input, plus ``ard_bases``
    (ARD: one length scale per input) and ``all_input_bases`` (isotropic, on every input).

    The atoms on all inputs are left out on one input (``n_features == 1``), where they
    are the one-input atoms again.
    """
    out = [Base(b, d) for b in bases for d in dims]
    if n_features != 1:
        out += [Base(b, None, ard=True) for b in ard_bases]
        out += [Base(b, None) for b in all_input_bases]
    return out


def new_summands(bases, dims, ard_bases=(), n_features=None, all_input_bases=()):
    """Terms ``S → S + B`` may add, each with its own amplitude."""
    grammar = atoms(bases, dims, ard_bases, n_features, all_input_bases)
    return [Base("Constant") * a for a in grammar]


def _paths(expr, path=()):
    """(path, node) for every node of ``expr``, root first; a path is a tuple of child indices."""
    yield path, expr
    if not isinstance(expr, Base):
        for i, child in enumerate(expr.children):
            yield from _paths(child, (*path, i))


def _replace(expr, path, new):
    if not path:
        return new
    children = list(expr.children)
    children[path[0]] = _replace(children[path[0]], path[1:], new)
    return type(expr)(children)


def _distribute_amplitudes(expr):
    """``C × (a + b)`` → ``C·a + C·b`` where a product is only constants and one sum.

    Such a product adds nothing a sum of amplitude terms lacks; distributing it
    lets the canonical form see that it was tried already.
    """
    if isinstance(expr, Base):
        return expr
    children = [_distribute_amplitudes(c) for c in expr.children]
    if isinstance(expr, Product):
        sums = [c for c in children if isinstance(c, Sum)]
        others = [c for c in children if not isinstance(c, Sum)]
        if len(sums) == 1 and all(isinstance(c, Base) and c.name == "Constant" for c in others):
            return Sum([Product([*others, t]) if others else t for t in sums[0].children])
    return type(expr)(children)


def normalise(expr: KernelExpr) -> KernelExpr:
    """Canonical form after distributing pure amplitudes over sums."""
    return _distribute_amplitudes(expr.canonical()).canonical()


def is_valid(expr: KernelExpr, n_features: int) -> bool:
    """Every base kernel of ``expr`` is a valid covariance on its inputs."""
    return all(valid_base(b.name, b.dim, n_features) for b in expr.bases())


def is_redundant(expr: KernelExpr) -> bool:
    """A product with two SE factors on one input (or an SE on an input of an SE-ARD factor).

    The product of squared-exponential kernels on the same input is one squared
    exponential with a shorter length scale: the same family, with one more
    hyperparameter.
    """
    for _, node in _paths(expr):
        if isinstance(node, Product):
            se = [f for f in node.children if isinstance(f, Base) and f.name == "RBF"]
            dims = [f.dim for f in se]
            if len(dims) != len(set(dims)) or (None in dims and len(dims) > 1):
                return True
    return False


def expansions(expr, bases, dims, ard_bases=(), n_features=None, all_input_bases=()):
    """Every one-step grammar expansion of ``expr`` (fitted values kept, new bases unfitted).

    ``expr`` is a sum of terms plus a White summand; the grammar acts on every
    subexpression of the non-noise part.
    """
    terms, white = [t for t in expr.summands() if not is_white(t)], white_of(expr)
    grammar = atoms(bases, dims, ard_bases, n_features, all_input_bases)
    adds = new_summands(bases, dims, ard_bases, n_features, all_input_bases)
    if not terms:
        return [with_white([t], white) for t in adds]
    body = Sum(terms) if len(terms) > 1 else terms[0]
    out = []
    for path, node in _paths(body):
        if isinstance(node, Base) and node.name in ("Constant", "White"):
            continue
        out += [_replace(body, path, Sum([node, a])) for a in adds]
        out += [_replace(body, path, Product([node, b])) for b in grammar]
        if isinstance(node, Base):
            several = n_features != 1
            out += [
                _replace(body, path, b)
                for b in _alternatives(
                    node,
                    bases,
                    ard_bases if several else (),
                    dims,
                    all_input_bases if several else (),
                )
            ]
    return [with_white(normalise(e).summands(), white) for e in out]


def _alternatives(base, bases, ard_bases, dims, all_input_bases=()):
    """``B → B'``: another family on the same inputs, and between a kernel on all inputs
    (ARD or isotropic) and the same family on one input (SE-ARD whose other length
    scales ran long is SE(d))."""
    if base.dim is None:
        if base.ard:
            out = [Base(b, None, ard=True) for b in ard_bases if b != base.name]
        else:
            out = [Base(b, None) for b in all_input_bases if b != base.name]
        return out + ([Base(base.name, d) for d in dims] if base.name in bases else [])
    out = [Base(b, base.dim) for b in bases if b != base.name]
    out += [Base(base.name, None, ard=True)] if base.name in ard_bases else []
    return out + ([Base(base.name, None)] if base.name in all_input_bases else [])


# --------------------------------------------------------------------------- search
class CompositionalSearch:
    """One compositional search: the beam search of the module docstring, step by step.

    The state of a search is its attributes: the structures already tried
    (``seen``, canonical keys), the fits spent of the ``max_candidates`` budget
    (``spent``), the hyperparameters each candidate added to its parent
    (``new_masks``, for the polish), and the search's outcome so far (``best``,
    the incumbent; ``champion``, the best validation fit; ``path``; ``info``).
    :meth:`run` walks the depths; each depth is :meth:`fit` (:meth:`expand`,
    :meth:`screen`, :meth:`polish`), then :meth:`veto` and the path's update.
    """

    def __init__(self, data, settings, runner, random_state):
        for key in ("beam", "max_depth", "max_candidates"):
            if int(settings[key]) < 1:
                raise ValueError(
                    f"search method 'compositional': setting {key!r} must be at least 1"
                )
        all_input_bases = [base_kernel_name(b) for b in settings["all_input_bases"]]
        invalid = [b for b in all_input_bases if not valid_base(b, None, data.n_features)]
        if invalid:
            raise ValueError(
                f"search method 'compositional': setting 'all_input_bases' has {invalid}, "
                "which is not a valid covariance on several inputs (put it in base_kernels)"
            )
        guard = settings["val_guard"]
        if guard is not None and float(guard) < 0:
            raise ValueError(
                "search method 'compositional': setting 'val_guard' must be >= 0 or null"
            )
        self.data, self.settings, self.runner = data, settings, runner
        self.random_state = random_state
        dims = list(range(data.n_features))
        #: the arguments of :func:`atoms`, :func:`new_summands` and :func:`expansions`
        self.grammar = (
            settings["base_kernels"],
            dims,
            list(settings["ard_bases"]),
            data.n_features,
            all_input_bases,
        )
        self.guard, self.groups = guard, data.val_groups
        self.spacings = None
        if settings["periodic_resolution"]:
            self.spacings = [sample_spacing(data.X[:, j]) for j in range(data.n_features)]
        self.budget, self.width = int(settings["max_candidates"]), int(settings["beam"])
        self.restarts = int(settings["restarts"])
        self.seen: set[str] = set()
        self.spent = 0
        self.new_masks: dict[int, np.ndarray] = {}  # candidate -> theta entries new at its depth
        self.best = self.champion = None
        self.path: list = []
        self.info = {"criterion": CRITERION, "depth_reached": 1, "stopped": "max_depth"}

    # ------------------------------------------------------------------ the steps
    def expand(self, parents):
        """The structures to fit next: every grammar expansion of each of ``parents``
        (best first; ``None``: the depth-1 atoms ``Constant × B + White``).

        A structure already tried (same canonical form), invalid on its inputs or
        redundant (:func:`is_redundant`) is skipped; the list is cut to the budget
        left. Returns the expressions (fitted values of the parent kept), the
        candidate number of each one's parent (-1 at depth 1) and the training
        residuals each one's data-driven start fits (the parent's, or the centred
        target).
        """
        data = self.data
        exprs, parent_rows, residuals = [], [], []
        for parent in parents:
            if parent is None:
                children = [with_white([t]) for t in new_summands(*self.grammar)]
                residual = data.y - data.y.mean()
            else:
                children = expansions(parent.expr, *self.grammar)
                residual = parent.extra["train_residuals"]
            for child in children:
                child = child.canonical()
                if child.key in self.seen:
                    continue
                self.seen.add(child.key)
                if not is_valid(child, data.n_features) or is_redundant(child):
                    continue
                exprs.append(child)
                parent_rows.append(-1 if parent is None else int(parent.row["candidate"]))
                residuals.append(residual)
        room = max(0, self.budget - self.spent)
        return exprs[:room], parent_rows[:room], residuals[:room]

    def screen(self, parents, depth):
        """Fit every new expansion of ``parents`` once by ML-II (trace stage ``screen``);
        None when nothing is left to fit.

        Starts: the inherited values with data-driven values for the new
        hyperparameters (``data_starts``; else the inherited values and the runner's
        defaults); at depth 1 also sklearn's defaults, ``restarts`` random draws and,
        for a Periodic, twice its periodogram period; deeper, with
        ``data_fresh_start``, also data-driven values for every hyperparameter.
        """
        data = self.data
        exprs, parent_rows, residuals = self.expand(parents)
        if not exprs:
            return None
        self.spent += len(exprs)
        masks = [new_parameter_mask(e, data.n_features) for e in exprs]
        starts = None
        if self.settings["data_starts"]:
            unfitted = exprs
            exprs = [
                with_data_driven_values(e, data.X, r, data.y)
                for e, r in zip(exprs, residuals, strict=True)
            ]
            if depth == 1:
                # nothing to inherit, and every deeper kernel inherits from these few:
                # also start from sklearn's defaults, from random draws and (a Periodic)
                # from twice the periodogram's period
                starts = [
                    [*self._first_starts(u, e), *self._subharmonic(u, r)]
                    for u, e, r in zip(unfitted, exprs, residuals, strict=True)
                ]
            elif self.settings["data_fresh_start"]:
                # inherited values can hold a candidate in its parent's basin (an SE
                # that fitted everything with a short length scale, then × Periodic):
                # also start every hyperparameter afresh from data-driven values
                centred = data.y - data.y.mean()
                starts = [
                    [
                        data_driven_theta(u.unfitted(), data.X, centred, data.y),
                        *self._subharmonic(u.unfitted(), centred),
                    ]
                    for u in unfitted
                ]
        results = self.runner.fit(
            exprs,
            step=depth,
            restarts=0,
            starts=starts,
            extra=[{"parent": p, "stage": "screen"} for p in parent_rows],
        )
        for res, mask in zip(results, masks, strict=True):
            self.new_masks[res.row["candidate"]] = mask
        return self._mark_unresolved(results)

    def polish(self, results, depth):
        """Refit the ``beam`` best of ``results`` from their optimum and ``restarts``
        random draws of their new hyperparameters (trace stage ``polish``): several
        starts where they matter. Empty without restarts."""
        top = self.ranked(results)[: self.width]
        if self.restarts < 1 or not top:
            return []
        exprs, starts, parents = [], [], []
        for res in top:
            mask = self.new_masks[res.row["candidate"]]
            kernel = res.expr.to_sklearn(self.data.n_features)
            seed = candidate_seed(self.random_state, res.expr.key, "polish")
            exprs.append(res.expr)
            starts.append(random_starts(kernel.theta, mask, kernel.bounds, self.restarts, seed))
            parents.append({"parent": int(res.row["candidate"]), "stage": "polish"})
        return self._mark_unresolved(
            self.runner.fit(exprs, step=depth, restarts=0, starts=starts, extra=parents)
        )

    def fit(self, parents, depth):
        """The fits of one depth: :meth:`screen` of the expansions of ``parents``, then
        :meth:`polish` of the best of them; None when no expansion is left."""
        level = self.screen(parents, depth)
        if level is None:
            return None
        return level + self.polish(level, depth)

    def veto(self, candidates, references):
        """The ``candidates`` that no fit of ``references`` (None entries are skipped)
        rejects on the validation rows (:func:`worse_on_validation`), in order."""
        return [
            r
            for r in candidates
            if not any(worse_on_validation(r, ref, self.guard, self.groups) for ref in references)
        ]

    def ranked(self, results):
        """The ``ok`` fits of ``results`` by the criterion (BIC), ties by candidate number."""
        ok = [r for r in results if r.row["status"] == "ok"]
        return sorted(ok, key=lambda r: (criterion_value(r.row, CRITERION), r.row["candidate"]))

    # ------------------------------------------------------------------ the depths
    def first_depth(self):
        """Depth 1: fit the atoms, choose the first incumbent and start beam and path.

        The beam is the criterion's ``beam`` best atoms (a one-input atom that
        explains part of the signal is a building block even where an ARD atom
        predicts the validation rows better), with the incumbent in its last place
        if the criterion left it out; the incumbent is the best atom the validation
        champion does not reject. The path starts with the best fit of each ARD
        atom, then the incumbent. Returns the beam (empty: every atom failed).
        """
        level = self.fit([None], 1) or []
        self.champion = validation_champion(level)
        candidates = self.ranked(level)
        distinct = _distinct(candidates)
        beam = distinct[: self.width]
        if not beam:
            return []
        kept = self.veto(candidates, [self.champion])
        self.info["n_vetoed"] = len(candidates) - len(kept)
        self.best = kept[0]
        if all(r.expr.key != self.best.expr.key for r in beam):
            # the incumbent is always expanded, as from depth 2 on
            beam = [*beam[: self.width - 1], self.best]
        # the kernel a user writes by hand (SE-ARD, Matern-ARD) is always one of the
        # final model's options
        self.path = [
            r for r in distinct if _is_ard_atom(r.expr) and r.expr.key != self.best.expr.key
        ]
        self.path.append(self.best)
        self.runner.log(f"[compositional] depth 1 best: {self.best.row['expression']}")
        return beam

    def next_depth(self, beam, depth):
        """One deeper depth: fit the expansions of ``beam``, veto, and move the incumbent.

        The validation rows veto what they significantly reject (BIC on a few
        hundred rows can prefer a kernel that interpolates them: a comb-like
        Periodic), against the incumbent and against the best validation fit of the
        whole search so far (steps that are each not significantly worse can drift
        away from it together). The best kept candidate becomes the incumbent, and
        joins the path, if its criterion is lower than the incumbent's. Returns the
        next beam, or None when the search stops (``info["stopped"]`` says why).
        """
        level = self.fit(beam, depth)
        if level is None:
            self.info["stopped"] = "budget" if self.spent >= self.budget else "no new expansions"
            return None
        self.info["depth_reached"] = depth
        self.champion = validation_champion([self.champion, *level])
        candidates = self.ranked(level)
        kept = self.veto(candidates, [self.best, self.champion])
        self.info["n_vetoed"] += len(candidates) - len(kept)
        better = kept and criterion_value(kept[0].row, CRITERION) < criterion_value(
            self.best.row, CRITERION
        )
        if not better:
            self.runner.log(f"[compositional] depth {depth}: no expansion improves {CRITERION}")
            self.info["stopped"] = "no improvement"
            return None
        self.best = kept[0]
        self.path.append(self.best)
        self.runner.log(f"[compositional] depth {depth} best: {self.best.row['expression']}")
        return _distinct(kept)[: self.width]

    def run(self):
        """The whole search: ``(chosen candidate, its expression, info)``; ``(None, None,
        info)`` when every depth-1 candidate failed.

        ``info["path_candidates"]``: the ARD atoms and the incumbent of each depth,
        simplest first; the final model may choose among them with every training
        row (evaluation setting ``tuning.search_path``).
        """
        beam = self.first_depth()
        if not beam:
            return None, None, {**self.info, "fallback": "every depth-1 candidate failed"}
        for depth in range(2, int(self.settings["max_depth"]) + 1):
            beam = self.next_depth(beam, depth)
            if beam is None:
                break
        self.info["n_expansions_fitted"] = self.spent
        self.info["path_candidates"] = [int(r.row["candidate"]) for r in self.path]
        return self.best.row["candidate"], self.best.expr, self.info

    # ------------------------------------------------------------------ starts
    def _mark_unresolved(self, results):
        """Mark fits with an unresolved Periodic (status ``unresolved``): never chosen."""
        if self.spacings is None:
            return results
        for res in results:
            ok = res.row["status"] == "ok"
            why = unresolved_periodic(res.expr, self.spacings) if ok else None
            if why:
                res.row.update(status="unresolved", message=why)
                self.runner.log(f"[compositional] #{res.row['candidate']} unresolved: {why}")
        return results

    def _subharmonic(self, unfitted, residual):
        """The data-driven start with its periods doubled, for a new Periodic (or none)."""
        theta = subharmonic_theta(unfitted, self.data.X, residual, self.data.y)
        return [] if theta is None else [theta]

    def _first_starts(self, unfitted, filled):
        """A depth-1 atom's extra starts: sklearn's defaults and ``restarts`` draws."""
        kernel = filled.to_sklearn(self.data.n_features)
        draws = random_starts(
            kernel.theta,
            np.ones(len(kernel.theta), dtype=bool),
            kernel.bounds,
            self.restarts,
            candidate_seed(self.random_state, filled.key, "first"),
        )
        return [unfitted.to_sklearn(self.data.n_features).theta, *draws]


def run(data, settings, runner, random_state):
    """The compositional search on ``data`` (the method's entry point for
    :func:`wheelgp.search.api.search`): :meth:`CompositionalSearch.run`."""
    return CompositionalSearch(data, settings, runner, random_state).run()


def unresolved_periodic(expr: KernelExpr, spacings) -> str | None:
    """Why the fitted ``expr`` holds a Periodic its training inputs cannot resolve, or None.

    Near zero distance ``ExpSineSquared`` is a squared exponential with the local
    length scale ``λ = p·ℓ / (2π)`` (period p, length scale ℓ): its spectral standard
    deviation is ``1 / (2πλ)``. Sampled with the median spacing ``h`` of its input
    (``spacings``, one per input), frequencies above ``1 / (2h)`` (Nyquist) alias, so a
    Periodic with ``λ < h / π`` describes no function the rows can show. Such a fit
    (a *comb*: a short period with ``ℓ`` of a few hundredths, correlating the rows a
    whole number of periods apart and no others) can still win on BIC by
    interpolating the training rows, and it predicts new rows badly: on the recovery
    benchmark's SE(d0) × Linear(d1) draw 8, ``Periodic(d1)`` with p = 0.131,
    ℓ = 0.078 (λ = 0.0016 against h / π = 0.0096) was chosen by 3.8 BIC and was 0.81
    nats per held-out row worse than the true structure.
    """
    for base in expr.bases():
        if base.name != "Periodic" or base.params is None:
            continue
        dim = base.dim if base.dim is not None else 0
        local = periodic_local_length_scale(base)
        limit = float(spacings[dim]) / np.pi
        if local < limit:
            p, ell = base.params["periodicity"], base.params["length_scale"]
            return (
                f"Periodic(d{dim}) varies over {local:.3g} (period {p:.3g} × length scale "
                f"{ell:.3g} / 2π), finer than its input's median spacing / π = {limit:.3g}"
            )
    return None


def worse_on_validation(candidate, reference, z, groups=None) -> bool:
    """True when the validation rows reject ``candidate`` against ``reference``
    (the incumbent or the validation champion).

    Either of two tests on the two fits' log predictive densities per validation row:

    * *significance*: the paired difference (reference − candidate) has a mean above
      ``z`` standard errors (and above zero);
    * *evidence*: the candidate has the lower BIC, and the validation rows take back
      more than it gained, by a wide margin: the summed difference exceeds half the
      BIC difference by more than :data:`EVIDENCE_MARGIN` nats. By the chain rule
      ``log p(y_train, y_val) = log p(y_train) + log p(y_val | y_train)``
      (hyperparameters fitted on the training rows), the reference then has the
      larger penalised likelihood of all the rows the search was given, by a factor
      above e^5 ("very strong" on Kass & Raftery's scale, on which BIC differences
      are read). This catches a few validation rows predicted very badly, whose
      spread hides them from the first test (a comb-like Periodic on a scattered
      design); the margin keeps a few dozen validation rows from overruling a close
      BIC choice by chance.

    ``groups`` (one label per validation row, e.g. its run) makes both tests count
    correlated rows honestly (:func:`~wheelgp.evaluate.compare.paired_evidence`): the
    standard error is clustered by group, and the summed difference is discounted by
    the design effect. Without it every row is independent.

    False when ``z`` is None (the veto is off), ``reference`` is None or either fit
    lacks per-row densities.
    """
    if reference is None:
        return False
    a, b = reference.extra.get("val_lpd"), candidate.extra.get("val_lpd")
    if z is None or a is None or b is None or len(a) < 2 or len(a) != len(b):
        return False
    mean, se, total = paired_evidence(np.asarray(a, float) - np.asarray(b, float), groups)
    if mean > 0 and mean > float(z) * se:
        return True
    gain = 0.5 * (float(reference.row.get("bic", np.nan)) - float(candidate.row.get("bic", np.nan)))
    return bool(gain > 0 and total > gain + EVIDENCE_MARGIN)


def validation_champion(results):
    """The fit of ``results`` with the highest mean validation log predictive density.

    Only fits with status ``ok`` count: an ``unresolved`` one is never chosen, so it
    is no reference for the veto either. None where no fit has per-row densities
    (None entries are skipped).
    """
    scored = [
        r
        for r in results
        if r is not None and r.row.get("status") == "ok" and len(r.extra.get("val_lpd", ())) > 0
    ]
    if not scored:
        return None
    return max(scored, key=lambda r: (float(np.mean(r.extra["val_lpd"])), -r.row["candidate"]))


def _is_ard_atom(expr) -> bool:
    """A depth-1 candidate whose atom is an ARD kernel (one length scale per input)."""
    return any(b.ard for b in expr.bases())


def _distinct(results):
    """First result of each structure (a polished refit and its screen fit are one)."""
    out, keys = [], set()
    for r in results:
        if r.expr.key not in keys:
            keys.add(r.expr.key)
            out.append(r)
    return out


__all__ = [
    "CompositionalSearch",
    "DEFAULTS",
    "EVIDENCE_MARGIN",
    "atoms",
    "expansions",
    "is_redundant",
    "is_valid",
    "new_summands",
    "normalise",
    "run",
    "unresolved_periodic",
    "validation_champion",
    "worse_on_validation",
]
