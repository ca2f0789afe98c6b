"""Top-view pygame renderer of :class:`~sparus_gym.envs.sparus_msis.SparusMSISEnv`.

The picture shows the true map (collidable obstacles solid, low ones that the vehicle passes over
hatched), the start and goal, the vehicle's trail and hull, the accumulated sonar image as a polar
fan around the sonar head turned with the vehicle's current heading (as a sonar display shows it),
the last beam and the remembered detections. A side panel holds a bow-up sonar display, the
episode's numbers and a legend. The static part is drawn once per map, and the sonar fans are
per-pixel lookups precomputed once per scale, so a frame needs no per-pixel trigonometry.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

from sparus_gym.config import EnvConfig, SonarConfig
from sparus_gym.maps import Circle, Map

if TYPE_CHECKING:
    from sparus_gym.envs.simulation import RenderState
    from sparus_gym.sim.sonar import Pings

__all__ = ["COLOURS", "SIZE", "Renderer"]

#: Frame size (width, height) [px]; fixed, so that the frames of episodes on different maps make one video.
SIZE = (1280, 720)
_VIEW = (980, 720)  # the top view on the left; the side panel takes the rest
_MARGIN = 28  # [px] around the map inside the view
_INSET_RADIUS = 125  # [px] of the bow-up sonar display in the panel

#: RGB colours of the picture's elements.
COLOURS: dict[str, tuple[int, int, int]] = {
    "void": (8, 14, 24),
    "seabed": (16, 36, 60),
    "grid": (28, 52, 80),
    "border": (120, 150, 180),
    "obstacle": (176, 156, 126),
    "obstacle_edge": (232, 216, 186),
    "low": (92, 132, 150),
    "low_hatch": (150, 196, 214),
    "goal": (70, 215, 110),
    "start": (205, 210, 220),
    "trail": (80, 200, 255),
    "hull": (255, 255, 255),
    "hull_edge": (10, 10, 14),
    "heading": (255, 225, 70),
    "beam": (255, 250, 215),
    "detection": (235, 35, 75),
    "detection_new": (255, 150, 175),
    "panel": (22, 26, 34),
    "text": (228, 232, 240),
    "dim": (140, 150, 166),
}


_STATUS_COLOURS = {"collision": (255, 80, 80), "out of bounds": (255, 80, 80), "goal reached": COLOURS["goal"]}


def _import_pygame() -> Any:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as exc:
        raise DependencyNotInstalled('pygame is not installed, run `pip install "sparus-gym[render]"`') from exc
    return pygame


def _sonar_lut() -> np.ndarray:
    """RGBA of each intensity: a dim veil at 0, through copper to pale yellow at 255, more opaque as it brightens."""
    x = np.linspace(0.0, 1.0, 256)
    rgb = np.stack([np.clip(1.35 * x + 0.05, 0, 1), np.clip(1.1 * x - 0.08, 0, 1), np.clip(1.3 * x - 0.55, 0, 1)])
    alpha = 0.3 + 0.55 * np.clip(2.0 * x, 0, 1)
    return np.rint(255 * np.vstack([rgb, alpha]).T).astype(np.uint8)


class _Fan:
    """Sonar image painted as a polar fan: a lookup from each pixel of a disc to (head position, bin).

    The pixels are sorted by their angle around the centre, which never changes; only the heading
    does, so the pixels under a sector scan are one or two contiguous runs, found by bisection, and
    painting them takes a subtraction, an integer division and two gathers, with no trigonometry.

    Args:
        sonar: Sonar configuration (range, bins, head positions).
        px_per_m: Scale of the picture.
    """

    def __init__(self, sonar: SonarConfig, px_per_m: float) -> None:
        self.px_per_m = px_per_m
        self.radius = radius = math.ceil(sonar.range * px_per_m)
        self.side = side = 2 * radius + 1
        offsets = np.arange(side) - radius
        dx, dy = np.meshgrid(offsets / px_per_m, -offsets / px_per_m)  # y up in the world, down on screen
        dist = np.hypot(dx, dy).ravel()
        theta = np.arctan2(dy, dx).ravel()
        inside = np.flatnonzero(dist < sonar.range)
        order = inside[np.argsort(theta[inside])]
        self.pixels = order
        self.rows, self.cols = (order // side).astype(np.int32), (order % side).astype(np.int32)
        self.theta = theta[order]
        self.bins = (dist[order] / sonar.bin_length).astype(np.intp)
        self.n = len(sonar.head_positions)
        self.step = math.radians(sonar.step)
        self.span = min(self.n * self.step, 2 * math.pi)
        # Pixel angles within half a step of a head position belong to that position's beam.
        self.first = sonar.head_positions[0] - self.step / 2
        self.bgra = np.zeros(side * side, dtype=np.uint32)

    def paint(self, image: np.ndarray, heading: float, lut: np.ndarray) -> tuple[np.ndarray, tuple[int, ...]]:
        """Paint ``image`` (head positions × bins) with the bow at world angle ``heading``.

        Args:
            image: Intensities, head positions × bins.
            heading: World angle of the bow [rad].
            lut: Colour of each intensity as one packed BGRA ``uint32``.

        Returns:
            The packed BGRA pixels (side × side) and the rectangle (left, top, width, height) holding the fan.
        """
        low = (heading + self.first + math.pi) % (2 * math.pi) - math.pi
        high = low + self.span
        a, b = np.searchsorted(self.theta, [low, min(high, math.pi)])
        runs = [(a, b, low)]
        if high > math.pi:  # the fan wraps past -pi: its far part starts at the front of the sort
            runs.append((0, np.searchsorted(self.theta, high - 2 * math.pi), low - 2 * math.pi))
        self.bgra[:] = 0
        top, left, bottom, right = self.side, self.side, 0, 0
        for first, last, start in runs:
            if first == last:
                continue
            run = slice(first, last)
            position = np.minimum(((self.theta[run] - start) / self.step).astype(np.intp), self.n - 1)
            self.bgra[self.pixels[run]] = lut[image[position, self.bins[run]]]
            rows, cols = self.rows[run], self.cols[run]
            top, bottom = min(top, rows.min()), max(bottom, rows.max() + 1)
            left, right = min(left, cols.min()), max(right, cols.max() + 1)
        return self.bgra, (left, top, max(right - left, 0), max(bottom - top, 0))


class Renderer:
    """Draws the env's state as an RGB picture of :data:`SIZE`, offscreen or in a pygame window.

    Args:
        config: The env's configuration (vehicle and sonar geometry).
        human: Show each frame in a window, at ``fps`` frames per second, instead of returning it.
        fps: Frame rate of the window.
    """

    def __init__(self, config: EnvConfig, human: bool, fps: int) -> None:
        self.pygame = pygame = _import_pygame()
        pygame.font.init()
        self.config = config
        self.human = human
        self.fps = fps
        self.canvas = pygame.Surface(SIZE)
        self.fonts = {size: pygame.font.Font(None, size) for size in (17, 20, 30)}
        self.lut = _sonar_lut()
        self.packed_lut = np.ascontiguousarray(self.lut[:, [2, 1, 0, 3]]).view(np.uint32).ravel()
        self.inset = _Fan(config.sonar, _INSET_RADIUS / config.sonar.range)
        self.fan: _Fan  # built for the first map's scale
        self.inset_centre = (_VIEW[0] + (SIZE[0] - _VIEW[0]) // 2, 352)
        self.map: Map | None = None
        self.window: Any = None
        self.clock: Any = None
        self.notes: list[str] = []  # lines shown in a corner of the top view (the keys, in `sparus-gym play`)

    # -- geometry ------------------------------------------------------------------------------
    def to_pixel(self, x: float, y: float) -> tuple[int, int]:
        """Pixel (column, row) of the world point ``(x, y)`` [m] in the top view of the current map."""
        col, row = self._pixels(np.array([x, y]))
        return int(col), int(row)

    def _pixels(self, xy: Any) -> np.ndarray:
        """Integer pixel coordinates of world points ``xy`` (..., 2) [m]."""
        if self.map is None:
            raise RuntimeError("draw a frame first: the scale depends on the map")
        xy = np.asarray(xy, dtype=float)
        col = self.origin[0] + self.scale * xy[..., 0]
        row = self.origin[1] - self.scale * xy[..., 1]
        return np.rint(np.stack([col, row], axis=-1)).astype(int)

    def _set_map(self, world_map: Map) -> None:
        width, height = world_map.size
        scale = min((_VIEW[0] - 2 * _MARGIN) / width, (_VIEW[1] - 2 * _MARGIN) / height)
        if self.map is None or self.fan.px_per_m != scale:
            self.fan = _Fan(self.config.sonar, scale)
        self.map, self.scale = world_map, scale
        self.origin = ((_VIEW[0] - scale * width) / 2, (_VIEW[1] + scale * height) / 2)
        self.background = self._static_layer(world_map)
        self.outlines = self._outline_layer(world_map)

    # -- the picture ---------------------------------------------------------------------------
    def draw(self, state: RenderState) -> np.ndarray | None:
        """Draw one env's current state.

        Returns:
            The picture as an ``(H, W, 3)`` uint8 array, or None in human mode (shown in the window).
        """
        pygame = self.pygame
        world_map = state.map
        if world_map is not self.map:
            self._set_map(world_map)
        canvas = self.canvas
        canvas.blit(self.background, (0, 0))
        canvas.set_clip(pygame.Rect(0, 0, *_VIEW))
        x, y, yaw = state.pose
        mount = self.config.vehicle.sonar_mount
        sonar = self._pixels((x + mount * math.cos(yaw), y + mount * math.sin(yaw)))
        self._blit_fan(self.fan, state.image, yaw, sonar)
        canvas.blit(self.outlines, (0, 0))
        if len(state.trail) > 1:
            pygame.draw.lines(canvas, COLOURS["trail"], False, self._pixels(state.trail).tolist(), 2)
        if state.pings is not None:
            self._draw_beam(state.pings)
        self._draw_detections(state.detections, COLOURS["detection"], 2)
        self._draw_detections(state.new_detections, COLOURS["detection_new"], 3)
        self._draw_vehicle(x, y, yaw)
        canvas.set_clip(None)
        self._draw_panel(state)
        if not self.human:
            return np.transpose(pygame.surfarray.pixels3d(canvas), (1, 0, 2)).copy()
        if self.window is None:
            pygame.display.init()
            pygame.display.set_caption("SparusMSIS-v0")
            self.window = pygame.display.set_mode(SIZE)
            self.clock = pygame.time.Clock()
        self.window.blit(canvas, (0, 0))
        pygame.event.pump()
        pygame.display.flip()
        self.clock.tick(self.fps)
        return None

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self.window is not None:
            self.pygame.display.quit()
            self.window = None

    def _blit_fan(self, fan: _Fan, image: np.ndarray, heading: float, centre: Any) -> None:
        bgra, (left, top, width, height) = fan.paint(image, heading, self.packed_lut)
        # BGRA is the byte order of pygame's own alpha surfaces: blitting it needs no conversion.
        surface = self.pygame.image.frombuffer(bgra, (fan.side, fan.side), "BGRA")
        at = (int(centre[0]) - fan.radius + left, int(centre[1]) - fan.radius + top)
        self.canvas.blit(surface, at, (left, top, width, height))

    def _blend_polygon(self, colour: tuple[int, int, int, int], points: np.ndarray) -> None:
        """Fill a polygon with a translucent colour (pygame's draw functions overwrite, not blend)."""
        pygame = self.pygame
        low = points.min(axis=0)
        size = points.max(axis=0) - low + 1
        layer = pygame.Surface((int(size[0]), int(size[1])), pygame.SRCALPHA)
        pygame.draw.polygon(layer, colour, (points - low).tolist())
        self.canvas.blit(layer, (int(low[0]), int(low[1])))

    def _draw_beam(self, pings: Pings) -> None:
        """The last ping's beam, a wedge of the beam width from the sonar at the ping's pose."""
        sonar = self.config.sonar
        px, py, pyaw = pings.pose_true[-1]
        mount = self.config.vehicle.sonar_mount
        bearing = pyaw + float(pings.angle[-1])
        half = math.radians(sonar.beam_width) / 2
        edge = bearing + np.linspace(-half, half, 5)
        origin = np.array([px + mount * math.cos(pyaw), py + mount * math.sin(pyaw)])
        arc = origin + sonar.range * np.stack([np.cos(edge), np.sin(edge)], axis=1)
        self._blend_polygon((*COLOURS["beam"], 70), self._pixels(np.vstack([origin, arc])))

    def _draw_detections(self, xy: np.ndarray, colour: tuple[int, int, int], radius: int) -> None:
        draw = self.pygame.draw.circle
        for point in self._pixels(xy).tolist():
            draw(self.canvas, colour, point, radius)

    def _draw_vehicle(self, x: float, y: float, yaw: float) -> None:
        """The hull as an outlined capsule with a pointed bow and a heading tick, at least 16 × 6 px."""
        pygame = self.pygame
        vehicle = self.config.vehicle
        half_l = max(vehicle.length * self.scale, 16) / 2
        half_w = max(vehicle.diameter * self.scale, 6) / 2
        outline = np.array(
            [
                (-half_l + 0.6 * half_w, -half_w),
                (half_l - 2 * half_w, -half_w),
                (half_l, 0),
                (half_l - 2 * half_w, half_w),
                (-half_l + 0.6 * half_w, half_w),
                (-half_l, 0),
            ]
        )
        c, s = math.cos(yaw), math.sin(yaw)
        centre = self._pixels((x, y))
        # Rotate in screen coordinates, whose rows grow downwards.
        points = centre + np.stack([c * outline[:, 0] - s * outline[:, 1], -(s * outline[:, 0] + c * outline[:, 1])], 1)
        pygame.draw.polygon(self.canvas, COLOURS["hull"], points.tolist())
        pygame.draw.polygon(self.canvas, COLOURS["hull_edge"], points.tolist(), 1)
        bow = centre + half_l * np.array([c, -s])
        pygame.draw.line(self.canvas, COLOURS["heading"], bow.tolist(), (bow + 22 * np.array([c, -s])).tolist(), 2)

    def _draw_panel(self, state: RenderState) -> None:
        pygame = self.pygame
        canvas, font = self.canvas, self.fonts[20]
        lines = [
            ("time", f"{state.time:6.1f} s"),
            ("goal distance", f"{state.goal_distance:6.1f} m"),
            ("clearance", f"{state.clearance:6.1f} m"),
            ("current", f"{state.current_speed:6.2f} m/s"),
            ("status", state.status),
        ]
        left, right = _VIEW[0] + 20, SIZE[0] - 20
        for i, (label, value) in enumerate(lines):
            row = 80 + 22 * i
            canvas.blit(font.render(label, True, COLOURS["dim"]), (left, row))
            text = font.render(value, True, _STATUS_COLOURS.get(value, COLOURS["text"]))
            canvas.blit(text, (right - 30 - text.get_width(), row))
        # The current's direction as an arrow after its speed.
        direction = state.current_direction
        tip = np.array([right - 12 + 9 * math.cos(direction), 80 + 22 * 3 + 7 - 9 * math.sin(direction)])
        tail = 2 * np.array([right - 12, 80 + 22 * 3 + 7]) - tip
        pygame.draw.line(canvas, COLOURS["text"], tail.tolist(), tip.tolist(), 2)
        pygame.draw.circle(canvas, COLOURS["text"], tip.tolist(), 3)
        self._blit_fan(self.inset, state.image, math.pi / 2, self.inset_centre)
        if state.pings is not None:
            angle = math.pi / 2 + float(state.pings.angle[-1])
            beam_end = (
                self.inset_centre[0] + _INSET_RADIUS * math.cos(angle),
                self.inset_centre[1] - _INSET_RADIUS * math.sin(angle),
            )
            pygame.draw.aaline(canvas, COLOURS["beam"], self.inset_centre, beam_end)
        small = self.fonts[17]  # the notes go in the top view's lower left corner, below the map's margin
        for i, note in enumerate(self.notes):
            canvas.blit(small.render(note, True, COLOURS["text"]), (12, SIZE[1] - 8 - 16 * (len(self.notes) - i)))

    # -- the static layer ----------------------------------------------------------------------
    def _static_layer(self, world_map: Map) -> Any:
        """Everything that only changes with the map: seabed, grid, obstacles, start, goal, panel frame."""
        pygame = self.pygame
        layer = pygame.Surface(SIZE)
        layer.fill(COLOURS["void"])
        width, height = world_map.size
        corner = self._pixels((0.0, height))
        extent = (round(width * self.scale), round(height * self.scale))
        pygame.draw.rect(layer, COLOURS["seabed"], (*corner, *extent))
        spacing = self._grid_spacing()
        for gx in np.arange(spacing, width, spacing):
            pygame.draw.line(layer, COLOURS["grid"], *self._pixels([(gx, 0.0), (gx, height)]).tolist())
        for gy in np.arange(spacing, height, spacing):
            pygame.draw.line(layer, COLOURS["grid"], *self._pixels([(0.0, gy), (width, gy)]).tolist())
        hull_radius = self.config.vehicle.hull_radius
        low = [o for o in world_map.obstacles if not world_map.collidable(o, hull_radius)]
        solid = [o for o in world_map.obstacles if world_map.collidable(o, hull_radius)]
        self._draw_low(layer, low)
        for obstacle in solid:
            self._shape(layer, obstacle, COLOURS["obstacle"], 0)
        pygame.draw.rect(layer, COLOURS["border"], (*corner, *extent), 2)
        self._draw_start_goal(layer, world_map)
        self._panel_frame(layer, world_map)
        self._draw_scale_bar(layer, spacing)
        return layer

    def _outline_layer(self, world_map: Map) -> Any:
        """Obstacle outlines, drawn over the sonar fan so that the true map shows through its echoes."""
        pygame = self.pygame
        layer = pygame.Surface(SIZE, pygame.SRCALPHA)
        hull_radius = self.config.vehicle.hull_radius
        for obstacle in world_map.obstacles:
            solid = world_map.collidable(obstacle, hull_radius)
            self._shape(layer, obstacle, COLOURS["obstacle_edge" if solid else "low_hatch"], 1)
        return layer

    def _grid_spacing(self) -> float:
        """The smallest of ... 1, 2, 5, 10, 20 ... metres that spaces grid lines at least 40 px apart."""
        least = 40 / self.scale
        decade = 10.0 ** math.floor(math.log10(least))
        return next(m * decade for m in (1, 2, 5, 10) if m * decade >= least)

    def _shape(self, surface: Any, obstacle: Any, colour: Any, width: int) -> None:
        """Fill (``width`` 0) or outline an obstacle; polygons are filled part by part, outlined whole."""
        pygame = self.pygame
        if isinstance(obstacle, Circle):
            radius = max(obstacle.radius * self.scale, 1.0)
            pygame.draw.circle(surface, colour, self._pixels((obstacle.x, obstacle.y)).tolist(), radius, width)
        elif width == 0:
            for part in obstacle.parts:
                pygame.draw.polygon(surface, colour, self._pixels(part).tolist())
        else:
            pygame.draw.polygon(surface, colour, self._pixels(obstacle.points).tolist(), width)

    def _draw_low(self, layer: Any, obstacles: list[Any]) -> None:
        """Low obstacles: a translucent fill with diagonal hatching, cut to their shapes through a mask."""
        pygame = self.pygame
        if not obstacles:
            return
        mask = pygame.Surface(SIZE, pygame.SRCALPHA)
        for obstacle in obstacles:
            self._shape(mask, obstacle, (255, 255, 255, 255), 0)
        hatch = pygame.Surface(SIZE, pygame.SRCALPHA)
        hatch.fill((*COLOURS["low"], 150))
        for start in range(-SIZE[1], SIZE[0], 6):
            pygame.draw.line(hatch, (*COLOURS["low_hatch"], 255), (start, 0), (start + SIZE[1], SIZE[1]))
        hatch.blit(mask, (0, 0), special_flags=pygame.BLEND_RGBA_MULT)
        layer.blit(hatch, (0, 0))

    def _draw_start_goal(self, layer: Any, world_map: Map) -> None:
        pygame = self.pygame
        goal = world_map.goal
        centre = self._pixels((goal.x, goal.y)).tolist()
        radius = max(goal.radius * self.scale, 4.0)
        fill = pygame.Surface((2 * radius + 2, 2 * radius + 2), pygame.SRCALPHA)
        pygame.draw.circle(fill, (*COLOURS["goal"], 60), (radius + 1, radius + 1), radius)
        layer.blit(fill, (centre[0] - radius - 1, centre[1] - radius - 1))
        pygame.draw.circle(layer, COLOURS["goal"], centre, radius, 2)
        for dx, dy in ((6, 0), (0, 6)):
            pygame.draw.line(layer, COLOURS["goal"], (centre[0] - dx, centre[1] - dy), (centre[0] + dx, centre[1] + dy))
        start = world_map.start
        at = self._pixels((start.x, start.y))
        ahead = at + 14 * np.array([math.cos(start.heading), -math.sin(start.heading)])
        pygame.draw.circle(layer, COLOURS["start"], at.tolist(), 6, 2)
        pygame.draw.line(layer, COLOURS["start"], at.tolist(), ahead.tolist(), 2)

    def _draw_scale_bar(self, layer: Any, length: float) -> None:
        """A bar of one grid spacing at the foot of the panel, where the sonar fan never covers it."""
        pygame = self.pygame
        left, row = _VIEW[0] + 20, SIZE[1] - 20
        right = left + round(length * self.scale)
        pygame.draw.line(layer, COLOURS["text"], (left, row), (right, row), 2)
        for end in (left, right):
            pygame.draw.line(layer, COLOURS["text"], (end, row - 4), (end, row + 4), 2)
        label = self.fonts[20].render(f"{length:g} m (grid)", True, COLOURS["text"])
        layer.blit(label, (right + 6, row - label.get_height() // 2))

    def _panel_frame(self, layer: Any, world_map: Map) -> None:
        """Panel background, titles, the inset's range rings, the colour bar and the legend."""
        pygame = self.pygame
        fonts = self.fonts
        left = _VIEW[0] + 20
        pygame.draw.rect(layer, COLOURS["panel"], (_VIEW[0], 0, SIZE[0] - _VIEW[0], SIZE[1]))
        pygame.draw.line(layer, COLOURS["border"], (_VIEW[0], 0), (_VIEW[0], SIZE[1]), 1)
        layer.blit(fonts[30].render("SparusMSIS-v0", True, COLOURS["text"]), (left, 16))
        layer.blit(fonts[20].render(f"map  {world_map.name}", True, COLOURS["dim"]), (left, 48))

        cx, cy = self.inset_centre
        layer.blit(fonts[20].render("sonar, bow up", True, COLOURS["dim"]), (left, cy - _INSET_RADIUS - 26))
        pygame.draw.circle(layer, (0, 0, 0), self.inset_centre, _INSET_RADIUS)
        sonar_range = self.config.sonar.range
        ring = 10.0 if sonar_range <= 60 else 25.0
        for r in np.arange(ring, sonar_range + 1e-9, ring):
            pygame.draw.circle(layer, COLOURS["grid"], self.inset_centre, r / sonar_range * _INSET_RADIUS, 1)
        label = fonts[17].render(f"{sonar_range:g} m", True, COLOURS["dim"])
        layer.blit(label, (cx + _INSET_RADIUS - label.get_width(), cy + _INSET_RADIUS - 8))
        pygame.draw.polygon(layer, COLOURS["hull"], [(cx, cy - 6), (cx - 3, cy + 4), (cx + 3, cy + 4)])

        top = cy + _INSET_RADIUS + 16
        bar = np.repeat(self.lut[None, :, :3], 12, axis=0)  # (rows, 256, 3): intensity along x
        bar_surface = pygame.transform.scale(
            pygame.surfarray.make_surface(np.ascontiguousarray(bar.transpose(1, 0, 2))), (SIZE[0] - _VIEW[0] - 40, 12)
        )
        layer.blit(fonts[17].render("echo intensity 0-255", True, COLOURS["dim"]), (left, top))
        layer.blit(bar_surface, (left, top + 16))

        legend = [
            ("obstacle", COLOURS["obstacle"]),
            ("low obstacle (passable)", COLOURS["low_hatch"]),
            ("goal / start", COLOURS["goal"]),
            ("trail", COLOURS["trail"]),
            ("detections (memory)", COLOURS["detection"]),
            ("detections (last step)", COLOURS["detection_new"]),
            ("vehicle / heading", COLOURS["hull"]),
        ]
        for i, (text, colour) in enumerate(legend):
            row = top + 44 + 22 * i
            pygame.draw.rect(layer, colour, (left, row + 2, 14, 12))
            layer.blit(fonts[20].render(text, True, COLOURS["text"]), (left + 24, row))
