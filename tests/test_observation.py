"""Observation builders against hand-computed values, and the detection memory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sparus_gym.config import ConfigError, MemoryConfig, make_config
from sparus_gym.envs.observation import NAV_FIELDS, CostmapObservation, DictObservation, SectorsObservation, Snapshot
from sparus_gym.envs.sparus_msis import row_of
from sparus_gym.sim.memory import FREE, OCCUPIED, UNKNOWN, DetectionMemory, OccupancyGrid
from sparus_gym.sim.sonar import Pings


def snapshot(points, pose=(10.0, 20.0, math.pi / 2), goal=(10.0, 60.0, 2.0), pings=None) -> Snapshot:
    """A batch of one vehicle that remembers detections at ``points``, seen 5 s ago."""
    xy = np.array(points, dtype=float).reshape(-1, 2)
    memory = DetectionMemory(MemoryConfig())
    memory.add(xy, xy, np.full(len(xy), 95.0), np.full(len(xy), 200, dtype=np.uint8))
    return Snapshot(
        pose_est=np.array([pose]),
        velocity_est=np.array([(0.5, -0.1, 0.25)]),
        goal=np.array([goal]),
        area=np.array([(120.0, 60.0)]),
        head_angle=np.array([math.radians(30.0)]),
        prev_action=np.array([[0.5, -0.5]], dtype=np.float32),
        time=np.array([100.0]),
        image=np.zeros((1, 67, 100), dtype=np.uint8),
        memory=memory,
        pings=pings,
    )


def observe_one(obs, snap: Snapshot):
    return row_of(obs.observe(snap), 0)


def polar(pose, bearing_deg, rng):
    x, y, yaw = pose
    a = yaw + math.radians(bearing_deg)
    return (x + rng * math.cos(a), y + rng * math.sin(a))


def test_sectors_hold_the_nearest_detection_per_bearing_sector():
    obs = SectorsObservation(make_config())
    pose = (10.0, 20.0, math.pi / 2)
    points = [polar(pose, 30.0, 10.0), polar(pose, 31.0, 20.0), polar(pose, -90.0, 5.0), polar(pose, 180.0, 80.0)]
    out = observe_one(obs, snapshot(points, pose))
    sectors = out[:24]
    # 15° sectors counter-clockwise from dead ahead: 30° is sector 2, -90° is sector 18, 180° is 12.
    assert sectors[2] == pytest.approx(10.0 / 50.0)
    assert sectors[18] == pytest.approx(5.0 / 50.0)
    assert sectors[12] == 1.0  # beyond the sonar range: clipped to 1
    assert np.count_nonzero(sectors < 1.0) == 2
    assert obs.space().contains(out)


def test_navigation_vector():
    obs = SectorsObservation(make_config())
    nav = observe_one(obs, snapshot([]))[24:]
    f = dict(zip(NAV_FIELDS, nav, strict=True))
    # Goal 40 m straight ahead of a vehicle heading +y.
    assert f["goal_distance"] == pytest.approx(0.4)
    assert (f["goal_sin"], f["goal_cos"]) == pytest.approx((0.0, 1.0), abs=1e-6)
    assert f["surge"] == pytest.approx(0.5) and f["sway"] == pytest.approx(-0.1)
    assert f["yaw_rate"] == pytest.approx(0.5)
    assert f["head_sin"] == pytest.approx(0.5)
    assert (f["prev_surge"], f["prev_yaw"]) == (0.5, -0.5)


def test_dict_mode_lists_detections_in_the_body_frame_nearest_first_and_the_beams():
    config = make_config(obs_mode="dict")
    obs = DictObservation(config, max_beams=8)
    pose = (10.0, 20.0, math.pi / 2)
    pings = Pings(
        env=np.array([0, 0]),
        time=np.array([99.9, 100.0]),
        position=np.array([10, 11]),
        angle=np.radians([0.0, 1.8]),
        pose_true=np.array([pose, pose]),
        pose_est=np.array([pose, pose]),
        intensity=np.zeros((2, 100), dtype=np.uint8),
        beam=np.array([1]),
        bin=np.array([23]),
        echo_end=np.array([100, 100]),  # neither fell into shadow
    )
    out = observe_one(obs, snapshot([polar(pose, 0.0, 12.0), polar(pose, 90.0, 3.0)], pose, pings=pings))
    assert out["detections_count"][0] == 2
    # Body frame: x forward, y to port. The nearer (3 m to port) comes first.
    assert out["detections"][0, :2] == pytest.approx([0.0, 3.0], abs=1e-5)
    assert out["detections"][1, :2] == pytest.approx([12.0, 0.0], abs=1e-5)
    assert out["detections"][0, 2] == pytest.approx(5.0)  # age
    assert not out["detections"][2:].any()
    beams = out["beams"]
    mount = config.vehicle.sonar_mount
    assert beams[0, :2] == pytest.approx([10.0, 20.0 + mount], abs=1e-5)
    assert beams[0, 3] == pytest.approx(50.0) and beams[1, 3] == pytest.approx(23.5 * 0.5)
    assert beams[:2, 4].tolist() == [1.0, 1.0] and not beams[2:].any()
    assert beams[0, 5] == 0.0 and beams[1, 5] == pytest.approx(23.5 * 0.5)  # the detection's range
    assert out["area"].tolist() == [120.0, 60.0]  # the mission's operating area, given by the snapshot
    assert obs.space().contains(out)


def test_memory_forgets_after_its_lifetime_and_keeps_the_newest_when_full():
    memory = DetectionMemory(MemoryConfig(lifetime=10.0, capacity=4))
    memory.add(np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[5.0, 0.0], [5.0, 1.0]]), np.array([0.0, 5.0]),
               np.array([100, 120], dtype=np.uint8))
    assert len(memory.recent(9.0)[0]) == 2
    assert memory.recent(12.0)[1].tolist() == [5.0]
    assert memory.origins(12.0).tolist() == [[5.0, 1.0]]
    later = np.array([6.0, 7.0, 8.0, 9.0])
    memory.add(np.arange(8.0).reshape(4, 2), np.zeros((4, 2)), later, np.full(4, 200, np.uint8))
    assert sorted(memory.recent(9.5)[1].tolist()) == [6.0, 7.0, 8.0, 9.0]


def one_ping(pose, angle_deg: float, detection_bin: int | None) -> Pings:
    """A ping of env 0 from ``pose`` at head angle ``angle_deg``, detecting at ``detection_bin`` (or nothing)."""
    hit = [] if detection_bin is None else [detection_bin]
    return Pings(env=np.array([0]), time=np.array([100.0]), position=np.array([0]),
                 angle=np.radians([angle_deg]), pose_true=np.array([pose]), pose_est=np.array([pose]),
                 intensity=np.zeros((1, 100), dtype=np.uint8), beam=np.zeros(len(hit), dtype=np.int64),
                 bin=np.array(hit, dtype=np.int64), echo_end=np.array([100]))


def paint(grid: OccupancyGrid, ping: Pings, mount: float = 0.0) -> None:
    ranges = (np.arange(100) + 0.5) * 0.5  # bin centres of 0.5 m bins [m]
    det = ping.pose_est[ping.beam, :2] + ranges[ping.bin, None] * np.stack(
        [np.cos(ping.pose_est[ping.beam, 2] + ping.angle[ping.beam]),
         np.sin(ping.pose_est[ping.beam, 2] + ping.angle[ping.beam])], axis=1)
    grid.add_pings(ping, ranges, 50.0, mount, det)


def test_a_beam_clears_the_cells_short_of_its_detection_and_marks_the_detection():
    grid = OccupancyGrid(1.0)
    grid.reset(0, (120.0, 60.0))
    assert grid.cells.shape == (1, 60, 120) and (grid.cells == UNKNOWN).all()
    # From (10.5, 20.5) along +x; bin 19 is centred 9.75 m out: the detection at x = 20.25, cell column 20.
    paint(grid, one_ping((10.5, 20.5, 0.0), 0.0, 19))
    row = grid.cells[0, 20]
    assert (row[10:20] == FREE).all()  # sampled from 10.5 m to 19.25 m, a cell short of the detection
    assert row[20] == OCCUPIED and (row[21:] == UNKNOWN).all() and (row[:10] == UNKNOWN).all()
    assert (grid.cells[0, [19, 21]] == UNKNOWN).all()
    # A beam that saw nothing clears out to the full range (and stops at the area's edge).
    paint(grid, one_ping((10.5, 40.5, math.pi / 2), 0.0, None))
    column = grid.cells[0, :, 10]
    assert (column[40:] == FREE).all() and (column[21:40] == UNKNOWN).all()  # row 20: the first beam


def test_an_occupied_cell_is_cleared_only_by_a_beam_through_its_middle():
    grid = OccupancyGrid(1.0)
    grid.reset(0, (120.0, 60.0))
    paint(grid, one_ping((10.5, 20.5, 0.0), 0.0, 19))  # marks cell (20, 20)
    # Along y = 20.9, 0.4 m off the cell's centre line: it passes through the cell but does not clear it.
    paint(grid, one_ping((10.5, 20.9, 0.0), 0.0, None))
    assert grid.cells[0, 20, 20] == OCCUPIED and grid.cells[0, 20, 25] == FREE
    # Along y = 20.6, 0.1 m off: cleared.
    paint(grid, one_ping((10.5, 20.6, 0.0), 0.0, None))
    assert grid.cells[0, 20, 20] == FREE


def test_the_costmap_view_is_heading_up_with_port_to_the_left_and_the_area_edge_occupied():
    config = make_config(obs_mode="costmap", observation={"costmap_cells": 10, "costmap_resolution": 1.0,
                                                          "grid_resolution": 0.5})
    obs = CostmapObservation(config)
    grid = OccupancyGrid(0.5)
    grid.reset(0, (120.0, 60.0))
    pose = (30.0, 30.0, math.pi / 2)  # heading +y
    grid.cells[0, 2 * 33, 2 * 30] = OCCUPIED  # 3 m ahead: the cell spanning y 33.0 .. 33.5, x 30.0 .. 30.5
    grid.cells[0, 2 * 30, 2 * 27] = FREE  # 3 m to port (-x when heading +y): x 27.0 .. 27.5
    snap = snapshot([], pose)
    snap.occupancy = grid
    out = observe_one(obs, snap)
    assert obs.space().contains(out)
    occupied, free = out["costmap"]
    # The vehicle is at the view's centre (between cells 4 and 5); row 0 is 5 m ahead, column 0 5 m to port.
    assert np.argwhere(occupied).tolist() == [[1, 5]]  # 3.0 .. 4.0 m ahead, the first column to starboard
    assert np.argwhere(free).tolist() == [[4, 2]]  # 2.0 .. 3.0 m to port, 0 .. 1 m ahead
    # Near the operating area's edge the outside reads as occupied.
    snap = snapshot([], (30.0, 57.5, math.pi / 2))
    snap.occupancy = grid
    occupied = observe_one(obs, snap)["costmap"][0]
    assert occupied[:2].all() and not occupied[3:].any()  # 2.5 m to the edge: rows 0-1 beyond, row 2 straddles it


def test_an_occupancy_grid_too_large_for_memory_is_refused_naming_the_setting():
    with pytest.raises(ConfigError, match=r"1000 m x 1000 m takes 400,000,000 occupancy cells .* observation.grid_res"):
        OccupancyGrid(0.05).reset(0, (1000.0, 1000.0))
