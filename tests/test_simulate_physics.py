"""Physical behaviour of the embedded simulator (docs/simulator.md sections 1 and 3)."""

import numpy as np
import pytest

from wheelgp.simulate.scenario import NOMINAL_SOIL, TESTBED, Testbed, controlled_scenarios
from wheelgp.simulate.scm import simulate_scm
from wheelgp.simulate.terra import simulate_terra
from wheelgp.simulate.wong_reece import traction_ratio

R = TESTBED.radius
OMEGA = 1.0  # rad/s, i.e. 0.125 m/s rim speed


def steady_slip(traj, tail=30):
    """Slip (omega r - v) / (omega r) over the last ``tail`` rows."""
    v = traj.velocity_x[:, -tail:].mean(axis=1)
    return (OMEGA * R - v) / (OMEGA * R)


@pytest.fixture(scope="module")
def terra_slopes():
    # 1 s: the slip-history lag makes the first ~0.5 s a damped transient
    slopes = [-10.0, 0.0, 5.0, 10.0, 15.0, 27.0]
    return slopes, simulate_terra(controlled_scenarios(slopes, OMEGA), 301)


@pytest.fixture(scope="module")
def scm_slopes():
    # 1 s: the grid's shear memory spans the contact transit (~0.5 s), and the
    # slip settles only after that
    slopes = [0.0, 8.0, 14.0, 26.0]
    return slopes, simulate_scm(controlled_scenarios(slopes, OMEGA, initial_slip=0.1), 301)


def test_terra_steady_slip_grows_with_slope(terra_slopes):
    slopes, traj = terra_slopes
    slip = steady_slip(traj, tail=150)[:-1]
    assert np.all(np.diff(slip) > 0.05), slip
    assert slip[0] < 0  # down a 10 deg slope gravity beats compaction resistance: skid
    assert 0 < slip[2] < 0.3  # a gentle climb needs modest slip


def test_recorded_force_is_what_moves_the_carriage(terra_slopes):
    """Newton along the slope: M dv/dt = F_x + M g g_x, over the last 30 rows."""
    slopes, traj = terra_slopes
    tail = slice(-31, None)
    fx = traj.force[:, tail, 0][:, :-1].mean(axis=1)
    dv = traj.velocity_x[:, -1] - traj.velocity_x[:, -31]
    gravity_x = -TESTBED.gravity * np.sin(np.deg2rad(slopes))
    accel = dv / (30 * TESTBED.dt_out)
    np.testing.assert_allclose(TESTBED.mass * accel, fx + TESTBED.mass * gravity_x, atol=0.3)
    # averaged over the settled half, the pull is what the slope demands, M g sin(slope)
    pull = traj.force[:3, 150:, 0].mean(axis=1)
    np.testing.assert_allclose(pull, TESTBED.mass * -gravity_x[:3], atol=0.5)


def test_terra_wheel_fails_past_friction_limit(terra_slopes):
    """On 27 deg the wheel cannot climb: it spins at full slip and digs itself in."""
    _, traj = terra_slopes
    assert steady_slip(traj, tail=150)[-1] > 0.9
    assert traj.velocity_x[-1, -1] < 0.02
    sinking = traj.z[-1, 150] - traj.z[-1, -1]
    rolling = traj.z[1, 150] - traj.z[1, -1]
    assert sinking > 1e-3 > abs(rolling)


def test_scm_steady_slip_grows_with_slope(scm_slopes):
    _, traj = scm_slopes
    slip = steady_slip(traj, tail=150)
    assert np.all(np.diff(slip) > 0.03), slip
    assert slip[-1] > 0.9  # 26 deg: past the friction limit the wheel spins in place
    assert 0 < slip[0] < 0.1


def test_drawbar_pull_grows_with_slip():
    slip = np.linspace(-0.8, 1.0, 37)
    for entry_angle in (0.2, 0.35, 0.6):
        rho = traction_ratio(
            entry_angle, slip, radius=R, width=TESTBED.width, stiffening=6.0, **NOMINAL_SOIL
        )
        # monotonic up to saturation near full slip
        assert np.all(np.diff(rho) > -1e-3), (entry_angle, rho)
        assert rho[-1] - rho[16] > 0.25
        # a free-rolling wheel has to overcome compaction resistance
        assert rho[16] < 0


def test_drawbar_pull_bounded_by_soil_friction():
    rho = traction_ratio(0.35, 1.0, radius=R, width=TESTBED.width, stiffening=6.0, **NOMINAL_SOIL)
    assert 0 < rho < np.tan(NOMINAL_SOIL["friction_angle"])


@pytest.mark.parametrize("simulate", [simulate_terra, simulate_scm], ids=["terra", "scm"])
def test_sinkage_grows_with_load_and_softer_soil(simulate):
    soft = {"k_phi": NOMINAL_SOIL["k_phi"] / 2}
    scen = controlled_scenarios(
        [0.0, 0.0], 0.0, soil={"k_phi": [NOMINAL_SOIL["k_phi"], soft["k_phi"]]}
    )
    light = simulate(scen, 31)
    heavy = simulate(scen, 31, testbed=Testbed(mass=1.5 * TESTBED.mass))
    sinkage_light = R - light.z[:, -1]
    sinkage_heavy = R - heavy.z[:, -1]
    assert np.all(sinkage_light > 2e-3)
    assert np.all(sinkage_heavy > sinkage_light * 1.15)
    assert sinkage_light[1] > sinkage_light[0] * 1.2


def test_scm_leaves_a_rut_behind_the_wheel():
    traj = simulate_scm(controlled_scenarios([0.0], OMEGA), 121)
    surface = traj.height_maps[0, -1].reshape(64, 64)
    under = slice(14, 50)  # columns inside the 10 cm wheel width
    behind = surface[:12, under].mean()
    ahead = surface[-3:, under].mean()  # 7 cm ahead: just beyond the contact front
    assert behind < -0.01  # a centimetre-deep rut
    assert ahead > -1e-3  # undisturbed (or bulldozed up) soil ahead


def test_scm_bulldozes_soil_into_a_rim():
    traj = simulate_scm(controlled_scenarios([0.0], OMEGA), 61)
    surface = traj.height_maps[0, -1].reshape(64, 64)
    assert surface.max() > 1e-3  # soil pushed above the flat initial level


def test_terra_torque_is_force_at_contact_point(terra_slopes):
    _, traj = terra_slopes
    np.testing.assert_array_equal(traj.torque[..., 1], -R * traj.force[..., 0])
    np.testing.assert_array_equal(traj.torque[..., 0], R * traj.force[..., 1])
    assert not np.any(traj.torque[..., 2])


def test_scm_torque_carries_rolling_resistance(scm_slopes):
    """Distributed contact: torque_y = -r x total shear, which exceeds the net F_x."""
    _, traj = scm_slopes
    flat_fx = traj.force[0, -30:, 0].mean()
    flat_ty = traj.torque[0, -30:, 1].mean()
    assert abs(flat_fx) < 1.0
    assert flat_ty < -0.3  # the motor works against compaction even on the flat
