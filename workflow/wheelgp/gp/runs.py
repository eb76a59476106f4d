r"""The run term: residuals correlated within a run, independent across runs.

The rows of one run are consecutive time steps of one trajectory; what the
inputs do not explain (the run's soil, terrain, shear state) stays almost the
same from one step to the next. Beside the white noise, the run term models
that residual as a per-run offset plus a within-run Ornstein-Uhlenbeck
(Matérn-1/2) process in the time step,

.. math::
    k_\text{run}((r, t), (r', t')) = [r = r'] \left(\sigma_0^2
        + \sigma_1^2 \exp(-|t - t'| / \tau)\right),

with the log hyperparameters :math:`(\log\sigma_0^2, \log\sigma_1^2, \log\tau)`
fitted with the kernel's. The run id and the time step come from the ingest
contract (``run_id`` and the row order ``step`` within a run); they are never
regression inputs. The term is block-diagonal over runs, so the exact GP adds
it to K block by block (:class:`RunBlocks`) and the sparse GP keeps one small
Cholesky factor per run.

A row of a run the fit has not seen has no covariance with any training
residual: for a new run the term enters the prediction only as extra prior
variance :math:`\sigma_0^2 + \sigma_1^2` (:attr:`RunTerm.new_run_variance`),
while the posterior weights are computed with the term included. Every test
run of the project is a new run (the splits are by run).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

__all__ = [
    "NOISE_MODELS",
    "RowRuns",
    "RunBlocks",
    "RunTerm",
    "add_run_term",
    "run_term_for",
    "take_rows",
]

#: The residual models of a GP fit: ``run`` (white noise + run term) and
#: ``white`` (white noise only, the thesis's models).
NOISE_MODELS = ("run", "white")


@dataclass(frozen=True)
class RunTerm:
    """Hyperparameters of the run term (target units the GP sees: standardised
    when ``normalize_y``; time in steps).

    Attributes
    ----------
    offset : float
        :math:`\\sigma_0^2`, the variance of a run's constant offset.
    drift : float
        :math:`\\sigma_1^2`, the variance of the within-run OU drift.
    time_scale : float
        :math:`\\tau`, the drift's correlation time in steps.
    *_bounds : (low, high)
        the box of each hyperparameter (log space in the optimiser).
    """

    offset: float = 0.05
    drift: float = 0.05
    time_scale: float = 30.0
    offset_bounds: tuple[float, float] = (1e-6, 10.0)
    drift_bounds: tuple[float, float] = (1e-6, 10.0)
    time_scale_bounds: tuple[float, float] = (1.0, 1e4)

    @property
    def theta(self) -> np.ndarray:
        """``log([offset, drift, time_scale])``, the optimiser's coordinates."""
        return np.log([self.offset, self.drift, self.time_scale])

    @property
    def bounds(self) -> np.ndarray:
        """(3, 2) log-space bounds, in :attr:`theta` order."""
        return np.log([self.offset_bounds, self.drift_bounds, self.time_scale_bounds])

    def with_theta(self, theta) -> RunTerm:
        offset, drift, time_scale = (float(v) for v in np.exp(np.asarray(theta, dtype=float)))
        return replace(self, offset=offset, drift=drift, time_scale=time_scale)

    @property
    def new_run_variance(self) -> float:
        """:math:`\\sigma_0^2 + \\sigma_1^2`: the term's prior variance at a row of a new run."""
        return float(self.offset + self.drift)

    def to_dict(self) -> dict:
        return {"offset": self.offset, "drift": self.drift, "time_scale": self.time_scale}


def run_term_for(noise: str) -> RunTerm | None:
    """The starting run term of a noise model (``run``), or None (``white``)."""
    if noise == "run":
        return RunTerm()
    if noise == "white":
        return None
    raise ValueError(f"unknown noise model {noise!r} ({', '.join(NOISE_MODELS)})")


class RunBlocks:
    """The run structure of n training rows: one index block per run.

    Parameters
    ----------
    runs : array of shape (n,)
        run id of each row (any hashable values).
    steps : array of shape (n,)
        time step of each row within its run.
    """

    def __init__(self, runs, steps):
        runs = np.asarray(runs)
        steps = np.asarray(steps, dtype=float)
        if runs.shape != steps.shape or runs.ndim != 1:
            raise ValueError(
                f"run term: runs and steps must be 1-D of one length, got {runs.shape} and "
                f"{steps.shape}"
            )
        self.n = len(runs)
        _, inverse = np.unique(runs.astype(str), return_inverse=True)
        order = np.argsort(inverse, kind="stable")
        bounds = np.flatnonzero(np.diff(inverse[order])) + 1
        self.index = [np.asarray(b) for b in np.split(order, bounds)] if self.n else []
        self.lags = [np.abs(np.subtract.outer(steps[i], steps[i])) for i in self.index]
        self._contiguous = [
            slice(int(i[0]), int(i[-1]) + 1) if np.all(np.diff(i) == 1) else None
            for i in self.index
        ]

    def __len__(self) -> int:
        return len(self.index)

    def _view(self, b):
        s = self._contiguous[b]
        return (s, s) if s is not None else np.ix_(self.index[b], self.index[b])

    def block(self, term: RunTerm, b: int) -> np.ndarray:
        """The run term's covariance within run ``b``."""
        return term.offset + term.drift * np.exp(-self.lags[b] / term.time_scale)

    def add_to(self, K: np.ndarray, term: RunTerm) -> np.ndarray:
        """``K += k_run`` in place (K is n×n in the rows' order)."""
        for b in range(len(self)):
            K[self._view(b)] += self.block(term, b)
        return K

    def dense(self, term: RunTerm) -> np.ndarray:
        """The n×n run-term covariance (for tests and small n)."""
        return self.add_to(np.zeros((self.n, self.n)), term)

    def gradient(self, G: np.ndarray, term: RunTerm) -> np.ndarray:
        r""":math:`\sum_{ij} G_{ij}\,\partial k_\text{run}(i, j)/\partial\theta` for the three
        log hyperparameters, G an n×n weight whose inner product with every symmetric
        matrix is the one intended (any one triangle form)."""
        out = np.zeros(3)
        for b in range(len(self)):
            Gb = G[self._view(b)]
            out += self.block_gradient(Gb, term, b)
        return out

    def block_gradient(self, Gb: np.ndarray, term: RunTerm, b: int) -> np.ndarray:
        """:meth:`gradient` restricted to run ``b`` with its block weight ``Gb``."""
        E = np.exp(-self.lags[b] / term.time_scale)
        GE = Gb * E
        return np.array(
            [
                term.offset * float(Gb.sum()),
                term.drift * float(GE.sum()),
                term.drift * float(np.vdot(GE, self.lags[b])) / term.time_scale,
            ]
        )


@dataclass(frozen=True)
class RowRuns:
    """The run id and time step of each row of a design matrix (never inputs).

    What a fit with the run term needs beside (X, y); :meth:`take` follows a
    subsample of the rows.
    """

    run: np.ndarray
    step: np.ndarray

    @classmethod
    def from_frame(cls, frame, run_column: str = "run_id", step_column: str = "step"):
        """From a split's table (the ingest contract's ``run_id`` and ``step``); None
        when the table has no such columns."""
        if run_column not in frame or step_column not in frame:
            return None
        return cls(
            frame[run_column].astype(str).to_numpy(), frame[step_column].to_numpy(dtype=float)
        )

    def take(self, rows) -> RowRuns:
        return RowRuns(self.run[rows], self.step[rows])

    def __len__(self) -> int:
        return len(self.run)

    def fit_params(self, step_name: str = "gp") -> dict:
        """Keyword arguments that route them to the GP step of a pipeline's ``fit``."""
        return {f"{step_name}__runs": self.run, f"{step_name}__steps": self.step}


def add_run_term(K: np.ndarray, run_blocks: RunBlocks | None, term: RunTerm | None) -> int:
    """``K += k_run`` in place where both the rows' blocks and a term are given; returns the
    number of gradient entries the term adds to a likelihood's (3, or 0 without one)."""
    if run_blocks is None or term is None:
        return 0
    run_blocks.add_to(K, term)
    return 3


def take_rows(runs: RowRuns | None, rows) -> RowRuns | None:
    """``runs.take(rows)``, None for None (a fit without the run term)."""
    return None if runs is None else runs.take(rows)
