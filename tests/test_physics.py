"""Vehicle, current, navigation and world physics against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sparus_gym.config import CurrentConfig, NavigationConfig, VehicleConfig, make_config
from sparus_gym.envs.observation import NAV_FIELDS
from sparus_gym.envs.sparus_msis import SparusMSISEnv
from sparus_gym.maps import Circle, Current, Goal, Map, Start
from sparus_gym.sim.current import OceanCurrent
from sparus_gym.sim.navigation import CurrentEstimator, DeadReckoning
from sparus_gym.sim.vehicle import SparusII


def run_vehicle(surge: float, yaw: float, seconds: float = 60.0, dt: float = 0.1) -> SparusII:
    v = SparusII(VehicleConfig())
    u_ref, r_ref = v.setpoints(np.array([surge]), np.array([yaw]))
    for _ in range(round(seconds / dt)):
        v.step(dt, u_ref, r_ref, v.u, v.r)
    return v


@pytest.mark.parametrize("action, speed", [(0.5, 0.5), (1.0, 1.0), (-1.0, -0.2)])
def test_constant_surge_settles_at_the_requested_speed(action, speed):
    v = run_vehicle(action, 0.0)
    assert v.u == pytest.approx(speed, abs=0.005)
    assert v.v == pytest.approx(0.0, abs=1e-9) and v.r == pytest.approx(0.0, abs=1e-9)


def test_surge_response_shows_acceleration_limits():
    # Two thrusters give at most 60 N against a 54.1 kg surge mass, with a 0.8 s lag: from rest the
    # speed after 1 s can be at most 60 / 54.1 * (1 - 0.8 * (1 - exp(-1 / 0.8))) ≈ 0.35 m/s.
    v = SparusII(VehicleConfig())
    for _ in range(10):
        v.step(0.1, np.array([1.0]), np.array([0.0]), v.u, v.r)
    bound = 60 / 54.1 * (1 - 0.8 * (1 - math.exp(-1 / 0.8)))
    assert 0.05 < v.u <= bound


def test_set_points_beyond_the_top_speed_are_rejected():
    # Two thrusters hold 2 * 30 N = 3 u + 36.4 u² at u = 1.2433 m/s.
    VehicleConfig(max_surge=1.24)
    with pytest.raises(ValueError, match=r"exceeds the top speed 1\.24 m/s"):
        VehicleConfig(max_surge=1.25)


@pytest.mark.parametrize("surge, yaw, rate", [(0.5, 0.6, 0.3), (0.4, -1.0, -0.5), (0.2, 0.4, 0.2)])
def test_yaw_rate_request_turns_at_that_rate(surge, yaw, rate):
    v = run_vehicle(surge, yaw)
    assert v.r == pytest.approx(rate, abs=0.005)
    # Turning, the hull slips outwards: the centripetal coupling -m_u u r drives sway.
    assert np.sign(v.v) == -np.sign(rate)


@pytest.mark.parametrize("surge", [0.8, 1.0])
@pytest.mark.parametrize("yaw", [0.2, 0.4, 1.0])
def test_yaw_rate_is_tracked_at_speed_by_giving_up_surge(surge, yaw):
    # Turning at speed, the stern housings' cross-flow drag asks for more thrust difference than is
    # left at full surge: the allocation gives up surge, and the yaw loop must still reach its set-point.
    v = run_vehicle(surge, yaw)
    assert v.r == pytest.approx(0.5 * yaw, rel=0.05)
    assert v.u < surge - 0.03


def test_an_unreachable_turn_does_not_wind_up_the_yaw_loop():
    # At zero surge 0.5 rad/s is beyond the reverse thrust (see below). However long it was asked for,
    # the turn that follows it is the same: nothing accumulates while the request cannot be met.
    rates = []
    for seconds in (60.0, 180.0):
        v = run_vehicle(0.0, 1.0, seconds)
        trace = []
        for _ in range(200):
            v.step(0.1, np.array([0.0]), np.array([0.2]), v.u, v.r)
            trace.append(float(v.r[0]))
        rates.append(trace)
    assert rates[0] == pytest.approx(rates[1], abs=1e-3)
    assert rates[0][-1] == pytest.approx(0.2, abs=0.002)


def test_turn_in_place_is_limited_by_reverse_thrust():
    # At zero surge both thrusters give ±12.6 N (reverse limit): N = 0.17 * 25.2 = 4.28 N m against
    # 3 r + 19 r² plus the stern housings' drag, so the rate stays below 0.40 rad/s.
    v = run_vehicle(0.0, 1.0)
    assert 0.3 < v.r < 0.402
    assert abs(v.u) < 0.05


def make_env(obstacles=(), flow=None, **overrides) -> SparusMSISEnv:
    world = Map(
        name="test",
        size=(200.0, 100.0),
        altitude=4.0,
        start=Start(20.0, 50.0, 0.0),
        goal=Goal(190.0, 50.0, 2.0),
        obstacles=tuple(obstacles),
        current=flow,
    )
    env = SparusMSISEnv(navigation={"drift": 0.0, "velocity_noise": 0.0}, **overrides)
    env.reset(seed=0, options={"map": world})
    return env


def test_cross_current_makes_the_vehicle_drift_sideways():
    env = make_env(flow=Current(0.3, math.pi / 2), current={"speed_sigma": 0.0, "direction_sigma": 0.0})
    for _ in range(60):  # 30 s heading +x at 0.5 m/s with a 0.3 m/s current towards +y
        env.step(np.array([0.5, 0.0]))
    x, y, yaw = env.sim.world.pose(0)
    # Unactuated sway: the hull is carried with the water at 0.3 m/s towards +y (about 9 m in 30 s),
    # while the yaw controller holds the heading.
    assert y - 50.0 == pytest.approx(0.3 * 30, rel=0.1)
    assert abs(math.remainder(yaw, 2 * math.pi)) < 0.05
    assert x - 20.0 > 10.0


def test_no_current_no_drift():
    env = make_env(flow=Current(0.0, 0.0), current={"speed_sigma": 0.0})
    for _ in range(40):
        env.step(np.array([1.0, 0.0]))
    x, y, _ = env.sim.world.pose(0)
    assert y == pytest.approx(50.0, abs=1e-6)
    assert x > 35.0


def test_full_speed_into_a_thin_column_collides_and_never_passes_through():
    # 0.5 m column on the track; full surge plus the strongest current pushing the same way.
    column = Circle(40.0, 50.0, 0.25, 10.0)
    env = make_env([column], flow=Current(0.8, 0.0), current={"speed_sigma": 0.0, "direction_sigma": 0.0})
    for _ in range(200):
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
        x = env.sim.world.pose(0)[0]
        assert x < 40.0, "the hull's centre got past the column"
        if terminated:
            break
    assert info["collision"] and not info["is_success"]
    assert info["reward_collision"] == -50.0 and info["reward_out_of_bounds"] == 0.0


def test_low_rock_is_not_collidable():
    rock = Circle(40.0, 50.0, 1.0, 2.0)  # 2 m tall under a vehicle at 4 m altitude
    env = make_env([rock], flow=Current(0.0, 0.0), current={"speed_sigma": 0.0})
    for _ in range(80):
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
        assert not terminated
    assert env.sim.world.pose(0)[0] > 45.0 and not info["collision"]


def test_gauss_markov_current_is_stationary():
    rng = np.random.default_rng(1)
    cfg = CurrentConfig(speed_sigma=0.05, direction_sigma=10.0, time_constant=20.0)
    current = OceanCurrent(cfg)
    current.reset(0, 0.3, 0.0, rng)
    speeds = []
    for n in rng.standard_normal((20000, 2)):
        current.advance(1.0, n[:1], n[1:])
        speeds.append(current.speed[0])
    assert np.mean(speeds) == pytest.approx(0.3, abs=0.01)
    assert np.std(speeds) == pytest.approx(0.05, rel=0.15)


def test_dead_reckoning_drift_is_about_one_percent_of_distance():
    errors = []
    for seed in range(200):
        rng = np.random.default_rng(seed)
        nav = DeadReckoning(NavigationConfig(drift=0.01, velocity_noise=0.0))
        nav.reset(0, (0.0, 0.0, 0.0), rng)
        zero, one = np.zeros(1), np.ones(1)
        for _ in range(1000):  # 100 m straight at 1 m/s
            nav.update(0.1, zero, zero, one, zero, zero, zero, zero)
        errors.append(math.hypot(nav.x[0] - 100.0, nav.y[0]))
    assert np.sqrt(np.mean(np.square(errors))) == pytest.approx(1.0, rel=0.2)


def test_zero_drift_navigation_is_exact():
    env = make_env(flow=Current(0.2, 1.0))
    for _ in range(40):
        env.step(np.array([0.7, 0.3]))
    assert env.sim.nav.pose(0) == pytest.approx(env.sim.world.pose(0), abs=1e-9)


def test_physics_period_must_divide_control_period():
    with pytest.raises(ValueError, match="whole multiple"):
        make_config(control_period=0.5, physics_period=0.3)


@pytest.mark.parametrize("speed", [0.5, 1.0])
def test_heading_holds_against_a_yaw_disturbance_at_speed(speed):
    # The Munk moment (m_v - m_u) u v destabilises a finless hull; the yaw loop must win at full speed.
    v = run_vehicle(speed, 0.0)
    v.r[:] = -0.08
    for _ in range(100):  # 10 s
        v.step(0.1, np.array([speed]), np.array([0.0]), v.u, v.r)
    assert abs(v.r) < 0.01 and v.u == pytest.approx(speed, abs=0.02)


def test_the_current_estimate_from_sway_at_two_headings_is_the_current():
    est = CurrentEstimator(1, period=0.5, time_constant=1e12, turn_rate=0.1)  # no forgetting to speak of
    current = np.array([0.2, -0.3])
    zero = np.zeros(1)
    for _ in range(20):  # heading +x: the sway over ground is the current's y component
        est.update(zero, np.array([current[1]]), zero)
    # One heading observes the component across it; the ridge keeps the other at zero.
    assert est.current[0] == pytest.approx([0.0, -0.3 * 20 / (20 + 1e-3)], abs=1e-9)
    for _ in range(20):  # heading +y: to port is -x, so the sway is -c_x
        est.update(np.array([math.pi / 2]), np.array([-current[0]]), zero)
    assert est.current[0] == pytest.approx(current * 20 / (20 + 1e-3), abs=1e-9)


def test_the_current_estimate_leaves_out_turns_and_forgets_old_readings():
    f = math.exp(-0.5 / 10.0)
    est = CurrentEstimator(2, period=0.5, time_constant=10.0, turn_rate=0.1)
    zero = np.zeros(2)
    for sway in [0.1] * 20 + [0.3] * 20:
        est.update(zero, np.full(2, sway), zero)
    est.update(zero, np.full(2, 5.0), np.array([0.1, -0.2]))  # turning: the sideslip is no reading of the current
    old = sum(f ** k for k in range(21, 41))  # each reading weighs f^age, one more step of age after the turn
    new = sum(f ** k for k in range(1, 21))
    assert est.current[:, 1] == pytest.approx((0.1 * old + 0.3 * new) / (old + new + 1e-3), rel=1e-9)
    est.reset(0)
    est.update(zero, np.full(2, 0.4), zero, live=np.array([True, False]))
    assert est.current[0, 1] == pytest.approx(0.4 / (1 + 1e-3))
    assert est.current[1, 1] == pytest.approx((0.1 * old + 0.3 * new) / (old + new + 1e-3), rel=1e-9)


def test_the_costmap_drift_mode_observes_the_current_in_the_body_frame():
    env = make_env(flow=Current(0.3, math.pi / 2), current={"speed_sigma": 0.0, "direction_sigma": 0.0},
                   obs_mode="costmap-drift")
    drift = slice(len(NAV_FIELDS), len(NAV_FIELDS) + 2)
    for _ in range(60):  # 30 s heading +x, the water flowing to port at 0.3 m/s
        obs, *_ = env.step(np.array([0.5, 0.0]))
    assert obs["nav"][drift] == pytest.approx([0.0, 0.3], abs=0.02)  # along: not yet observed
    while abs(math.remainder(env.sim.world.pose(0)[2] - math.pi / 2, 2 * math.pi)) > 0.1:
        env.step(np.array([0.3, 1.0]))
    for _ in range(60):  # 30 s heading about +y (the turn overshoots): the water flows from astern to ahead
        obs, *_ = env.step(np.array([0.5, 0.0]))
    yaw = env.sim.world.pose(0)[2]
    assert obs["nav"][drift] == pytest.approx([0.3 * math.sin(yaw), 0.3 * math.cos(yaw)], abs=0.02)


def test_the_dwa_estimates_the_current_the_costmap_drift_mode_observes():
    from sparus_gym.baselines import make_baseline

    dwa = make_baseline("dwa")
    envs = [SparusMSISEnv(map="currents", obs_mode=mode) for mode in ("dict", "costmap-drift")]
    obs, _ = envs[0].reset(seed=4)
    drift_obs, _ = envs[1].reset(seed=4)
    for _ in range(40):
        action = dwa.predict(obs)[0]
        obs, *_ = envs[0].step(action)
        drift_obs, *_ = envs[1].step(action)
    dwa.predict(obs)  # the DWA takes its reading of the last step as it decides on it
    yaw = envs[1].sim.nav.yaw[0]
    body = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]]) @ dwa.current
    assert np.abs(body).max() > 0.1  # a current was seen
    assert drift_obs["nav"][len(NAV_FIELDS):] == pytest.approx(body / envs[1].config.vehicle.max_surge, abs=1e-4)


@pytest.mark.parametrize("clockwise", [False, True])
def test_the_veer_turns_the_mean_direction_at_its_rate(clockwise):
    # 6 deg/min for 150 s: the mean direction ends 15 deg from where it began, on the drawn side, and
    # the flow (no variation) points along it.
    current = OceanCurrent(CurrentConfig(veer_rate=6.0, speed_sigma=0.0, direction_sigma=0.0))
    current.reset(0, 0.3, 1.0, np.random.default_rng(0), clockwise=clockwise)
    zero = np.zeros(1)
    for _ in range(300):
        vx, vy = current.advance(0.5, zero, zero)
    turned = math.radians(15.0) * (-1 if clockwise else 1)
    assert current.mean_direction[0] == pytest.approx(1.0 + turned, abs=1e-12)
    assert math.atan2(vy[0], vx[0]) == pytest.approx(1.0 + turned, abs=1e-12)
    assert math.hypot(vx[0], vy[0]) == pytest.approx(0.3, abs=1e-12)


def test_each_episode_draws_the_veers_sense():
    env = SparusMSISEnv(current={"veer_rate": 10.0})
    senses = []
    for seed in range(40):
        env.reset(seed=seed)
        senses.append(np.sign(env.sim.current.veer[0]))
    assert set(senses) == {-1.0, 1.0} and 10 <= senses.count(1.0) <= 30
    assert abs(env.sim.current.veer[0]) == pytest.approx(math.radians(10.0) / 60)


def test_dvl_dropouts_take_the_configured_share_of_time_and_last_as_long_as_configured():
    # 400 vehicles for 300 s of 0.1 s readings, started from the stationary share: the time without
    # lock is 20 % within 1 point, and a dropout lasts 5 s (5.06 s at 0.1 s readings) within 5 %.
    n, f, length, dt = 400, 0.2, 5.0, 0.1
    rng = np.random.default_rng(7)
    nav = DeadReckoning(NavigationConfig(dropout_fraction=f, dropout_length=length), n, period=dt)
    for row in range(n):
        nav.reset(row, (0.0, 0.0, 0.0), rng, lock=bool(rng.random() >= f))
    unlocked = ends = 0
    for _ in range(3000):
        before = nav.lock.copy()
        nav.step_locks(rng.random(n))
        unlocked += int((~nav.lock).sum())
        ends += int((~before & nav.lock).sum())
    assert unlocked / (n * 3000) == pytest.approx(f, abs=0.01)
    settle = -math.expm1(-dt / ((1 - f) * length))
    assert dt / ((1 - f) * settle) == pytest.approx(5.06, abs=0.005)  # the sampled process's mean length
    assert unlocked * dt / ends == pytest.approx(5.06, rel=0.05)


def test_during_a_dropout_the_estimate_integrates_the_held_velocity():
    nav = DeadReckoning(NavigationConfig(drift=0.0, velocity_noise=0.0, dropout_fraction=0.1))
    nav.reset(0, (0.0, 0.0, 0.0), np.random.default_rng(0))
    one, zero = np.ones(1), np.zeros(1)
    for _ in range(10):  # 1 m/s ahead, locked: 1 m
        nav.update(0.1, zero, zero, one, zero, zero, zero, zero)
    assert (nav.x[0], nav.y[0], nav.u[0]) == pytest.approx((1.0, 0.0, 1.0))
    nav.lock[0] = False
    # Without lock the vehicle really goes 0.3 m/s sideways while it turns a quarter circle in 2 s; the
    # navigator keeps its last reading, 1 m/s ahead, and turns it with the AHRS heading.
    x, y = 1.0, 0.0
    for k in range(20):
        yaw = np.array([k * math.pi / 40]), np.array([(k + 1) * math.pi / 40])
        nav.update(0.1, yaw[0], yaw[1], zero, np.full(1, 0.3), np.full(1, math.pi / 4), zero, zero)
        x, y = x + math.cos(yaw[0][0]) * 0.1, y + math.sin(yaw[0][0]) * 0.1
    assert (nav.x[0], nav.y[0]) == pytest.approx((x, y), abs=1e-12)
    assert (nav.u[0], nav.v[0], nav.r[0]) == pytest.approx((1.0, 0.0, math.pi / 4))  # the gyro still reads
    nav.lock[0] = True
    nav.update(0.1, np.zeros(1), np.zeros(1), zero, np.full(1, 0.3), zero, zero, zero)
    assert (nav.u[0], nav.v[0]) == pytest.approx((0.0, 0.3))  # locked again, the DVL reads the truth


def test_the_env_reports_the_dvls_lock_and_its_estimate_drifts_without_it():
    navigation = {"drift": 0.0, "velocity_noise": 0.0, "dropout_fraction": 0.5, "dropout_length": 3.0}
    env = SparusMSISEnv(obs_mode="dict", current={"speed_sigma": 0.0}, navigation=navigation)
    env.reset(seed=0, options={"map": Map(name="open", size=(200.0, 100.0), altitude=4.0, start=Start(20.0, 50.0, 0.0),
                                          goal=Goal(190.0, 50.0, 2.0), obstacles=(), current=Current(0.0, 0.0))})
    locks, errors = [], []
    for k in range(160):  # 80 s, turning now and then: a held reading puts the estimate off
        obs, _, terminated, _, info = env.step(np.array([0.6, 0.4 if k % 20 < 5 else 0.0]))
        assert obs["dvl_lock"][0] == float(info["dvl_lock"]) and not terminated
        locks.append(info["dvl_lock"])
        errors.append(math.dist(info["pose"][:2], info["pose_est"][:2]))
    assert 0.25 < np.mean(locks) < 0.75
    assert errors[-1] > 0.1  # exact navigation but for the dropouts
