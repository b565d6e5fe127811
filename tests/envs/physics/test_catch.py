"""The catch on the platform (issue 12): skid pads, friction, latch, ground, every load."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from envs.landing import LandingTask
from envs.physics import LauncherSim, Phase, load_params, rest_state, uav_flight_state
from envs.physics import quantities as qty
from envs.physics.prediction import platform_altitude_m

with warnings.catch_warnings():
    warnings.simplefilter("ignore", UserWarning)
    FLIGHT = load_params("gabriel-flight")


def on_the_platform(sink=0.5, along=0.0, lateral=0.0, params=FLIGHT, over=None, n=1):
    """The UAV's skids 1 mm above the platform of a resting cart, level, falling at ``sink``."""
    sim = LauncherSim(params, n, over or {}, contact_model="platform")
    y = rest_state(sim.model, 0.0, loaded=False)
    plane = float(np.ravel(platform_altitude_m(sim.model))[0])
    uav = uav_flight_state(1.0, 1.0, 0.0, 0.0, 0.0, lateral)
    uav[2] = -(plane + 0.001) - params.uav.skid_points_m[0][2]
    uav[7], uav[8], uav[9] = along, 0.0, sink
    y[13:] = np.broadcast_to(uav.reshape(13, 1), (13, n))
    sim.set_state(y, Phase.FREE)
    return sim, plane


@pytest.mark.slow
def test_a_uav_set_down_at_half_a_metre_a_second_rests_level():
    sim, plane = on_the_platform(0.5)
    tilt, low = [], []
    for _ in range(500):  # 10 s
        sim.step(0.0, None, substeps=10)
        tilt.append(qty.uav_tilt_rad(sim.state)[0])
        low.append(-sim.state[15, 0] - plane)  # CoM height above the platform plane
    assert sim.phase[0] == Phase.CAPTURED and sim.modes.latched[0]
    assert max(tilt) < np.radians(5.0)
    assert min(low) > 0.0
    # at rest on its pads, held down by the latch: the pads compressed by the UAV's weight
    # (1.5 mm under their 1e4 N/m) or a little more (the latch's hold)
    assert 0.04 - 5 * 14.715 / 1e4 < low[-1] < 0.04 - 14.715 / 1e4 + 2e-4


def test_the_first_normal_force_peak_is_sqrt_k_m_v():
    k = 4 * FLIGHT.reaction.platform_stiffness_Npm
    for v in (0.5, 0.8):
        sim, _ = on_the_platform(v)
        sim.step(0.0, None, substeps=60)  # 0.12 s: the first compression
        peak = sim.events.peak_reaction_force_N[0]
        assert peak == pytest.approx(np.sqrt(k * FLIGHT.uav.mass_kg) * v, rel=0.10)
        assert np.isnan(sim.events.box_contact_time_s[0])


def test_no_force_jump_at_first_contact():
    sim, _ = on_the_platform(0.5)
    forces = []
    for _ in range(20):
        sim.step(0.0, None, substeps=1)
        forces.append(np.linalg.norm(qty_reaction(sim)))
    f = np.array(forces)
    first = np.flatnonzero(f > 0)[0]
    # Hunt-Crossley: the force grows from zero with the penetration (no damper kick)
    assert f[first] < 0.15 * f.max() and np.all(np.diff(f[: first + 4]) >= 0)


def qty_reaction(sim):
    from envs.recording import reaction_force_f

    return reaction_force_f(sim)[:, 0]


def slide_on_a_held_cart(along, steps=500):
    """Set down with ``along`` m/s of mismatch on a cart its motor holds at rest (1 s)."""
    sim, _ = on_the_platform(0.3, along=along)
    x0, slide, tilt = None, 0.0, 0.0
    for _ in range(steps):
        sim.step(-300.0 * sim.state[7, 0], None, substeps=1)  # the speed loop holds 0 m/s
        com = qty.uav_com_in_cart_s(sim.state, sim.model)
        x0 = com[0][0] if x0 is None else x0
        slide = max(slide, abs(com[0][0] - x0))
        tilt = max(tilt, qty.uav_tilt_rad(sim.state)[0])
    return sim, slide, tilt


def test_a_one_metre_per_second_mismatch_slides_less_than_15_cm():
    # friction alone would stop it in v^2 / (2 mu g) = 0.10 m; the latch closes below 0.3 m/s
    sim, slide, tilt = slide_on_a_held_cart(1.0)
    assert sim.modes.latched[0] and 0.03 < slide < 0.15 and tilt < 0.2
    assert abs(sim.state[7, 0]) < 1e-3  # the cart held


def test_a_uav_that_overruns_the_platform_tips_off_its_edge_unlatched():
    # 1.5 m/s: 0.23 m to stop by friction, more than the 0.25 m platform half-length less
    # the front skids' lead: the nose goes over the front edge. The latch must not close on
    # a UAV tipped over the edge (its tilt limit), however slow it has become.
    sim, slide, tilt = slide_on_a_held_cart(1.5)
    assert slide > 0.2 and tilt > sim.model.latch_tilt
    assert not sim.modes.latched[0] and np.isnan(sim.events.latch_time_s[0])


def test_a_uav_beside_the_platform_falls_to_the_ground_and_crashes():
    sim, plane = on_the_platform(1.0, lateral=0.6)
    for _ in range(150):
        sim.step(0.0, None, substeps=10)
    ev = sim.events
    assert np.isfinite(ev.miss_time_s[0]) and np.isnan(ev.touchdown_time_s[0])
    assert np.isfinite(ev.crash_time_s[0]) and sim.phase[0] == Phase.CRASHED
    # it lies on the ground: its lowest point there, no further fall
    low = qty.uav_lowest_point_z_f(sim.state, sim.model)[0]
    assert low == pytest.approx(FLIGHT.environment.ground_depth_m, abs=0.05)
    z = sim.state[15, 0]
    sim.step(0.0, None, substeps=100)
    assert sim.state[15, 0] == z


def test_momentum_is_conserved_through_contact_and_latch():
    # no gravity, no track forces (the cart floats 10 m above the rails), no aerodynamics:
    # only the pads, their friction and the latch act between the two bodies
    over = {"environment.gravity_mps2": 0.0, "motor.vertical_stiffness_Npm": 0.0,
            "levitation.lateral_stiffness_per_box_Npm": 0.0,
            "levitation.pitch_stiffness_Nmprad": 0.0, "levitation.roll_stiffness_Nmprad": 0.0,
            "levitation.damping_Nspm": 0.0, "levitation.meissner_force_N": 1e-9,
            "cart.drag_area_m2": 0.0, "aero.lift_coefficient_0": 0.0,
            "aero.lift_slope_prad": 0.0, "aero.drag_coefficient_0": 0.0,
            "aero.induced_drag_factor": 0.0, "aero.pitch_moment_slope_prad": 0.0,
            "aero.pitch_damping": 0.0, "aero.side_force_slope_prad": 0.0,
            "aero.roll_moment_slope_prad": 0.0, "aero.roll_damping": 0.0,
            "aero.yaw_moment_slope_prad": 0.0, "aero.yaw_damping": 0.0}
    sim, _ = on_the_platform(0.2, along=0.2, over=over)
    sim.state[21, 0] = 0.1  # and sliding across
    sim.state[[2, 15], 0] -= 10.0
    p = FLIGHT

    def momentum():
        return p.cart.mass_kg * sim.state[7:10, 0] + p.uav.mass_kg * sim.state[20:23, 0]

    p0 = momentum()
    sim.step(0.0, None, substeps=1000)
    assert sim.modes.latched[0] and sim.events.peak_reaction_force_N[0] > 10.0
    assert np.allclose(momentum(), p0, rtol=0, atol=1e-9 * np.abs(p0).max())
    assert not np.allclose(sim.state[20:23, 0], [0.2, 0.1, 0.2], atol=1e-3)  # exchanged


def test_a_hard_landing_strikes_the_boxes_and_counts_their_load():
    sim, _ = on_the_platform(2.5)
    sim.step(0.0, None, substeps=100)
    ev = sim.events
    assert np.isfinite(ev.box_contact_time_s[0]) and ev.peak_box_force_N[0] > 100.0
    soft, _ = on_the_platform(0.5)
    soft.step(0.0, None, substeps=100)
    assert soft.events.peak_box_force_N[0] == 0.0


def test_the_papers_point_contact_stays_selectable():
    a = LauncherSim(FLIGHT, 1)
    b = LauncherSim(FLIGHT, 1, contact_model="platform")
    assert a.contact_model == "point" and not a.modes.platform and b.modes.platform
    with pytest.raises(ValueError, match="contact_model = 'net' is not allowed"):
        LauncherSim(FLIGHT, 1, contact_model="net")


def test_landing_v1_catches_latches_and_reports_every_load():
    from agents.policies import make_policy

    t = LandingTask(3, "nominal", version="v1")
    assert t.cfg.contact == "platform"
    pol = make_policy("intercept", t, t.env_id)
    obs = t.reset(np.arange(3), [0, 1, 2], None)
    pol.reset(np.arange(3), t.reset_info(np.arange(3)))
    done = np.zeros(3, dtype=bool)
    for _ in range(1500):
        a, _ = pol.predict(obs)
        obs, _, term, trunc, _ = t.step(a)
        done |= term | trunc
        if done.all():
            break
    m = t.episode_metrics(np.arange(3))
    assert np.all(m["success"]) and np.all(m["latched"]) and not np.any(m["crashed"])
    assert not np.any(m["box_strike"]) and np.all(m["peak_box_force_N"] == 0.0)
    assert np.all(m["slide_m"] < 0.05) and np.all(m["max_tilt_after_touchdown_rad"] < 0.2)
    assert np.all((m["peak_reaction_force_N"] > 20.0) & (m["peak_reaction_force_N"] < 80.0))
    assert np.all(np.abs(t.sim.state[7]) < t.cfg.success_speed_mps)  # at rest


def test_a_uav_that_falls_off_the_platform_crashes_the_episode():
    t = LandingTask(1, "nominal", version="v1")
    t.reset(np.arange(1), [0], None)
    # put the UAV down beside the cart, off the platform, falling
    y = t.sim.state
    y[13:16, 0] = [y[0, 0], 0.6, y[2, 0] - 0.2]
    y[20:23, 0] = [y[7, 0], 0.0, 1.0]
    t.sim.modes.phase[0] = Phase.CAPTURED  # as if it had come down on the platform
    t.sim.modes.refresh()
    t.sim.armed[0] = False
    t.sim.events.touchdown_time_s[0] = 0.0
    for _ in range(100):
        _, _, term, _, _ = t.step(np.zeros((1, 1)))
        if term[0]:
            break
    m = t.episode_metrics(np.arange(1))
    assert term[0] and m["crashed"][0] and m["failure_reason"][0] == "crashed"
    assert not m["success"][0]


def test_a_skid_under_the_cart_feels_no_platform():
    """A UAV that slid off and is overtaken by the cart passes under the platform, not into it.

    Soak regression (issue 10): a skid 0.3 m below the platform's surface inside its
    footprint got k d = 750 N per pad and the state blew up within 8 ms. The support fades
    out over ``platform_edge_m`` at ``platform_depth_m`` below the surface.
    """
    from envs.physics.dynamics import platform_contact
    from envs.physics.frames import quat_to_matrix, rotate

    sim, plane = on_the_platform(0.0, n=5)
    m, y = sim.model, sim.state.copy()
    depth_max, edge = FLIGHT.reaction.platform_depth_m, FLIGHT.reaction.platform_edge_m
    depths = np.array([0.002, depth_max - edge - 1e-4, depth_max - 0.5 * edge, depth_max, 0.3])
    y[15] = -(plane - depths) - FLIGHT.uav.skid_points_m[0][2]  # every skid at that depth
    r_s, r_b = quat_to_matrix(tuple(y[3:7])), quat_to_matrix(tuple(y[16:20]))
    zero = (np.zeros(5),) * 3
    w_s_f = rotate(r_s, tuple(y[10:13]))
    _, _, _, fn = platform_contact(m, tuple(y[0:3]), zero, r_s, w_s_f, tuple(y[13:16]), zero,
                                   r_b, rotate(r_b, tuple(y[23:26])), np.ones(5))
    k = FLIGHT.reaction.platform_stiffness_Npm
    pad = fn[0]
    assert pad[0] == pytest.approx(k * 0.002, rel=1e-6)  # on the platform: k d
    assert pad[1] == pytest.approx(k * depths[1], rel=1e-6)  # full support to the fade
    assert pad[2] == pytest.approx(0.5 * k * depths[2], rel=1e-6)  # half way through it
    assert pad[3] == 0.0 and pad[4] == 0.0  # under the cart: no platform
