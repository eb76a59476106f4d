"""Trajectory container shared by both fidelities and its mapping to the contract."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelgp.contract import HEIGHT_MAP_SIDE, HEIGHT_MAP_SIZE, KINEMATIC_COLUMNS
from wheelgp.simulate.scenario import Scenarios, Testbed
from wheelgp.simulate.terrain import NODE_SPACING

#: First index of the height-map columns inside the 96-node-wide strip.
_HALF = HEIGHT_MAP_SIDE // 2


@dataclass
class Trajectories:
    """Recorded output rows of a batch of runs, arrays of shape ``(n_runs, n_steps)``.

    ``force`` and ``torque`` have shape ``(n_runs, n_steps, 3)`` (N, N m, on the
    wheel, about its centre, slope frame). ``x`` is the absolute wheel-centre
    position along the strip, ``z`` its height above the terrain's zero-mean
    plane. ``height_maps`` (SCM-like only) has shape
    ``(n_runs, n_steps, 4096)`` float32; the TerRA-like surface is the
    undeformed terrain and is cut out on demand by :func:`terrain_height_maps`.
    """

    force: np.ndarray
    torque: np.ndarray
    x: np.ndarray
    z: np.ndarray
    velocity_x: np.ndarray
    velocity_z: np.ndarray
    omega: np.ndarray
    height_maps: np.ndarray | None = None

    @classmethod
    def from_record(cls, force, torque, rec: dict, height_maps=None) -> Trajectories:
        """From a fidelity's recorded state ``rec`` (keys ``x z vx vz w``)."""
        return cls(
            force=force,
            torque=torque,
            x=rec["x"],
            z=rec["z"],
            velocity_x=rec["vx"],
            velocity_z=rec["vz"],
            omega=rec["w"],
            height_maps=height_maps,
        )


def wheel_node(x: np.ndarray) -> np.ndarray:
    """Index of the terrain node nearest to wheel position ``x`` (m)."""
    return np.rint(np.asarray(x) / NODE_SPACING).astype(np.int64)


def window_rows(centre: np.ndarray, n_nodes_x: int) -> np.ndarray:
    """Row indices of the 64-node height-map window centred on ``centre``, edge-clipped."""
    rows = np.asarray(centre)[..., None] - _HALF + np.arange(HEIGHT_MAP_SIDE)
    return np.clip(rows, 0, n_nodes_x - 1)


def window_columns(n_nodes_y: int) -> slice:
    """The central 64 strip columns: the wheel runs along the strip's centre line."""
    first = (n_nodes_y - HEIGHT_MAP_SIDE) // 2
    return slice(first, first + HEIGHT_MAP_SIDE)


def terrain_height_maps(terrain: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Undeformed 64 x 64 windows under the wheel for one run.

    ``terrain`` ``(nx, ny)``, ``x`` ``(n_steps,)`` -> ``(n_steps, 4096)`` float32,
    flattened with the x index outer.
    """
    rows = window_rows(wheel_node(x), terrain.shape[0])
    band = terrain[:, window_columns(terrain.shape[1])]
    return band[rows].reshape(len(x), HEIGHT_MAP_SIZE).astype(np.float32)


def kinematics_array(
    traj: Trajectories, scen: Scenarios, testbed: Testbed, duration: float
) -> np.ndarray:
    """The 18 contract columns, ``(n_runs, n_steps, 18)`` float64, Table 3.1 order.

    ``coordinate_x = x - x_ref`` with ``x_ref = x_0 + 0.45 r T mean(omega)``,
    which centres it on the run (docs/simulator.md section 3). y-components of
    coordinate, velocity and gravity, and ``angular_velocity_x/z`` are exactly 0.
    """
    n_runs, n_steps = traj.x.shape
    out = np.zeros((n_runs, n_steps, len(KINEMATIC_COLUMNS)))
    col = {name: i for i, name in enumerate(KINEMATIC_COLUMNS)}
    out[:, :, col["force_x"] : col["force_z"] + 1] = traj.force
    out[:, :, col["torque_x"] : col["torque_z"] + 1] = traj.torque
    x_ref = testbed.start_x + 0.45 * testbed.radius * duration * traj.omega.mean(axis=1)
    out[:, :, col["coordinate_x"]] = traj.x - x_ref[:, None]
    out[:, :, col["coordinate_z"]] = traj.z
    out[:, :, col["velocity_x"]] = traj.velocity_x
    out[:, :, col["velocity_z"]] = traj.velocity_z
    out[:, :, col["angular_velocity_y"]] = traj.omega
    g = scen.gravity_direction
    out[:, :, col["gravity_x"]] = g[:, None, 0]
    out[:, :, col["gravity_z"]] = g[:, None, 2]
    return out
