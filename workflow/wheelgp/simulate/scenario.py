"""Per-run scenarios shared by both fidelities (docs/simulator.md section 3).

A scenario is everything a run's physics depends on except the fidelity:
slope, wheel angular-velocity profile, initial state, soil and terrain. Run
``i`` of a study with seed ``s`` draws from its own generators, derived as
``numpy.random.SeedSequence(s, spawn_key=(i,))`` (the same streams as
``SeedSequence(s).spawn(n)[i]`` for any ``n > i``), so the scenario depends on
``(seed, i, soil_mode)`` only: a TerRA-like and an SCM-like dataset with the
same seed are paired run by run, a 10-run study is the first 10 runs of a
200-run study, and batching does not matter. Slope, control and terrain use
streams separate from the soil's, so ``soil_mode`` changes only the soil.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields

import numpy as np

from wheelgp.simulate.terrain import (
    NODE_SPACING,
    STRIP_NODES_X,
    STRIP_NODES_Y,
    sample_terrain_parameters,
    terrain_strip,
)

SOIL_MODES = ("narrow", "wide")


@dataclass(frozen=True)
class Testbed:
    """Wheel and carriage constants (docs/simulator.md section 2, Mars load case).

    The carriage of mass ``mass`` is free in x and z (no pitch); gravity
    ``gravity * g_hat`` acts in the slope frame. ``mass * gravity`` ~ 39 N is
    the wheel load implied by the thesis's mean ``force_z``.
    """

    __test__ = False  # not a pytest class, despite the name

    radius: float = 0.125
    width: float = 0.10
    mass: float = 10.6
    gravity: float = 3.711
    start_x: float = 0.30
    #: Output sampling interval, s: 151 rows span 0.5 s.
    dt_out: float = 0.5 / 150


TESTBED = Testbed()

#: Slope standard deviation and clip, radians.
SLOPE_STD = np.deg2rad(8.5)
SLOPE_MAX = np.deg2rad(28.0)
UNSETTLED_FRACTION = 0.3

#: Nominal simulant of the "narrow" soil mode: a medium-dense fine sand inside
#: the "wide" ranges; each parameter is jittered by +-5 %. phi and K were
#: chosen so that the force_x spread of both fidelities resembles Tables
#: 3.1/3.2 (phi 31 deg, K 12 mm gave TerRA-like force_x std 7.4 and SCM-like
#: extremes of only -29/+17 N).
NOMINAL_SOIL = {
    "n": 1.0,
    "k_c": 1.0e3,  # N/m^(n+1)
    "k_phi": 3.0e5,  # N/m^(n+2)
    "cohesion": 500.0,  # Pa
    "friction_angle": np.deg2rad(33.0),
    "shear_modulus": 0.008,  # Janosi K, m
    "c1": 0.40,
    "c2": 0.25,
}
SOIL_JITTER = 0.05


def sample_soil(rng: np.random.Generator, soil_mode: str) -> dict[str, float]:
    """Draw one run's soil parameters.

    ``"wide"``: n ~ U(0.8, 1.2), k_phi ~ logU(1e5, 8e5), k_c ~ U(0, 2e3),
    c ~ U(0, 1 kPa), phi ~ U(25, 37 deg), K ~ U(6, 25) mm, c1 ~ U(0.35, 0.45),
    c2 ~ U(0.1, 0.35). ``"narrow"``: ``NOMINAL_SOIL`` times U(0.95, 1.05) each.
    """
    if soil_mode == "narrow":
        jitter = rng.uniform(1 - SOIL_JITTER, 1 + SOIL_JITTER, size=len(NOMINAL_SOIL))
        return {k: float(v * f) for (k, v), f in zip(NOMINAL_SOIL.items(), jitter, strict=True)}
    if soil_mode == "wide":
        return {
            "n": float(rng.uniform(0.8, 1.2)),
            "k_c": float(rng.uniform(0.0, 2e3)),
            "k_phi": float(np.exp(rng.uniform(np.log(1e5), np.log(8e5)))),
            "cohesion": float(rng.uniform(0.0, 1e3)),
            "friction_angle": float(np.deg2rad(rng.uniform(25.0, 37.0))),
            "shear_modulus": float(rng.uniform(6e-3, 25e-3)),
            "c1": float(rng.uniform(0.35, 0.45)),
            "c2": float(rng.uniform(0.10, 0.35)),
        }
    raise ValueError(f"simulate: soil_mode {soil_mode!r} is not one of {SOIL_MODES}")


def _level(rng: np.random.Generator) -> float:
    """One angular-velocity level: 0 w.p. 0.1, 2 rad/s w.p. 0.1, else U(0, 2)."""
    u = rng.uniform()
    value = rng.uniform(0.0, 2.0)
    if u < 0.1:
        return 0.0
    if u < 0.2:
        return 2.0
    return float(value)


@dataclass
class Scenarios:
    """A batch of run scenarios; every array has the run index as first axis.

    Angles are radians, lengths metres, ``omega_*`` rad/s. ``terrain`` has
    shape ``(n_runs, 320, 96)`` on the grid of ``wheelgp.simulate.terrain``.
    ``ramp_start`` is a fraction of the run duration so that the scenario does
    not depend on the number of output rows.
    """

    run_ids: np.ndarray
    soil_mode: str
    slope: np.ndarray
    omega_start: np.ndarray
    omega_end: np.ndarray
    ramp_start: np.ndarray
    ramp_duration: np.ndarray
    initial_slip: np.ndarray
    unsettled: np.ndarray
    start_gap: np.ndarray
    n: np.ndarray
    k_c: np.ndarray
    k_phi: np.ndarray
    cohesion: np.ndarray
    friction_angle: np.ndarray
    shear_modulus: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    terrain: np.ndarray = field(repr=False)
    terrain_parameters: list = field(repr=False, default_factory=list)

    def __len__(self) -> int:
        return len(self.run_ids)

    @property
    def gravity_direction(self) -> np.ndarray:
        """Unit gravity in the slope frame, ``(-sin a, 0, -cos a)``, shape ``(n_runs, 3)``."""
        return np.stack(
            [-np.sin(self.slope), np.zeros_like(self.slope), -np.cos(self.slope)], axis=1
        )

    def omega(self, t: np.ndarray | float, duration: float) -> np.ndarray:
        """Prescribed wheel angular velocity at time(s) ``t`` (s), shape ``(n_runs, ...)``.

        Constant ``omega_start`` until ``ramp_start * duration``, then a linear
        ramp lasting ``ramp_duration`` to ``omega_end``.
        """
        t = np.asarray(t, dtype=float)
        shape = (len(self),) + (1,) * t.ndim
        start = (self.ramp_start * duration).reshape(shape)
        frac = np.clip((t - start) / self.ramp_duration.reshape(shape), 0.0, 1.0)
        w0 = self.omega_start.reshape(shape)
        return w0 + (self.omega_end.reshape(shape) - w0) * frac

    def soil_table(self) -> dict[str, np.ndarray]:
        """The scalar per-run parameters as a dict of arrays (for sidecars and tests)."""
        skip = {"terrain", "terrain_parameters", "soil_mode"}
        return {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}


def sample_scenarios(seed: int, run_ids: Sequence[int], soil_mode: str = "narrow") -> Scenarios:
    """Draw the scenarios of ``run_ids`` for a study seeded with ``seed``.

    Each run uses ``SeedSequence(seed, spawn_key=(i,))`` and three child
    streams (control and initial state, soil, terrain), so results depend on
    ``(seed, i, soil_mode)`` only.
    """
    if soil_mode not in SOIL_MODES:
        raise ValueError(f"simulate: soil_mode {soil_mode!r} is not one of {SOIL_MODES}")
    rows: dict[str, list] = {}
    strips = []
    terrain_params = []
    for run_id in run_ids:
        if int(run_id) < 0:
            raise ValueError(f"simulate: run id {run_id} must be >= 0")
        root = np.random.SeedSequence(int(seed), spawn_key=(int(run_id),))
        control_ss, soil_ss, terrain_ss = root.spawn(3)
        control = np.random.default_rng(control_ss)
        values = {
            "slope": float(np.clip(control.normal(0.0, SLOPE_STD), -SLOPE_MAX, SLOPE_MAX)),
            "omega_start": _level(control),
            "omega_end": _level(control),
            "ramp_start": float(control.uniform(0.1, 0.7)),
            "ramp_duration": float(control.uniform(0.02, 0.12)),
            "initial_slip": float(control.uniform(0.0, 0.25)),
            "unsettled": bool(control.uniform() < UNSETTLED_FRACTION),
            "start_gap": float(control.uniform(0.0, 1e-3)),
        }
        values.update(sample_soil(np.random.default_rng(soil_ss), soil_mode))
        terrain_rng = np.random.default_rng(terrain_ss)
        tp = sample_terrain_parameters(terrain_rng)
        strips.append(terrain_strip(tp, terrain_rng))
        terrain_params.append(tp)
        for k, v in values.items():
            rows.setdefault(k, []).append(v)
    arrays = {k: np.asarray(v) for k, v in rows.items()}
    if not strips:
        raise ValueError("simulate: no run ids given")
    return Scenarios(
        run_ids=np.asarray(run_ids, dtype=np.int64),
        soil_mode=soil_mode,
        terrain=np.stack(strips),
        terrain_parameters=terrain_params,
        **arrays,
    )


def controlled_scenarios(
    slope_deg,
    omega_start,
    omega_end=None,
    *,
    soil: dict[str, float] | None = None,
    terrain: np.ndarray | None = None,
    initial_slip=0.0,
    unsettled=False,
) -> Scenarios:
    """Hand-set scenarios for experiments and tests (flat terrain, nominal soil by default).

    Arguments broadcast to one value per run; ``soil`` overrides entries of
    ``NOMINAL_SOIL``; ``terrain`` is ``(n_runs, 320, 96)`` or one strip for all.
    Without ``omega_end`` the angular velocity is constant.
    """
    slope = np.deg2rad(np.atleast_1d(np.asarray(slope_deg, dtype=float)))
    omega_end = omega_start if omega_end is None else omega_end
    arrays = np.broadcast_arrays(slope, omega_start, omega_end, initial_slip, unsettled)
    n_runs = len(arrays[0])
    params = {**NOMINAL_SOIL, **(soil or {})}
    unknown = set(params) - set(NOMINAL_SOIL)
    if unknown:
        raise ValueError(f"simulate: unknown soil parameter(s) {sorted(unknown)}")
    if terrain is None:
        terrain = np.zeros((n_runs, STRIP_NODES_X, STRIP_NODES_Y))
    terrain = np.broadcast_to(terrain, (n_runs, STRIP_NODES_X, STRIP_NODES_Y)).copy()
    return Scenarios(
        run_ids=np.arange(n_runs),
        soil_mode="controlled",
        slope=arrays[0].astype(float),
        omega_start=arrays[1].astype(float),
        omega_end=arrays[2].astype(float),
        ramp_start=np.full(n_runs, 0.5),
        ramp_duration=np.full(n_runs, 0.05),
        initial_slip=arrays[3].astype(float),
        unsettled=arrays[4].astype(bool),
        start_gap=np.zeros(n_runs),
        terrain=terrain,
        **{
            k: np.broadcast_to(np.asarray(v, dtype=float), (n_runs,)).copy()
            for k, v in params.items()
        },
    )


__all__ = [
    "NODE_SPACING",
    "SOIL_MODES",
    "TESTBED",
    "Scenarios",
    "Testbed",
    "controlled_scenarios",
    "sample_scenarios",
]
