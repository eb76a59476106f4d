"""Medium fidelity, SCM-like: a grid of soil nodes under the wheel.

After Krenn & Hirzinger's Soil Contact Model and Chrono's ``SCMTerrain``
(docs/simulator.md sections 1 and 3), on the terrain grid (spacing ``D`` = 2.34 mm)
and vectorised over runs. Each node keeps its initial level ``L0``, its
plastic sinkage ``p`` (the surface is ``L0 - p``: ruts and rims persist behind
the wheel) and its accumulated shear displacement ``k``. Per substep, in an
80 x 64-node window around the wheel:

1. Rim height over a node at ``dx`` from the centre (``|y| <= b/2``):
   ``h_w = z - sqrt(r^2 - dx^2)``; sinkage ``s = L0 - h_w``; angle
   ``sin theta = dx / r``.
2. Pressure: elastic trial ``sigma = K_e (s - p)``, contact where > 0; Bekker
   yield ``sigma_B = (k_c / b + k_phi) s^n`` with ``1/b = (L_c + W_c)/(L_c W_c)``
   from the contact extent; above it ``sigma = sigma_B`` and
   ``p = s - sigma_B / K_e``; then ``sigma -= R v_z,rim`` (can go below 0).
3. Janosi shear: rim slip ``v_t = v_x cos theta + v_z sin theta - omega r``,
   ``k += |v_t| dt`` (reset off contact),
   ``tau = -tanh(v_t / v_s)(c + sigma tan phi)(1 - exp(-k / K))`` with
   ``v_s = 0.05 max(|omega r|, |v_x|, 5 mm/s)``: Chrono's ``-sgn(v_t)``,
   regularised so that slip is a smooth function of the pull.
4. Node force ``D^2 (sigma N + tau t)`` with the radial normal ``N`` and the
   rim tangent ``t``, plus ``-0.2 D^2 sigma dL/dy`` laterally from the deformed
   surface; torques about the wheel centre.
5. Slip-sinkage excavation ``p += kappa |v_t| dt |tau| / tau_max``.
6. Bulldozing: 0.3 of the pressed and excavated volume is spread over the
   untouched 4-neighbour ring of the contact; then sweeps in x and y move a
   quarter of any excess over the 35 deg repose slope between free nodes.

Settled runs start at the analytic rolling sinkage in a rut pressed behind
them and roll for an unrecorded 0.15 s warm-up at their initial speed (x
prescribed); unsettled runs are held touching the surface and let go at
``t = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wheelgp.contract import HEIGHT_MAP_SIDE, HEIGHT_MAP_SIZE
from wheelgp.simulate.scenario import TESTBED, Scenarios, Testbed
from wheelgp.simulate.terrain import NODE_SPACING
from wheelgp.simulate.trajectory import Trajectories, wheel_node, window_columns


@dataclass(frozen=True)
class ScmSettings:
    """Model constants of the SCM-like grid (docs/simulator.md section 3)."""

    elastic_stiffness: float = 4.0e7  # Pa/m
    damping: float = 3.0e4  # Pa s/m
    lateral_factor: float = 0.2
    excavation: float = 0.03
    bulldozing: float = 0.3
    repose_angle: float = np.deg2rad(35.0)
    erosion_sweeps: int = 3
    #: Shear direction regularisation: fraction of the rolling speed, and its floor (m/s).
    slip_regularisation: float = 0.05
    slip_floor: float = 0.005
    settle_time: float = 0.15  # s
    rolling_warmup: bool = True
    #: Window rows behind/ahead of the wheel node: covers contact down to ~4 cm sinkage.
    window_rows: int = 80
    substeps: int = 4


SCM = ScmSettings()


def _touching_height(level: np.ndarray, x: np.ndarray, testbed: Testbed) -> np.ndarray:
    """Wheel-centre height at which the rim just touches ``level`` (``(n_runs, nx, ny)``)."""
    r = testbed.radius
    nx, ny = level.shape[1:]
    y = (np.arange(ny) - (ny - 1) / 2) * NODE_SPACING
    under = np.abs(y) <= testbed.width / 2
    xs = np.arange(nx) * NODE_SPACING
    dx = xs[None, :] - x[:, None]
    rim = np.where(np.abs(dx) < r, np.sqrt(np.maximum(r**2 - dx**2, 0.0)), -np.inf)
    top = level[:, :, under].max(axis=2)
    return (top + rim).max(axis=1)


def _rolling_sinkage(scen: Scenarios, testbed: Testbed) -> np.ndarray:
    """Sinkage of a rigid wheel rolling on Bekker soil under ``M g cos(slope)``.

    Only the front half of the chord, ``0 <= x <= l = sqrt(2 r z)``, carries load:
    ``W = b k z^n sqrt(2 r z) I(n)``, ``I(n) = int_0^1 (1 - u^2)^n du``,
    ``k = k_c / b + k_phi`` with ``1/b ~ 1/width + 1/(chord at 2 cm sinkage)``.
    """
    from scipy.special import gamma

    r, b = testbed.radius, testbed.width
    n = scen.n
    integral = np.sqrt(np.pi) * gamma(n + 1) / (2 * gamma(n + 1.5))
    inv_b = 1 / b + 1 / np.sqrt(2 * r * 0.02)
    k = scen.k_c * inv_b + scen.k_phi
    load = testbed.mass * testbed.gravity * np.cos(scen.slope)
    return (load / (b * k * np.sqrt(2 * r) * integral)) ** (1 / (n + 0.5))


class _ScmGrid:
    """The soil nodes of a batch of SCM-like runs and their update per substep.

    Holds the initial level ``level0``, the plastic sinkage ``sink_p`` and the
    accumulated shear ``shear_k`` (float32, ``(n_runs, nx, ny)``; shear only under
    the wheel's columns), and the constants of the model. :meth:`substep` is steps
    1-6 of the module docstring on the window around each wheel.
    """

    def __init__(self, scen: Scenarios, testbed: Testbed, settings: ScmSettings, dt: float):
        self.scen, self.testbed, self.settings, self.dt = scen, testbed, settings, dt
        n_runs = len(scen)
        d = self.d = NODE_SPACING
        self.area = d * d
        b = testbed.width
        band = window_columns(scen.terrain.shape[2])
        # Node arrays are float32: heights of 1e-3..1e-1 m keep ~1e-9 m resolution,
        # and numpy's float32 transcendental loops are several times faster.
        f32 = np.float32
        self.level0 = np.ascontiguousarray(scen.terrain[:, :, band], dtype=f32)
        self.nx, ny = self.level0.shape[1:]
        self.sink_p = np.zeros_like(self.level0)
        y = (np.arange(ny) - (ny - 1) / 2) * d
        wheel_cols = np.flatnonzero(np.abs(y) <= b / 2)
        self.cw = slice(wheel_cols[0], wheel_cols[-1] + 1)
        # Shear state exists only where the rim can be; the lateral slope needs one more column.
        self.shear_k = np.zeros((n_runs, self.nx, len(wheel_cols)), dtype=f32)
        self.cw_wide = slice(wheel_cols[0] - 1, wheel_cols[-1] + 2)
        self.y_w = y[self.cw].astype(f32)
        self.run = np.arange(n_runs)[:, None]
        self.n_exp = _col(scen.n)
        self.cohesion = _col(scen.cohesion)
        self.tan_phi = _col(np.tan(scen.friction_angle))
        self.inv_shear_modulus = _col(1.0 / scen.shear_modulus)
        self.repose = f32(d * np.tan(settings.repose_angle))
        k_e = settings.elastic_stiffness
        self.k_e32, self.damping32 = f32(k_e), f32(settings.damping)
        self.inv_k_e = f32(1.0 / k_e)

    def substep(self, x, z, vx, vz, omega, erosion=True):
        """Steps 1-6 at wheel state ``(x, z, vx, vz, omega)``: the force and torque on
        each wheel (``(n_runs, 3)`` each); the nodes deform in place."""
        win = self._window(x, z)
        sigma, contact, sp_new = self._pressure(win, vz, omega)
        slip_step, ks_w, mobilised, tau = self._shear(win, vx, vz, omega, sigma, contact)
        force, torque = self._forces(win, sigma, tau)
        self._deform(win, sp_new, slip_step, mobilised, contact, ks_w, erosion)
        return force, torque

    def _window(self, x, z):
        """Step 1: the ``window_rows`` rows around each wheel and the rim over them."""
        n_rows, d, r = self.settings.window_rows, self.d, self.testbed.radius
        i0 = np.clip(wheel_node(x) - n_rows // 2, 0, self.nx - n_rows)
        rows = i0[:, None] + np.arange(n_rows)
        lev = self.level0[self.run, rows]
        sp = self.sink_p[self.run, rows]
        dx = rows * d - x[:, None]
        inside = np.abs(dx) < r
        depth = np.sqrt(np.maximum(r**2 - dx**2, 0.0))
        sin_t, cos_t = dx / r, depth / r
        rim = (z[:, None] - depth).astype(np.float32)[:, :, None]
        return _Window(rows, lev, sp, dx, inside, depth, sin_t, cos_t, rim)

    def _pressure(self, win, vz, omega):
        """Step 2: the normal pressure ``sigma`` under the rim, where it touches
        (``contact``), and the plastic sinkage after yield (``sp_new``)."""
        f32, d, scen = np.float32, self.d, self.scen
        lev_w, sp_w = win.lev[:, :, self.cw], win.sp[:, :, self.cw]
        sinkage = lev_w - win.rim
        trial = self.k_e32 * (sinkage - sp_w)
        contact = (trial > 0) & win.inside[:, :, None]
        n_x = np.maximum(contact.any(axis=2).sum(axis=1), 1) * d
        n_y = np.maximum(contact.any(axis=1).sum(axis=1), 1) * d
        inv_b = (n_x + n_y) / (n_x * n_y)
        sigma_b = _col(scen.k_c * inv_b + scen.k_phi) * np.exp(
            self.n_exp * np.log(np.maximum(sinkage, f32(1e-9)))
        )
        plastic = contact & (trial > sigma_b)
        sp_new = sp_w + plastic * (sinkage - sigma_b * self.inv_k_e - sp_w)
        v_rim = (vz[:, None] - omega[:, None] * win.dx).astype(f32)
        sigma = (trial + plastic * (sigma_b - trial) - self.damping32 * v_rim[:, :, None]) * contact
        return sigma, contact, sp_new

    def _shear(self, win, vx, vz, omega, sigma, contact):
        """Step 3: Janosi shear stress ``tau`` from the accumulated rim slip."""
        f32, settings, r = np.float32, self.settings, self.testbed.radius
        v_t = vx[:, None] * win.cos_t + vz[:, None] * win.sin_t - (omega * r)[:, None]
        # Chrono's Janosi: mobilisation from the accumulated |v_t| dt, direction
        # against the current rim slip. The sign is regularised over 5 % of the
        # rolling speed: a bare sign(v_t) flips the whole patch at zero slip and
        # the wheel sticks at s = 0 under any pull (stick-slip), a signed
        # displacement makes the soil an undamped shear spring.
        slip_scale = settings.slip_regularisation * np.maximum(
            np.maximum(np.abs(omega * r), np.abs(vx)), settings.slip_floor
        )
        direction = (-np.tanh(v_t / slip_scale[:, None])).astype(f32)[:, :, None]
        slip_step = (np.abs(v_t) * self.dt).astype(f32)[:, :, None]
        ks_w = (self.shear_k[self.run, win.rows] + slip_step) * contact
        mobilised = -np.expm1(-ks_w * self.inv_shear_modulus)
        tau_max = self.cohesion + np.maximum(sigma, f32(0.0)) * self.tan_phi
        tau = direction * tau_max * mobilised * contact
        return slip_step, ks_w, mobilised, tau

    def _forces(self, win, sigma, tau):
        """Step 4: node forces summed to the force and torque about the wheel centre."""
        f32, d, area = np.float32, self.d, self.area
        sin_t, cos_t, dx = win.sin_t, win.cos_t, win.dx
        surface = win.lev[:, :, self.cw_wide] - win.sp[:, :, self.cw_wide]
        slope_y = (surface[:, :, 2:] - surface[:, :, :-2]) * f32(1 / (2 * d))
        f_lat = f32(-self.settings.lateral_factor * area) * sigma * slope_y

        s_sigma, s_tau = sigma.sum(axis=2), tau.sum(axis=2)
        y_sigma, y_tau = (sigma * self.y_w).sum(axis=2), (tau * self.y_w).sum(axis=2)
        s_lat = f_lat.sum(axis=2, dtype=float)
        fx_row = area * (-sin_t * s_sigma + cos_t * s_tau)
        fz_row = area * (cos_t * s_sigma + sin_t * s_tau)
        dz = -win.depth
        fx = fx_row.sum(axis=1)
        fy = s_lat.sum(axis=1)
        fz = fz_row.sum(axis=1)
        tx = (area * (cos_t * y_sigma + sin_t * y_tau) - dz * s_lat).sum(axis=1)
        ty = (dz * fx_row - dx * fz_row).sum(axis=1)
        tz = (dx * s_lat - area * (-sin_t * y_sigma + cos_t * y_tau)).sum(axis=1)
        return np.stack([fx, fy, fz], axis=1), np.stack([tx, ty, tz], axis=1)

    def _deform(self, win, sp_new, slip_step, mobilised, contact, ks_w, erosion):
        """Steps 5-6: excavation, bulldozing onto the contact's ring and (with
        ``erosion``) the repose sweeps; the window is written back to the grid."""
        settings, sp = self.settings, win.sp
        sp_w = sp[:, :, self.cw]
        sp_new += np.float32(settings.excavation) * slip_step * mobilised * contact
        moved = settings.bulldozing * (sp_new - sp_w).sum(axis=(1, 2), dtype=float)
        sp[:, :, self.cw] = sp_new
        touched = np.zeros(sp.shape, dtype=bool)
        touched[:, :, self.cw] = contact
        near = np.zeros_like(touched)
        near[:, 1:] |= touched[:, :-1]
        near[:, :-1] |= touched[:, 1:]
        near[:, :, 1:] |= touched[:, :, :-1]
        near[:, :, :-1] |= touched[:, :, 1:]
        ring = near & ~touched & (sp <= 0.0)
        n_ring = np.maximum(ring.sum(axis=(1, 2)), 1)
        sp -= ring * _col(moved / n_ring)
        if erosion:
            self._erode(win.lev, sp, ~touched)
        self.sink_p[self.run, win.rows] = sp
        self.shear_k[self.run, win.rows] = ks_w

    def _erode(self, level, sink, free):
        """Move 1/4 of each slope excess over the repose angle between free neighbours."""
        f32 = np.float32
        for axis in (1, 2):
            lo = [slice(None)] * 3
            hi = [slice(None)] * 3
            lo[axis] = slice(None, -1)
            hi[axis] = slice(1, None)
            lo, hi = tuple(lo), tuple(hi)
            both = free[lo] & free[hi]
            for _ in range(self.settings.erosion_sweeps):
                surface = level - sink
                diff = surface[hi] - surface[lo]
                excess = np.maximum(np.abs(diff) - self.repose, f32(0.0))
                move = f32(0.25) * excess * np.sign(diff) * both
                sink[lo] -= move
                sink[hi] += move

    def height_maps(self, x):
        """The deformed surface in the 64 x 64 window under each wheel, flattened."""
        rows = np.clip(
            wheel_node(x)[:, None] - HEIGHT_MAP_SIDE // 2 + np.arange(HEIGHT_MAP_SIDE),
            0,
            self.nx - 1,
        )
        surface = self.level0[self.run, rows] - self.sink_p[self.run, rows]
        return surface.reshape(len(x), HEIGHT_MAP_SIZE)


@dataclass(frozen=True)
class _Window:
    """The rows around each wheel in one substep and the rim's geometry over them."""

    rows: np.ndarray
    lev: np.ndarray
    sp: np.ndarray
    dx: np.ndarray
    inside: np.ndarray
    depth: np.ndarray
    sin_t: np.ndarray
    cos_t: np.ndarray
    rim: np.ndarray


def _col(v):
    """A per-run value as a float32 ``(n_runs, 1, 1)`` column."""
    return np.asarray(v, dtype=np.float32)[:, None, None]


def _press_rut(grid: _ScmGrid, scen: Scenarios, testbed: Testbed, x, z, z_hold):
    """A settled run's rolled-in state: a rut pressed to the rim's bottom behind it, and
    on the loaded nodes ahead of the bottom the shear that steady rolling at slip s0
    has accumulated.

    With v = omega r (1 - s0), a node now at angle theta has collected
    int |v_t| dt = r [(sin t1 - sin t) / (1 - s0) - (t1 - t) / 2 - (sin 2 t1 - sin 2 t) / 4].
    """
    r, d, nx, cw = testbed.radius, grid.d, grid.nx, grid.cw
    hold = scen.unsettled
    behind = (np.arange(nx) * d)[None, :] <= x[:, None]
    bottom = (z - r)[:, None, None]
    rut = np.maximum(grid.level0[:, :, cw] - bottom, 0.0) * (behind & ~hold[:, None])[:, :, None]
    grid.sink_p[:, :, cw] = rut
    theta1 = np.arccos(np.clip(1 - (z_hold - z) / r, -1.0, 1.0))[:, None]
    ahead = (np.arange(nx) * d)[None, :] - x[:, None]
    theta = np.arcsin(np.clip(ahead / r, -1.0, 1.0))
    loaded = (ahead > 0) & (theta < theta1) & ~hold[:, None] & (scen.omega_start > 0)[:, None]
    keep = np.maximum(1 - scen.initial_slip, 0.05)[:, None]
    sheared = r * (
        (np.sin(theta1) - np.sin(theta)) / keep
        - (theta1 - theta) / 2
        - (np.sin(2 * theta1) - np.sin(2 * theta)) / 4
    )
    grid.shear_k[:] = (np.maximum(sheared, 0.0) * loaded)[:, :, None]


def _warm_up(grid: _ScmGrid, scen: Scenarios, testbed: Testbed, settings: ScmSettings):
    """The unrecorded warm-up; returns the wheels' ``(x, z, vx, vz)`` at ``t = 0``.

    Settled runs roll for ``settle_time`` at their initial speed and wheel rate with
    x prescribed, so that they enter the record in a rolling rut; unsettled runs are
    held touching the surface. Settled runs start at the rolling Bekker sinkage in a
    rut pressed behind them, as if they had rolled in (:func:`_press_rut`): a 0.15 s
    warm-up alone covers ~2 cm, far less than the contact length, and the wheel
    would still be sinking into its rut when the record starts.
    """
    r, mass, dt = testbed.radius, testbed.mass, grid.dt
    gz = testbed.gravity * scen.gravity_direction[:, 2]
    hold = scen.unsettled
    v_start = scen.omega_start * r * (1 - scen.initial_slip)
    warm_vx = np.where(hold | (not settings.rolling_warmup), 0.0, v_start)
    warm_omega = np.where(hold | (not settings.rolling_warmup), 0.0, scen.omega_start)
    x = testbed.start_x - warm_vx * settings.settle_time
    z_hold = _touching_height(grid.level0, x, testbed)
    z = np.where(hold, z_hold, z_hold - _rolling_sinkage(scen, testbed))
    _press_rut(grid, scen, testbed, x, z, z_hold)
    vz = np.zeros(len(scen))
    for step in range(int(round(settings.settle_time / dt))):
        erosion = step % settings.substeps == settings.substeps - 1
        force, _ = grid.substep(x, z, warm_vx, vz, warm_omega, erosion=erosion)
        vz = vz + dt * (force[:, 2] / mass + gz)
        x, z = x + dt * warm_vx, z + dt * vz
        z = np.where(hold, z_hold, z)
        vz = np.where(hold, 0.0, vz)
    return x, z, v_start.copy(), vz


def simulate_scm(
    scen: Scenarios,
    n_steps: int,
    *,
    testbed: Testbed = TESTBED,
    settings: ScmSettings = SCM,
) -> Trajectories:
    """Integrate a batch of SCM-like runs and record ``n_steps`` rows and height maps each.

    After the warm-up (:func:`_warm_up`), each output interval is ``substeps``
    substeps of :meth:`_ScmGrid.substep` and semi-implicit Euler steps of the
    carriage; the first substep's state, force and surface are recorded.
    """
    n_runs = len(scen)
    mass, g = testbed.mass, testbed.gravity
    dt = testbed.dt_out / settings.substeps
    duration = (n_steps - 1) * testbed.dt_out
    g_hat = scen.gravity_direction
    gx, gz = g * g_hat[:, 0], g * g_hat[:, 2]
    grid = _ScmGrid(scen, testbed, settings, dt)
    x, z, vx, vz = _warm_up(grid, scen, testbed, settings)
    rec = {k: np.empty((n_runs, n_steps)) for k in ("x", "z", "vx", "vz", "w")}
    force_rec = np.empty((n_runs, n_steps, 3))
    torque_rec = np.empty((n_runs, n_steps, 3))
    maps = np.empty((n_runs, n_steps, HEIGHT_MAP_SIZE), dtype=np.float32)
    for k in range(n_steps):
        for sub in range(settings.substeps):
            t = k * testbed.dt_out + sub * dt
            omega = scen.omega(t, duration)
            # Slopes relax once per output interval: the repose limit is
            # reached either way, at a quarter of the cost.
            force, torque = grid.substep(x, z, vx, vz, omega, erosion=sub == settings.substeps - 1)
            if sub == 0:
                force_rec[:, k], torque_rec[:, k] = force, torque
                for key, val in zip(
                    ("x", "z", "vx", "vz", "w"), (x, z, vx, vz, omega), strict=True
                ):
                    rec[key][:, k] = val
                maps[:, k] = grid.height_maps(x)
                if k == n_steps - 1:
                    break
            vx = vx + dt * (force[:, 0] / mass + gx)
            vz = vz + dt * (force[:, 2] / mass + gz)
            x, z = x + dt * vx, z + dt * vz
    return Trajectories.from_record(force_rec, torque_rec, rec, height_maps=maps)
