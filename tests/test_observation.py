"""Observation builders against hand-computed values, and the detection memory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sparus_gym.config import MemoryConfig, make_config
from sparus_gym.envs.sparus_msis import row_of
from sparus_gym.memory import DetectionMemory
from sparus_gym.observation import NAV_FIELDS, DictObservation, SectorsObservation, Snapshot
from sparus_gym.sonar import Pings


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
