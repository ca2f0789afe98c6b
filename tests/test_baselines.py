"""Scripted baselines: the predictor interface, the costmap, and the DWA stack on open and thesis maps."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from sparus_gym.baselines import BASELINES, make_baseline

from sparus_gym.envs.observation import NAV_FIELDS
from sparus_gym.evaluation.episodes import Target, run_episode
from sparus_gym.maps import Circle, Current, Goal, Map, Polygon, Start, make_polygon
from sparus_gym.planning.costmap import FREE, LETHAL, SHADOW, UNKNOWN, SonarCostmap


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_predictor_interface_single_and_batched(name):
    policy = make_baseline(name)
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode, map="columns")
    obs, info = env.reset(seed=0)
    if hasattr(policy, "use_true_map"):  # dwa-oracle is handed the truth
        policy.use_true_map(env.unwrapped.map, env.unwrapped.config.vehicle.hull_radius)
        policy.use_true_pose(info["pose"])
    action, state = policy.predict(obs, state=None, episode_start=np.ones(1, dtype=bool), deterministic=True)
    assert action.shape == (2,) and action.dtype == np.float32 and state is None
    assert env.action_space.contains(action)  # inside [-1, 1] as given, not after clipping
    batch = {k: np.stack([v, v]) for k, v in obs.items()} if isinstance(obs, dict) else np.stack([obs, obs])
    actions, _ = policy.predict(batch, episode_start=np.array([True, True]))
    assert actions.shape == (2, 2)


@pytest.mark.parametrize("name", sorted(BASELINES))
@pytest.mark.parametrize("family", ["rocks", "columns"])
def test_every_baseline_runs_an_episode_on_both_families(name, family):
    policy = make_baseline(name)
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode, map=family, max_episode_steps=60)
    result = run_episode(policy, env, name, Target("map", family), 0, 1)
    # The outcome agrees with the episode's measures: a timeout runs the full 60 steps and nothing
    # else does (but an episode that ends on its last step); a collision touched; a success arrived.
    assert 0 < result.steps <= 60
    assert (result.outcome == "timeout") <= (result.steps == 60)
    assert (result.outcome == "collision") == (result.min_clearance == 0.0) or result.outcome == "out_of_bounds"
    if result.outcome == "success":
        assert result.path_length >= result.shortest_path * 0.95


def beam(x, y, bearing, free, valid=1.0, detection=None):
    """A beam row that showed open water to ``free`` and detected something there (at ``detection``
    if given; 50 m, the full range, is a beam that detected nothing)."""
    hit = (free if free < 50.0 else 0.0) if detection is None else detection
    return np.array([[x, y, bearing, free, valid, hit]])


def test_costmap_marks_inflates_and_clears():
    costmap = SonarCostmap((0.0, 0.0), (40.0, 20.0), 0.25)
    assert (costmap.state == UNKNOWN).all()
    # A beam along +x from (2, 10) with a detection at 12 m: cells before it free, the cell at it lethal.
    costmap.update(beam(2.0, 10.0, 0.0, 12.0))
    r, c, _ = costmap.cell(np.array([[14.0, 10.0], [8.0, 10.0], [20.0, 10.0]]))
    assert costmap.state[r[0], c[0]] == LETHAL
    assert costmap.state[r[1], c[1]] == FREE
    assert costmap.state[r[2], c[2]] == UNKNOWN  # behind the detection: not seen
    cost = costmap.inflated_cost(inscribed=0.3, inflation_radius=2.0, scaling=3.0)
    assert cost[r[0], c[0]] == 254
    # 1 m from the obstacle cell: 252 exp(-3 (1 - 0.3)) = 30.9 -> 30; beyond the radius 0.
    r1, c1, _ = costmap.cell(np.array([[14.0, 11.0], [14.0, 13.0]]))
    assert cost[r1[0], c1[0]] == math.floor(252 * math.exp(-3.0 * (1.0 - 0.3)))
    assert cost[r1[1], c1[1]] == 0
    version = costmap.version
    # A beam through the lethal cell off its middle (0.075 m from its centre) on its way through a gap
    # does not clear it: a column beside a 0.1 m gap stays.
    costmap.update(beam(2.0, 10.2, 0.0, 50.0))
    assert costmap.state[r[0], c[0]] == LETHAL and costmap.version == version
    # A later ping through its middle sees through the cell (no echo out to the full range): the stale
    # obstacle is cleared and nothing is marked.
    costmap.update(beam(2.0, 10.125, 0.0, 50.0))
    assert costmap.state[r[0], c[0]] == FREE and costmap.version > version
    assert not (costmap.state == LETHAL).any()
    # An invalid (padding) row changes nothing.
    costmap.update(beam(2.0, 10.0, 0.0, 3.0, valid=0.0))
    assert not (costmap.state == LETHAL).any()


def test_costmap_marks_the_shadow_behind_a_detection_and_a_later_beam_clears_it():
    costmap = SonarCostmap((0.0, 0.0), (40.0, 20.0), 0.25)
    # Along +x from (2, 10.125), a detection at 12 m and a 2 m shadow: the detection's cell (x 14-14.25)
    # lethal, the eight cells behind it (to x = 16.25) shadowed, the water beyond unknown.
    costmap.update(beam(2.0, 10.125, 0.0, 12.0), shadow_depth=2.0)
    row = costmap.state[int(10.125 / 0.25)]
    assert row[56] == LETHAL
    assert (row[57:65] == SHADOW).all() and row[65] == UNKNOWN
    assert (row[8:55] == FREE).all()
    # A shadow never overwrites what a beam has seen: a second detection 1 m short of the first one
    # shades the cells the first beam cleared (to 0.25 m short of its detection) and the lethal one,
    # which stay as they were, and the one unknown cell between them.
    costmap.update(beam(2.0, 10.125, 0.0, 11.0), shadow_depth=2.0)
    assert row[52] == LETHAL and row[56] == LETHAL and (row[53:55] == FREE).all() and row[55] == SHADOW
    version = costmap.version
    # A beam across the shadow (along x = 15.125), through open water, clears the cell it crosses as it
    # clears unknown ones, and only that one.
    costmap.update(beam(15.125, 2.0, math.pi / 2, 50.0))
    assert row[60] == FREE and row[59] == SHADOW and row[61] == SHADOW
    assert costmap.version == version  # nothing lethal or shadowed appeared


def test_dwa_plans_round_a_shadow_while_it_can_and_through_it_when_it_must():
    policy = make_baseline("dwa", shadow_depth=2.0)
    policy._start(np.array([40.0, 20.0]), 2.0, 10.0)
    costmap = policy.costmap
    # A shadow band across the whole area at x = 20: the only way to a goal beyond it is through it.
    costmap.state[:] = FREE
    band = np.s_[:, int(20 / 0.25) : int(21 / 0.25)]
    costmap.state[band] = SHADOW
    policy._replan(2.0, 10.0, np.array([38.0, 10.0]))
    assert len(policy.plan) and policy._plan_hidden
    # Open a gap at the band's north end: the plan goes round through it, though the way is longer.
    costmap.state[int(17 / 0.25) :, int(20 / 0.25) : int(21 / 0.25)] = FREE
    policy._replan(2.0, 10.0, np.array([38.0, 10.0]))
    crossing = policy.plan[np.abs(policy.plan[:, 0] - 20.5) < 0.5]
    assert not policy._plan_hidden and (crossing[:, 1] > 17.0).all()


def test_costmap_fades_a_mark_made_once_and_keeps_one_marked_again():
    costmap = SonarCostmap((0.0, 0.0), (40.0, 20.0), 0.25)
    # A fish at 8 m, marked by one ping at t = 0; a column at 12 m (on another bearing), marked at t = 0
    # and again at t = 5 by the next sweep.
    costmap.update(beam(2.0, 5.125, 0.0, 8.0), time=0.0)
    for t in (0.0, 5.0):
        costmap.update(beam(2.0, 15.125, 0.0, 12.0), time=t)
    fish, column = (int(5.125 / 0.25), int(10 / 0.25)), (int(15.125 / 0.25), int(14 / 0.25))
    assert costmap.hits[fish] == 1 and costmap.hits[column] == 2
    version = costmap.version
    costmap.fade(time=9.0, lifetime=10.0, persist_hits=2)  # not yet 10 s old
    assert costmap.state[fish] == LETHAL and costmap.version == version
    costmap.fade(time=10.5, lifetime=10.0, persist_hits=2)
    assert costmap.state[fish] == UNKNOWN and costmap.state[column] == LETHAL and costmap.version > version
    # A beam that clears a cell resets its count: marked once again, it fades again.
    costmap.update(beam(2.0, 15.125, 0.0, 50.0), time=11.0)
    costmap.update(beam(2.0, 15.125, 0.0, 12.0), time=11.0)
    assert costmap.hits[column] == 1


def test_dwa_keeps_the_drift_grown_since_a_mark_from_it_and_grows_it_faster_without_bottom_lock():
    policy = make_baseline("dwa", margin_per_metre=0.02, dropout_drift=0.1)
    env = gym.make("SparusMSIS-v0", obs_mode="dict")
    obs, _ = env.reset(seed=0, options={"map": open_map()})
    policy.act(obs)  # at rest: nothing run, bottom lock held
    assert policy.uncertainty == 0.0
    obs["dvl_lock"][:] = 0.0
    policy.act(obs)  # a control period (0.5 s) without lock
    assert policy.uncertainty == pytest.approx(0.1 * 0.5)
    costmap = policy.costmap
    costmap.state[:] = FREE
    r, c, _ = costmap.cell(np.array([[10.125, 9.625]]))
    costmap.state[r, c] = LETHAL
    costmap.marked_uncertainty[r, c] = 0.0
    px, py, heading = np.array([[10.0]]), np.array([[10.0]]), np.array([[0.0]])
    # The cell is 0.375 m from the hull's axis (see the clearance test above); 2 m run since it was
    # marked at 0.02 m/m, plus the dropout's 0.05 m, bring it 0.09 m nearer.
    policy.uncertainty = 0.05 + 0.02 * 2.0
    assert policy._clearance(px, py, heading, 10.0, 10.0)[0, 0] == pytest.approx(0.375 - 0.09)
    costmap.marked_uncertainty[r, c] = policy.uncertainty  # marked just now: no margin
    assert policy._clearance(px, py, heading, 10.0, 10.0)[0, 0] == pytest.approx(0.375)


def test_dwa_replans_when_set_off_course():
    policy = make_baseline("dwa", off_course_distance=3.0)
    policy._start(np.array([40.0, 20.0]), 5.0, 5.0)
    policy.plan = np.stack([np.arange(5.0, 20.0, 0.25), np.full(60, 5.0)], axis=1)  # cell by cell, as planned
    policy._plan_time, policy._plan_version = 0.0, policy.costmap.version
    assert not policy._needs_plan(10.0, 7.5)  # 2.5 m beside it
    assert policy._needs_plan(10.0, 8.5)  # 3.5 m


def open_map(*obstacles: Circle, current: float = 0.1) -> Map:
    return Map("open-test", (120.0, 60.0), 4.0, Start(5.0, 30.0, 0.0), Goal(110.0, 30.0, 2.0), obstacles,
               Current(current, math.pi / 2))


def run_on(name: str, world: Map, seed: int = 0):
    policy = make_baseline(name)
    env = gym.make("SparusMSIS-v0", obs_mode=policy.obs_mode)
    return run_episode(policy, env, name, Target("map", world.name, world), 0, seed)


def test_dwa_reaches_the_goal_on_an_open_map():
    result = run_on("dwa", open_map())
    assert result.outcome == "success"
    assert result.path_length < 1.1 * result.shortest_path


def test_dwa_avoids_a_column_that_blocks_the_straight_line_where_straight_collides():
    world = open_map(Circle(60.0, 30.0, 1.0, 10.0), current=0.0)
    assert run_on("straight", world).outcome == "collision"
    result = run_on("dwa", world)
    assert result.outcome == "success" and result.min_clearance > 0.2


@pytest.mark.parametrize("world", ["stone-field", "breakwater"])
def test_dwa_reaches_the_goal_on_the_thesis_maps(world):
    policy = make_baseline("dwa")
    env = gym.make("SparusMSIS-v0", obs_mode="dict", map=world)
    result = run_episode(policy, env, "dwa", Target("map", world), 0, 0)
    assert result.outcome == "success"


def test_dwa_costmap_spans_the_operating_area_and_rollouts_keep_inside_it():
    policy = make_baseline("dwa")
    env = gym.make("SparusMSIS-v0", obs_mode="dict", map="columns")
    obs, _ = env.reset(seed=0)
    policy.predict(obs, episode_start=np.ones(1, dtype=bool))
    width, height = env.unwrapped.map.size
    costmap = policy.costmap
    assert costmap.origin.tolist() == [0.0, 0.0]
    assert costmap.shape == (round(height / costmap.resolution), round(width / costmap.resolution))
    # A hull 1.5 m from the bottom edge, heading along it: 1.5 m of clearance less the 1 m margin the
    # navigation drift asks for.
    px, py, heading = np.array([[50.0]]), np.array([[1.5]]), np.array([[0.0]])
    assert policy._clearance(px, py, heading, 50.0, 1.5)[0, 0] == pytest.approx(0.5, abs=1e-6)


def drifting(speed: float, direction_deg: float):
    """The env under a steady current (no variation), with no navigation drift."""
    return gym.make("SparusMSIS-v0", obs_mode="dict", navigation={"drift": 0.0},
                    current={"speed": speed, "direction": direction_deg, "speed_sigma": 0.0, "direction_sigma": 0.0})


def test_dwa_rollout_predicts_the_drift_of_a_cross_current():
    # 0.4 m/s towards +y while the vehicle heads +x: the controller holds the surge over ground, nothing
    # holds the sway, so the vehicle crabs to port at the current's speed.
    env, policy = drifting(0.4, 90.0), make_baseline("dwa")
    obs, _ = env.reset(seed=0, options={"map": open_map()})
    for _ in range(60):  # 30 s straight ahead at 0.6 m/s, the estimator reading the DVL
        policy._estimate_current(float(obs["pose"][2]), float(obs["nav"][4]) * policy.platform.max_surge, 0.0)
        obs, *_ = env.step(np.array([0.6, 0.0]))
    assert policy.current == pytest.approx([0.0, 0.4], abs=0.03)
    x, y, yaw = (float(v) for v in obs["pose"])
    px, py, _ = policy.rollout(x, y, yaw, np.array([0.6]), np.zeros(1), velocity=(0.6, 0.0))
    steps = round(policy.params.sim_time / env.unwrapped.config.control_period)
    for _ in range(steps):
        obs, *_ = env.step(np.array([0.6, 0.0]))
    actual = obs["pose"][:2]
    drift = 0.4 * policy.params.sim_time  # 2.4 m to port over the 6 s horizon
    assert actual[1] - y == pytest.approx(drift, abs=0.25)  # the simulated vehicle does drift
    assert math.hypot(px[0, -1] - actual[0], py[0, -1] - actual[1]) < 0.3  # and the rollout predicts it
    policy.current[:] = 0.0  # the constant-velocity rollout of move_base misses it by the drift
    px, py, _ = policy.rollout(x, y, yaw, np.array([0.6]), np.zeros(1), velocity=(0.6, 0.0))
    assert math.hypot(px[0, -1] - actual[0], py[0, -1] - actual[1]) > drift - 0.3


def u_bay(opening_x: float = 20.0, depth: float = 10.0, width: float = 4.0) -> list[Polygon]:
    """Three walls of a U-shaped bay around y = 30 whose mouth at ``opening_x`` faces the start (-x)."""
    back = opening_x + depth
    lo, hi = 30.0 - width / 2, 30.0 + width / 2

    def wall(x0: float, y0: float, x1: float, y1: float) -> Polygon:
        return make_polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], 10.0)

    return [wall(back, lo - 0.5, back + 1.0, hi + 0.5), wall(opening_x, lo - 0.5, back, lo),
            wall(opening_x, hi, back, hi + 0.5)]


def bay_map(start_x: float, width: float) -> Map:
    """A 10 m deep bay of ``width`` whose mouth at x = 20 faces the start; the goal lies beyond it."""
    return Map("bay-test", (120.0, 60.0), 4.0, Start(start_x, 30.0, 0.0), Goal(60.0, 30.0, 2.0),
               tuple(u_bay(20.0, 10.0, width)), Current(0.0, 0.0))


def test_dwa_goes_round_a_bay_that_faces_it():
    # Measured along free cells, the way to the goal leaves the bay; in straight lines it led into it.
    result = run_on("dwa", bay_map(5.0, 5.0))
    assert result.outcome == "success"


def test_dwa_backs_out_of_a_dead_end_too_narrow_to_turn_in_and_goes_round():
    # Deep in a 1.6 m wide bay, facing its back wall: the 1.6 m hull cannot pivot, forward is blocked.
    # dwa-oracle runs the same stack on the true map, so the walls beside the hull (which the sonar,
    # sweeping ahead, has not seen) are known and the recovery is tested alone.
    world = bay_map(27.0, 1.6)
    policy = make_baseline("dwa-oracle")
    env = gym.make("SparusMSIS-v0", obs_mode="dict", navigation={"drift": 0.0})
    result = run_episode(policy, env, "dwa-oracle", Target("map", world.name, world), 0, 0, keep_trace=True)
    assert result.outcome == "success"
    assert len(policy.dead_ends) == 1 and policy.dead_ends[0][0] > 27.0  # stuck once, facing the wall
    poses = result.trace["pose"]
    turn = next(k for k, (_, _, yaw) in enumerate(poses) if abs(math.remainder(yaw, math.tau)) > 0.3)
    assert poses[turn][0] < 20.5  # it backed out to the mouth before it turned


@pytest.mark.parametrize("seed", [6])
def test_dwa_does_not_enter_a_bay_it_has_seen_closed(seed):
    # The sonar sees the end wall through the mouth from 50 m and picks the side walls out at grazing
    # incidence, a few metres apart: the plan must not thread the gaps between those detections (with
    # no shadows, this seed's plan did, and the vehicle went in to x = 58.4 m and hit a wall's end).
    world = blind_bay()
    policy = make_baseline("dwa")
    env = gym.make("SparusMSIS-v0", obs_mode="dict")
    result = run_episode(policy, env, "dwa", Target("map", world.name, world), 0, seed, keep_trace=True)
    assert result.outcome == "success"
    inside = [x for x, y, _ in result.trace["pose"] if 37.0 < y < 43.0 and x > 50.0 and x < 76.0]
    assert max(inside, default=0.0) <= 56.0


def test_dwa_hull_clearance_is_the_distance_from_the_hull_axis_and_the_plan_check_its_inscribed_disc():
    policy = make_baseline("dwa")
    policy._start(np.array([40.0, 20.0]), 5.0, 5.0)
    assert policy.platform.hull_half_length == 0.685 and policy.inscribed_radius == 0.45
    costmap = policy.costmap
    # Two lethal cells (0.25 m, centres at odd multiples of 0.125 m): one 2.125 m ahead of a pose at
    # (10, 10) and 1.125 m to port, the other 0.125 m ahead and 0.375 m to starboard.
    for x, y in [(12.125, 11.125), (10.125, 9.625)]:
        r, c, _ = costmap.cell(np.array([[x, y]]))
        costmap.state[r, c] = LETHAL
    px, py, heading = np.array([[10.0, 10.0]]), np.array([[10.0, 10.0]]), np.array([[0.0, math.pi / 2]])
    gap = policy._clearance(px, py, heading, 10.0, 10.0)
    # Heading +x the near cell is 0.375 m from the axis (its foot 0.125 m ahead, inside the segment);
    # the far one beyond the bow's end: hypot(2.125 - 0.685, 1.125) = 1.83 m. Heading +y the axis runs
    # through y = 10 ± 0.685 and the near cell lies 0.125 m beside it.
    assert gap[0, 0] == pytest.approx(0.375)
    assert gap[0, 1] == pytest.approx(0.125)
    # The plan check: a cleared plan cell whose centre is 0.5 m from a lethal cell's is clear of the
    # 0.45 m inscribed radius, one 0.25 m from it is not; an unknown one is blocked within the 1.5 m
    # the planner keeps unknown cells from a lethal one (a hole in a wall it has not seen through).
    def plan(*points):
        policy.plan = np.array(points)
        return policy._plan_blocked()

    for x, y in [(10.125, 10.125), (10.125, 9.875), (5.125, 5.125)]:
        r, c, _ = costmap.cell(np.array([[x, y]]))
        costmap.state[r, c] = FREE
    assert not plan([10.125, 10.125])
    assert plan([5.125, 5.125], [10.125, 9.875])
    assert plan([10.125, 10.875])  # unknown, 1.25 m from the near cell
    assert not plan([10.125, 11.375])  # unknown, 1.75 m from the near cell and 2.02 m from the far one
    assert not plan([5.125, 5.125], [7.125, 7.125])  # unknown, but 3 m and more from any lethal cell


SHORT_SONAR = {"sonar": {"range": 30.0, "bins": 60}}


def lethal_cells(policy) -> int:
    return int((policy.costmap.state == LETHAL).sum())


def test_dwa_reads_the_sonar_range_of_the_env_it_drives_in():
    # On an empty map every beam of a 30 m sonar runs out at 30 m having seen nothing: a planner that
    # took its range for 50 m would mark each beam's end as a hit.
    world = open_map(current=0.0)
    env = gym.make("SparusMSIS-v0", obs_mode="dict", config=SHORT_SONAR)
    policy = make_baseline("dwa", env_config=SHORT_SONAR)
    assert policy.platform.sonar_range == 30.0
    obs, _ = env.reset(seed=0, options={"map": world})
    for step in range(20):
        action, _ = policy.predict(obs, episode_start=np.array([step == 0]), deterministic=True)
        obs, *_ = env.step(action)
    assert (policy.costmap.state == FREE).sum() > 1000  # the beams cleared the water they crossed
    assert lethal_cells(policy) == 0


def test_the_residual_mode_s_dwa_reads_the_env_s_sonar_range():
    env = gym.make("SparusMSIS-v0", obs_mode="dict", action_mode="dwa-residual", config=SHORT_SONAR)
    env.reset(seed=0, options={"map": open_map(current=0.0)})
    for _ in range(20):
        env.step(np.zeros(2, dtype=np.float32))
    (planner,) = env.unwrapped.sim.assist.planners
    assert planner.platform.sonar_range == 30.0
    assert lethal_cells(planner) == 0


def test_scripted_policies_take_the_vehicle_and_the_observation_scales_from_the_env():
    config = {"vehicle": {"max_surge": 1.2, "max_yaw_rate": 0.25, "length": 2.0, "diameter": 0.3},
              "observation": {"sectors": 12, "goal_scale": 50.0}, "control_period": 1.0}
    dwa = make_baseline("dwa", env_config=config)
    # The hull's end caps are 0.3 m wide discs: their centres lie (2.0 - 0.3) / 2 either side of the centre.
    assert dwa.platform.hull_half_length == pytest.approx(0.85)
    assert dwa.inscribed_radius == pytest.approx(0.15 + 0.335)
    assert (dwa.platform.max_surge, dwa.platform.max_yaw_rate, dwa.platform.control_period) == (1.2, 0.25, 1.0)
    assert make_baseline("vfh", env_config=config).robot_radius == pytest.approx(1.0)  # half the hull's length
    # The reactive policy reads 12 sectors, then the navigation vector: with the goal dead ahead on an
    # open map it goes straight for it.
    reactive = make_baseline("reactive", env_config=config)
    env = gym.make("SparusMSIS-v0", config=config)
    obs, _ = env.reset(seed=0, options={"map": open_map(current=0.0)})
    assert obs.shape[0] == 12 + len(NAV_FIELDS)
    surge, yaw = reactive.predict(obs, deterministic=True)[0]
    assert surge > 0.5 and abs(yaw) < 0.05


def test_a_planner_parameter_that_is_the_env_s_is_refused_naming_where_it_lives():
    with pytest.raises(ValueError, match=r"sonar_range is the env's sonar\.range"):
        make_baseline("dwa", sonar_range=30.0)
    with pytest.raises(ValueError, match=r"max_vel_x is the env's vehicle\.max_surge"):
        make_baseline("dwa", max_vel_x=1.0)


def blind_bay() -> Map:
    """A bay 6 m wide and 22 m deep, its mouth facing the start, on the straight line to the goal."""
    walls = [[(50, 10), (54, 10), (54, 37), (50, 37)], [(50, 43), (54, 43), (54, 70), (50, 70)],
             [(54, 35), (74, 35), (74, 37), (54, 37)], [(54, 43), (74, 43), (74, 45), (54, 45)],
             [(74, 35), (76, 35), (76, 45), (74, 45)]]
    return Map("blind-bay", (120.0, 80.0), 4.0, Start(6.0, 40.0, 0.0), Goal(112.0, 40.0, 2.5),
               tuple(make_polygon(w, 10.0) for w in walls), Current(0.0, 0.0))


def test_no_beam_clears_the_inside_of_a_wall():
    # Beams that graze the bay's walls, or meet a wall inside the ring-down, detect nothing; they used
    # to clear the costmap through the wall to the sonar's full range (a third of the walls' inside).
    from scipy import ndimage

    from sparus_gym.maps import rasterize
    from sparus_gym.sim.memory import FREE as GRID_FREE

    world = blind_bay()
    deep = ndimage.binary_erosion(rasterize(world, 0.25, hull_radius=0.115), iterations=2)
    env = gym.make("SparusMSIS-v0", obs_mode="dict")
    policy = make_baseline("dwa")
    obs, _ = env.reset(seed=0, options={"map": world})
    for step in range(160):
        action, _ = policy.predict(obs, episode_start=np.array([step == 0]), deterministic=True)
        obs, *_ = env.step(action)
    cleared = policy.costmap.state[: deep.shape[0], : deep.shape[1]][deep] == FREE
    assert cleared.mean() < 0.02, cleared.mean()
    # The env's own occupancy grid (0.5 m cells) is painted the same way.
    grid_env = gym.make("SparusMSIS-v0", obs_mode="costmap")
    grid_env.reset(seed=0, options={"map": world})
    for _ in range(100):
        grid_env.step(np.array([0.8, 0.0], dtype=np.float32))
    cells = grid_env.unwrapped.sim.occupancy.cells[0]
    deep_half = ndimage.binary_erosion(rasterize(world, 0.5, hull_radius=0.115), iterations=1)
    assert (cells[: deep_half.shape[0], : deep_half.shape[1]][deep_half] == GRID_FREE).mean() < 0.02


def test_dwa_holding_off_never_takes_a_command_whose_rollout_meets_a_lethal_cell():
    # Boxed in by a ring of marks 1 m round the hull while a 0.3 m/s current sets it to port: stopping
    # drifts onto the ring, and so does every command. The least bad of them would still touch it.
    policy = make_baseline("dwa")
    policy._start(np.array([40.0, 20.0]), 10.0, 10.0)
    costmap = policy.costmap
    angles = np.linspace(0.0, 2 * math.pi, 400, endpoint=False)
    ring = np.stack([10.0 + 1.6 * np.cos(angles), 10.0 + 1.0 * np.sin(angles)], axis=1)
    r, c, _ = costmap.cell(ring)
    costmap.state[r, c] = LETHAL
    policy.current = np.array([0.0, 0.3])
    assert not policy._clear(10.0, 10.0, 0.0, 0.0, 0.0, policy.params.controller_patience)
    assert policy._hold_off(10.0, 10.0, 0.0) == (0.0, 0.0)
    # Open the ring astern of the drift's way out and a command that keeps clear is taken.
    keep = ~((ring[:, 0] < 10.0) & (ring[:, 1] < 10.0))
    costmap.state[r, c] = UNKNOWN
    costmap.state[r[keep], c[keep]] = LETHAL
    policy.current = np.array([-0.3, -0.3])
    v, w = policy._hold_off(10.0, 10.0, 0.0)
    px, py, heading = policy.rollout(10.0, 10.0, 0.0, np.array([v]), np.array([w]))
    assert policy._clearance(px, py, heading, 10.0, 10.0).min() > policy.inscribed_radius
