"""The thesis's navigation stack as a scripted baseline: move_base's costmap, global plan, DWA and
recoveries (:class:`~sparus_gym.planning.move_base.MoveBase`) behind SB3's ``predict``, and the
same stack on the true map and pose (``dwa-oracle``), a bound on what better sensing can give."""

from __future__ import annotations

from typing import Any

import numpy as np
from sparus_gym.baselines.base import Pose, ScriptedPolicy

from sparus_gym.config import EnvConfig
from sparus_gym.maps import Map
from sparus_gym.planning.costmap import LETHAL, SonarCostmap
from sparus_gym.planning.move_base import DWAParams, MoveBase

__all__ = ["DWAOraclePolicy", "DWAParams", "DWAPolicy"]


class DWAPolicy(MoveBase, ScriptedPolicy):
    """The stack as a policy: :class:`MoveBase` on the env's :class:`~sparus_gym.planning.platform.Platform`.

    Args:
        env_config: The env it drives in (an :class:`EnvConfig` or its overrides; None: the default env).
        params: Every field of :class:`DWAParams` (``make_baseline("dwa")`` reads them from
            ``configs/baselines/dwa.yaml``).
    """

    obs_mode = "dict"

    def __init__(self, env_config: EnvConfig | dict[str, Any] | None = None, **params: Any) -> None:
        ScriptedPolicy.__init__(self, env_config)
        MoveBase.__init__(self, self.platform, params)


class DWAOraclePolicy(DWAPolicy):
    """The same stack on the true map and the true pose: the costmap holds the collidable obstacles.

    The one baseline that reads the truth, as an upper bound showing what sensing by sonar and dead
    reckoning cost; the evaluation and the imitation's collection hand it the map through
    :meth:`use_true_map` at each reset and the true pose through :meth:`use_true_pose` before each
    decision (the :class:`~sparus_gym.baselines.base.Expert` protocol). It needs the true pose too:
    the true map stays where it is while the estimate drifts (about 1 % of the distance run), whereas a
    sonar costmap drifts with the estimate that placed its detections.
    """

    true_pose: Pose | None = None

    def use_true_map(self, world_map: Map, hull_radius: float) -> None:
        """Take the episode's true map (before the first decision of each episode)."""
        self.oracle = _oracle_loader(world_map, hull_radius)

    def use_true_pose(self, pose: Pose) -> None:
        """Take the vehicle's true pose (before each decision)."""
        self.true_pose = pose

    def _pose(self, obs: dict[str, np.ndarray]) -> tuple[float, float, float]:
        if self.oracle is None or self.true_pose is None:
            raise RuntimeError("dwa-oracle reads the true map and pose: call use_true_map() at each reset and "
                               "use_true_pose() before each decision, as sparus_gym.evaluation.episodes does")
        x, y, yaw = self.true_pose
        return x, y, yaw


def _oracle_loader(world_map: Map, hull_radius: float) -> Any:
    """A hook that fills a costmap with the true map's collidable obstacles."""
    from sparus_gym.maps import rasterize

    def fill(costmap: SonarCostmap) -> None:
        grid = rasterize(world_map, costmap.resolution, hull_radius=hull_radius)
        rows, cols = np.nonzero(grid)
        xy = (np.stack([cols, rows], axis=1) + 0.5) * costmap.resolution
        r, c, inside = costmap.cell(xy)
        costmap.state[:] = 0
        costmap.state[r[inside], c[inside]] = LETHAL
        costmap.version += 1

    return fill
