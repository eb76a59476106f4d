"""The candidate runner: fits batches of candidates in parallel and keeps the trace.

Candidates run in parallel worker processes, each pinned to ``blas_threads``
BLAS threads (default 1): on two cores two one-thread fits finish sooner
than the same fits one after the other with two BLAS threads each, and
workers that inherited a multi-threaded BLAS would oversubscribe the cores.
Every fit also runs under the same thread count when ``n_jobs=1``, so a
trace does not depend on ``n_jobs`` (floating-point sums in BLAS depend on
the thread count).

Every method talks to the runner through its public API: :meth:`~CandidateRunner.fit`
(fit and, by default, record), :meth:`~CandidateRunner.record` (add a row a
method built itself, e.g. halving's full/half pair or a kernel-function
score), :meth:`~CandidateRunner.log` and :meth:`~CandidateRunner.mark_chosen`.
"""

from __future__ import annotations

import logging
import os
import threading
import time

import numpy as np
import pandas as pd
from joblib import Parallel, delayed

from wheelgp.kernels import KernelExpr
from wheelgp.search.candidates import FitResult, candidate_seed, fit_candidate
from wheelgp.search.data import SearchData

#: Columns of every trace, in order; methods may add their own after these.
TRACE_COLUMNS = [
    "step",
    "candidate",
    "expression",
    "n_hyperparameters",
    "log_marginal_likelihood",
    "bic",
    "aic",
    "val_rmse",
    "val_nlpd",
    "n_train",
    "alpha",
    "status",
    "message",
    "chosen",
    "kernel_json",
    "fit_seconds",
]


_WATCHED_PARENT: int | None = None


def exit_with_parent(poll_seconds: float = 1.0) -> None:
    """In a worker process: exit as soon as the process that started it is gone.

    A loky worker otherwise keeps fitting candidates for minutes after its parent (a search
    job, or any process running :class:`~wheelgp.search.KernelSearchRegressor`) was killed.
    A daemon thread polls the parent pid; once the worker is re-parented it exits at once.
    Idempotent: one watcher per worker process.
    """
    global _WATCHED_PARENT
    if _WATCHED_PARENT is not None:
        return
    _WATCHED_PARENT = parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(poll_seconds)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _worker_task(args):
    """:func:`_fit_task` in a worker process that ends with its parent."""
    exit_with_parent()
    return _fit_task(args)


def make_logger(log):
    """``log`` may be None (silent), a callable taking a line, or a ``logging.Logger``."""
    if log is None:
        return lambda line: None
    if isinstance(log, logging.Logger):
        return log.info
    return log


def _fit_task(args):
    expr, data, kwargs = args
    X, y, X_val, y_val = data
    return fit_candidate(expr, X, y, X_val, y_val, **kwargs)


class CandidateRunner:
    """Fits batches of candidates (in parallel), numbers them and logs one line each."""

    def __init__(self, method, data: SearchData, settings, random_state, log, criterion="bic"):
        self.method = method
        self.data = data
        self.settings = settings
        self.random_state = random_state
        self.log = make_logger(log)
        self.criterion = criterion
        self.rows: list[dict] = []
        self.n_jobs = max(1, int(settings["n_jobs"]))
        self._parallel = None

    def __enter__(self):
        if self.n_jobs > 1:
            self._parallel = Parallel(n_jobs=self.n_jobs, backend="loky", return_as="generator")
            self._parallel.__enter__()
        return self

    def __exit__(self, *exc):
        if self._parallel is not None:
            self._parallel.__exit__(*exc)
            self._parallel = None

    def fit(
        self,
        exprs: list[KernelExpr],
        step: int,
        *,
        restarts: int | None = None,
        X=None,
        y=None,
        salt: str = "",
        extra: list[dict] | None = None,
        record: bool = True,
        optimize: bool = True,
        starts: list | None = None,
    ) -> list[FitResult]:
        """Fit ``exprs`` (on the search data, or on ``X, y`` if given) and trace them.

        ``salt`` varies the restart seeds (a second fit of the same expression on
        other rows); ``extra`` adds method-specific columns to each row;
        ``record=False`` returns the fits without tracing them (the method then
        calls :meth:`record` with rows it builds itself); ``starts`` (one list of
        theta vectors per expression, in its canonical order) adds optimiser starts.
        """
        d = self.data
        X = d.X if X is None else X
        y = d.y if y is None else y
        restarts = self.settings["restarts"] if restarts is None else restarts
        exprs = [e.canonical() for e in exprs]
        starts = [()] * len(exprs) if starts is None else starts
        tasks = []
        for expr, own_starts in zip(exprs, starts, strict=True):
            kwargs = dict(
                restarts=int(restarts),
                seed=candidate_seed(self.random_state, expr.key, salt),
                max_iter=int(self.settings["max_iter"]),
                jitter=list(self.settings["jitter"]),
                blas_threads=int(self.settings["blas_threads"]),
                optimize=optimize,
                starts=list(own_starts),
            )
            tasks.append((expr, (X, y, d.X_val, d.y_val), kwargs))
        if self._parallel is not None and len(tasks) > 1:
            results_iter = self._parallel(delayed(_worker_task)(t) for t in tasks)
        else:
            results_iter = (_fit_task(t) for t in tasks)
        results = []
        for i, res in enumerate(results_iter):
            res.row["step"] = step
            if extra is not None:
                res.row.update(extra[i])
            if record:
                self.record(res.row)
            results.append(res)
        return results

    def record(self, row: dict, log: bool = True) -> dict:
        """Add ``row`` to the trace as the next candidate (numbered, not chosen) and log it.

        For rows that are not one :meth:`fit` (halving's full/half pair); a row
        that is no GP fit at all (a kernel-function score) passes ``log=False``
        and gets ``fit_seconds`` 0 unless it has its own.
        """
        row.setdefault("fit_seconds", 0.0)
        row["candidate"] = len(self.rows)
        row["chosen"] = False
        self.rows.append(row)
        if log:
            self.log_row(row)
        return row

    def log_row(self, row):
        """Log one line for a traced candidate."""
        score = row.get(self.criterion, np.nan)
        extra = "" if row["status"] == "ok" else f" [{row['message'][:80]}]"
        self.log(
            f"[{self.method}] step {row['step']} #{row['candidate']} {row['expression']}: "
            f"{self.criterion.upper()}={score:.2f} val_rmse={row['val_rmse']:.4g} "
            f"k={row['n_hyperparameters']} ({row['fit_seconds']:.1f} s) {row['status']}{extra}"
        )

    def mark_chosen(self, candidate: int):
        self.rows[candidate]["chosen"] = True

    def trace(self) -> pd.DataFrame:
        df = pd.DataFrame(self.rows)
        extra = [c for c in df.columns if c not in TRACE_COLUMNS]
        for c in TRACE_COLUMNS:
            if c not in df.columns:
                df[c] = np.nan
        # timing last, so result tables compare equal with it dropped
        cols = [c for c in TRACE_COLUMNS if c != "fit_seconds"] + extra + ["fit_seconds"]
        df = df[cols]
        df["fit_seconds"] = df["fit_seconds"].astype(float)
        return df.reset_index(drop=True)
