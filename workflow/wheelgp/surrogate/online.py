"""One time step at a time: the surrogate inside a simulator or planner loop.

:class:`OnlineStepper` keeps the state the derived inputs carry from step to
step of one run and updates it incrementally, with the formulas of
:mod:`wheelgp.features.derived` written for one scalar row:

* ``slip``: :func:`~wheelgp.features.derived.slip_ratio`;
* the shear-memory column: one backward-Euler step of
  :func:`~wheelgp.features.derived.relaxed_slip` or
  :func:`~wheelgp.features.derived.mobilised_slip` (the run starts at its first
  row's steady slip);
* history: a lag reads a ring of past values (the first ``lag`` steps hold the
  run's first value), a trailing mean differences a running cumulative sum,
  exactly as :func:`~wheelgp.features.derived.trailing_mean` does;
* terrain and sinkage (only where chosen): the library's functions on the
  step's height map.

Then the PCA (where used) and the posterior's one-row predictor
(:class:`wheelgp.surrogate.fast.RowPredictor`: the input transform on plain
floats, one GEMV and one triangular product), with every array precomputed at
construction and no DataFrame per step. Over a whole
run it gives :meth:`Surrogate.predict`'s numbers (tests/test_surrogate.py
holds it to 1e-10).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping

import numpy as np

from wheelgp.features.derived import (
    rim_clearance_height,
    shear_memory_variants,
    terrain_features,
)
from wheelgp.surrogate.fast import RowPredictor

__all__ = ["OnlineStepper"]


def _clip(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


class OnlineStepper:
    """Predictions of one run, one step at a time: ``step(state) -> (mean, std)``.

    ``state`` is a mapping from the surrogate's ``raw_columns`` to floats (other
    keys ignored), or a sequence of floats in ``raw_columns`` order; with
    ``needs_height_map``, also ``height_map`` (4096 floats). ``in_domain`` holds
    the last step's domain flag. :meth:`reset` starts a new run.
    """

    def __init__(self, surrogate):
        self.surrogate = s = surrogate
        settings = s._derive
        self.columns = list(s.raw_columns)
        self.features = list(s.features)
        self._renames = dict(s._renames)
        self._enabled = bool(settings.get("enabled", False))
        self._settings = settings
        self._slip = self._enabled and settings["slip"]
        if self._slip:
            self._radius = float(settings["wheel_radius"])
            self._floor = float(settings["slip_speed_floor"])
            self._dt = float(settings["time_step"])
        variants = shear_memory_variants(settings) if self._slip else {}
        self._variants = [(self._renames.get(name, name), spec) for name, spec in variants.items()]
        history = settings.get("history", {}) if self._enabled else {}
        self._lags = [(c, int(lag)) for c in history.get("columns", []) for lag in history["lags"]]
        self._windows = [
            (c, int(w)) for c in history.get("columns", []) for w in history["windows"]
        ]
        self._terrain = list(settings.get("terrain", [])) if self._enabled else []
        self._sinkage = bool(settings.get("sinkage", False)) and self._enabled
        # the model: PCA as plain arrays, then the posterior's one-row predictor
        pca = s.pca
        if pca is not None:
            k = pca.n_components
            self._pca = (
                pca.mean,
                pca.scale,
                pca.centre,
                np.ascontiguousarray(pca.components[:k].T),
            )
        else:
            self._pca = None
        self._row = RowPredictor(s.posterior)
        self._x = np.empty(len(self.features))
        self._domain = list(
            zip(s.domain_columns, s.domain_low.tolist(), s.domain_high.tolist(), strict=True)
        )
        self.reset()

    def reset(self) -> None:
        """Forget the run: the next step is the first of a new run."""
        self.t = 0
        self._shear = {}
        self._first: dict[str, float] = {}
        self._past = {c: deque(maxlen=lag + 1) for c, lag in self._lags}
        self._cumsum = {(c, w): deque([0.0], maxlen=w + 1) for c, w in self._windows}
        self._total = {(c, w): 0.0 for c, w in self._windows}
        self.in_domain = True

    # ------------------------------------------------------------------ derived inputs
    def _values(self, state) -> dict[str, float]:
        if isinstance(state, np.ndarray) and state.ndim == 1:
            v = dict(zip(self.columns, state.astype(float).tolist(), strict=True))
        elif isinstance(state, Mapping) or hasattr(state, "keys"):
            v = {c: float(state[c]) for c in self.columns}
        else:
            v = {c: float(x) for c, x in zip(self.columns, state, strict=True)}
        first = self.t == 0
        if self._slip:
            rim = v["angular_velocity_y"] * self._radius
            vx = v["velocity_x"]
            scale = max(max(abs(rim), abs(vx)), self._floor)
            slip = _clip((rim - vx) / scale)
            v["slip"] = slip
            for name, spec in self._variants:
                rate = self._dt / spec["length"]
                decay = 1.0 + rate * scale
                drive = rate * (rim - vx)
                if spec["model"] == "relaxed":
                    if first:
                        state_ = slip
                    else:
                        old = self._shear[name]
                        push = drive * spec["unloading"] if drive * old < 0 else drive
                        state_ = (old + push) / decay
                    self._shear[name] = state_
                    v[name] = _clip(state_)
                else:
                    if first:
                        state_ = abs(slip)
                    else:
                        state_ = (self._shear[name] + abs(drive)) / decay
                    self._shear[name] = state_
                    direction = math.tanh(slip / self._settings["slip_direction_scale"])
                    v[name] = _clip(direction * _clip(state_))
        if self._terrain or self._sinkage:
            maps = np.asarray(state["height_map"], dtype=np.float32).reshape(1, -1)
            terrain = terrain_features(maps, self._settings)
            for column in self._terrain:
                v[column] = float(terrain[column].iat[0])
            if self._sinkage:
                rim_bottom = v["coordinate_z"] - self._settings["wheel_radius"]
                v["sinkage"] = float(rim_clearance_height(maps, self._settings)[0]) - rim_bottom
        for column, lag in self._lags:
            past = self._past[column]
            if first:
                self._first[column] = v[column]
            past.append(v[column])
            v[f"{column}_lag{lag}"] = past[0] if self.t >= lag else self._first[column]
        for column, window in self._windows:
            key = (column, window)
            self._total[key] = total = self._total[key] + v[column]
            sums = self._cumsum[key]
            sums.append(total)
            count = min(self.t + 1, window)
            lower = sums[0] if self.t + 1 > window else 0.0
            v[f"{column}_mean{window}"] = (total - lower) / count
        return v

    # ------------------------------------------------------------------ one step
    def step(self, state) -> tuple[float, float]:
        """The predictive mean and std (noise included) of this time step."""
        v = self._values(state)
        self.t += 1
        self.in_domain = all(low <= v[c] <= high for c, low, high in self._domain)
        x = [v[c] for c in self.features]
        if self._pca is not None:
            mean_, scale_, centre, components = self._pca
            row = self._x
            row[:] = x
            row -= mean_
            row /= scale_
            row -= centre
            x = (row @ components).tolist()
        return self._row(x)
