"""Low fidelity, TerRA-like: a one-point elasto-plastic wheel–soil contact.

TerRA's own equations are not public (docs/simulator.md section 1); this model has
the properties the thesis's Table 2.1 lists -- plastic sinkage, slip-sinkage,
slip-dependent traction with a history, resistance, convergence after the
transient -- from Bekker/Wong–Reece closed forms. Per substep of length
``dt`` and for every run at once (arrays of shape ``(n_runs,)``):

1. Contact geometry: the rigid-rim envelope of the width-averaged terrain,
   ``h_env(x) = max_k [h(x + k D) - (r - sqrt(r^2 - (k D)^2))]``, its slope
   ``h_x`` and the lateral plane-fit slope ``h_y``; penetration
   ``delta = h_env + r - z``.
2. Elasto-plastic normal force: yield curve
   ``F_B = K_T (3 - n)/3 (k_c + b k_phi) sqrt(2r) delta^((2n+1)/2)``; elastic
   trial ``K_el (delta - z_p)``; a trial above ``F_B`` is plastic
   (``F_n = F_B``, ``z_p = delta - F_B / K_el``); then damping
   ``-2 zeta sqrt(K_el M) v_n`` and ``F_n >= 0``.
3. Plastic memory: ``z_p <- z_p exp(-|v_x| dt / L) + kappa max(s_eff, 0) |omega r| dt``
   (fresh soil under a rolling wheel; slip-sinkage digs the wheel in).
4. Shear memory: ``dj/dt = u (omega r - v_x) - j max(|omega r|, |v_x|) / (L / 2)``,
   implicit; ``s_eff = clip(2 j / L, -1, 1)``. ``u = 1`` while the shear
   loads and ``u = 10`` while it unloads (slip velocity against ``j``).
5. Traction ``F_t = F_n [w rho(theta_1, s_eff) - (1 - w) rho(theta_1, -s_eff)]``
   with the Wong–Reece ratio ``rho`` and ``w = (1 + tanh(v_x / 0.01)) / 2``.
6. Slope-frame force: ``F_x = (F_t - h_x F_n)/N``, ``F_z = (F_n + h_x F_t)/N``,
   ``F_y = -h_y F_n / N``, ``N = sqrt(1 + h_x^2 + h_y^2)``; torque
   ``(0, 0, -r) x F``.
7. Carriage: ``M dv/dt = F + M g g_hat`` (x and z), semi-implicit Euler.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelgp.simulate.scenario import TESTBED, Scenarios, Testbed
from wheelgp.simulate.terrain import NODE_SPACING
from wheelgp.simulate.trajectory import Trajectories
from wheelgp.simulate.wong_reece import bekker_sinkage, traction_ratio


@dataclass(frozen=True)
class TerraSettings:
    """Model constants of the TerRA-like contact (docs/simulator.md section 3)."""

    #: Yield-curve stiffening, a deliberate fidelity bias: sinkage ~0.5-1 cm.
    stiffening: float = 6.0
    elastic_stiffness: float = 2.0e5  # N/m
    damping_ratio: float = 0.3
    slip_sinkage: float = 0.05
    #: Velocity scale of the forward/backward geometry switch, m/s.
    reverse_scale: float = 0.01
    #: Lateral plane-fit slope smoothing half-width, m.
    lateral_smoothing: float = 0.01
    #: Shear unloads this many times faster than it loads: a reversal of the
    #: slip velocity releases the stored shear within a few millimetres, as
    #: soil does, instead of springing the wheel back over ``L / 2``.
    shear_unloading: float = 10.0
    substeps: int = 10


TERRA = TerraSettings()


def contact_profiles(terrain: np.ndarray, testbed: Testbed = TESTBED) -> np.ndarray:
    """Envelope height, its slope and the lateral slope along each strip.

    ``terrain`` ``(n_runs, nx, ny)`` -> ``(3, n_runs, nx)``: ``h_env``, ``h_x``, ``h_y``.
    """
    n_runs, nx, ny = terrain.shape
    d = NODE_SPACING
    y = (np.arange(ny) - (ny - 1) / 2) * d
    under = np.abs(y) <= testbed.width / 2
    band = terrain[:, :, under]
    mean_height = band.mean(axis=2)
    yc = y[under] - y[under].mean()
    lateral = (band * yc).sum(axis=2) / (yc**2).sum()
    k_max = int(testbed.radius / d)
    padded = np.pad(mean_height, ((0, 0), (k_max, k_max)), mode="edge")
    envelope = np.full_like(mean_height, -np.inf)
    for k in range(-k_max, k_max + 1):
        drop = testbed.radius - np.sqrt(max(testbed.radius**2 - (k * d) ** 2, 0.0))
        np.maximum(envelope, padded[:, k_max + k : k_max + k + nx] - drop, out=envelope)
    slope = np.gradient(envelope, d, axis=1)
    half = int(round(TERRA.lateral_smoothing / d))
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    lat_pad = np.pad(lateral, ((0, 0), (half, half)), mode="edge")
    lateral = np.stack([np.convolve(row, kernel, mode="valid") for row in lat_pad])
    return np.stack([envelope, slope, lateral])


def _soil(scen: Scenarios) -> dict[str, np.ndarray]:
    names = ("n", "k_c", "k_phi", "cohesion", "friction_angle", "shear_modulus", "c1", "c2")
    return {k: getattr(scen, k) for k in names}


class _TerraContact:
    """The one-point contact of a batch of TerRA-like runs: steps 1-6 of the module
    docstring as :meth:`forces`, with the model's constants and contact profiles."""

    def __init__(self, scen: Scenarios, testbed: Testbed, settings: TerraSettings, dt: float):
        self.testbed, self.settings, self.dt = testbed, settings, dt
        self.n_runs = len(scen)
        r, b = testbed.radius, testbed.width
        self.soil = soil = _soil(scen)
        n = soil["n"]
        self.yield_coeff = (
            settings.stiffening * (3 - n) / 3 * (soil["k_c"] + b * soil["k_phi"]) * np.sqrt(2 * r)
        )
        self.yield_exp = (2 * n + 1) / 2
        self.k_el = settings.elastic_stiffness
        self.damping = 2 * settings.damping_ratio * np.sqrt(self.k_el * testbed.mass)
        self.ratio_soil = {k: np.concatenate([v, v]) for k, v in soil.items()}
        profiles = contact_profiles(scen.terrain, testbed)
        self.nx = profiles.shape[2]
        self.flat = profiles.reshape(3, -1)
        self.base = np.arange(self.n_runs) * self.nx
        self.min_length = 2 * NODE_SPACING

    def surface(self, x):
        """Step 1's profiles at ``x``: ``h_env``, ``h_x``, ``h_y``, linearly interpolated."""
        u = x / NODE_SPACING
        i = np.clip(np.floor(u).astype(np.int64), 0, self.nx - 2)
        f = np.clip(u - i, 0.0, 1.0)
        lo = self.flat[:, self.base + i]
        hi = self.flat[:, self.base + i + 1]
        return lo + (hi - lo) * f

    def forces(self, x, z, vx, vz, z_p, j, omega):
        """The slope-frame force ``(fx, fy, fz)`` at the wheel state, and the updated
        plastic sinkage ``z_p`` and shear memory ``j``."""
        env, hx, hy = self.surface(x)
        theta1, length, f_n, z_p = self._normal(env, z, vx, vz, hx, z_p)
        z_p, j, s_eff = self._memory(length, vx, z_p, j, omega)
        return (*self._traction(theta1, s_eff, vx, f_n, hx, hy), z_p, j)

    def _normal(self, env, z, vx, vz, hx, z_p):
        """Steps 1-2: penetration, contact angle and length, and the elasto-plastic
        normal force (``z_p`` after yield)."""
        r = self.testbed.radius
        delta = env + r - z
        pos = np.maximum(delta, 0.0)
        theta1 = np.arccos(np.clip(1 - pos / r, -1.0, 1.0))
        length = np.maximum(r * theta1, self.min_length)
        f_yield = self.yield_coeff * pos**self.yield_exp
        trial = self.k_el * (delta - z_p)
        plastic = trial > f_yield
        z_p = np.where(plastic, delta - f_yield / self.k_el, z_p)
        f_el = np.where(plastic, f_yield, trial)
        v_n = vz - vx * hx
        f_n = np.where(trial > 0, np.maximum(f_el - self.damping * v_n, 0.0), 0.0)
        return theta1, length, f_n, z_p

    def _memory(self, length, vx, z_p, j, omega):
        """Steps 3-4: the plastic and shear memories; returns them and ``s_eff``."""
        settings, dt, r = self.settings, self.dt, self.testbed.radius
        wr = omega * r
        s_eff = np.clip(2 * j / length, -1.0, 1.0)
        z_p = z_p * np.exp(-np.abs(vx) * dt / length) + (
            settings.slip_sinkage * np.maximum(s_eff, 0.0) * np.abs(wr) * dt
        )
        z_p = np.minimum(z_p, r / 2)
        rate = wr - vx
        rate = np.where(rate * j < 0, settings.shear_unloading * rate, rate)
        j = (j + dt * rate) / (1 + dt * np.maximum(np.abs(wr), np.abs(vx)) / (length / 2))
        s_eff = np.clip(2 * j / length, -1.0, 1.0)
        return z_p, j, s_eff

    def _traction(self, theta1, s_eff, vx, f_n, hx, hy):
        """Steps 5-6: Wong-Reece traction, blended between the forward and the backward
        geometry, and the force in the slope frame."""
        n_runs, settings = self.n_runs, self.settings
        rho = traction_ratio(
            np.concatenate([theta1, theta1]),
            np.concatenate([s_eff, -s_eff]),
            radius=self.testbed.radius,
            width=self.testbed.width,
            stiffening=settings.stiffening,
            **self.ratio_soil,
        )
        w_fwd = 0.5 * (1 + np.tanh(vx / settings.reverse_scale))
        f_t = f_n * (w_fwd * rho[:n_runs] - (1 - w_fwd) * rho[n_runs:])
        norm = np.sqrt(1 + hx**2 + hy**2)
        fx = (f_t - hx * f_n) / norm
        fz = (f_n + hx * f_t) / norm
        fy = -hy * f_n / norm
        return fx, fy, fz


def _initial_state(contact: _TerraContact, scen: Scenarios, testbed: Testbed):
    """``(x, z, vx, vz, z_p, j)`` at ``t = 0``: the analytic static sinkage under the
    slope-normal load (unsettled runs a gap above it, with no plastic sinkage)."""
    settings, soil = contact.settings, contact.soil
    r, b = testbed.radius, testbed.width
    x = np.full(len(scen), testbed.start_x)
    env0, hx0, _ = contact.surface(x)
    load = testbed.mass * testbed.gravity * np.cos(scen.slope)
    sink_eq = bekker_sinkage(
        load / settings.stiffening,
        n=soil["n"],
        k_c=soil["k_c"],
        k_phi=soil["k_phi"],
        radius=r,
        width=b,
    )
    gap = np.where(scen.unsettled, scen.start_gap, 0.0)
    z = env0 + r - sink_eq + gap
    z_p = np.where(scen.unsettled, 0.0, sink_eq - load / contact.k_el)
    vx = scen.omega_start * r * (1 - scen.initial_slip)
    vz = vx * hx0
    length0 = r * np.arccos(1 - sink_eq / r)
    j = scen.initial_slip * length0 / 2
    return x, z, vx, vz, z_p, j


def simulate_terra(
    scen: Scenarios,
    n_steps: int,
    *,
    testbed: Testbed = TESTBED,
    settings: TerraSettings = TERRA,
) -> Trajectories:
    """Integrate a batch of TerRA-like runs and record ``n_steps`` rows each.

    Row ``k`` is the state at ``t = k * dt_out`` and the force computed from it;
    between rows, ``substeps`` substeps of :meth:`_TerraContact.forces` and step 7.
    """
    n_runs = len(scen)
    r, mass, g = testbed.radius, testbed.mass, testbed.gravity
    dt = testbed.dt_out / settings.substeps
    duration = (n_steps - 1) * testbed.dt_out
    g_hat = scen.gravity_direction
    gx, gz = g * g_hat[:, 0], g * g_hat[:, 2]
    contact = _TerraContact(scen, testbed, settings, dt)
    x, z, vx, vz, z_p, j = _initial_state(contact, scen, testbed)

    rec = {k: np.empty((n_runs, n_steps)) for k in ("fx", "fy", "fz", "x", "z", "vx", "vz", "w")}
    for k in range(n_steps):
        for sub in range(settings.substeps):
            t = k * testbed.dt_out + sub * dt
            omega = scen.omega(t, duration)
            fx, fy, fz, z_p, j = contact.forces(x, z, vx, vz, z_p, j, omega)
            if sub == 0:
                for key, val in zip(
                    ("fx", "fy", "fz", "x", "z", "vx", "vz", "w"),
                    (fx, fy, fz, x, z, vx, vz, omega),
                    strict=True,
                ):
                    rec[key][:, k] = val
                if k == n_steps - 1:
                    break
            vx = vx + dt * (fx / mass + gx)
            vz = vz + dt * (fz / mass + gz)
            x = x + dt * vx
            z = z + dt * vz

    force = np.stack([rec["fx"], rec["fy"], rec["fz"]], axis=-1)
    torque = np.stack([r * rec["fy"], -r * rec["fx"], np.zeros_like(rec["fx"])], axis=-1)
    return Trajectories.from_record(force, torque, rec)
