"""Scene descriptions: a room, props, lights, moving people and a camera route, read from YAML
with every problem reported at once (unknown keys, bad values, unknown textures)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from stillpoint.errors import StillpointError
from stillpoint.io.yaml_files import load_yaml
from stillpoint.sim.textures import texture_names

SCENES_DIR = Path(__file__).with_name("scenes")
DEFAULT_SCENE = SCENES_DIR / "room.yaml"


@dataclass
class Surface:
    texture: str
    scale: float  # metres per texture repeat


@dataclass
class Prop:
    center: tuple[float, float, float]  # [m] world (z up)
    size: tuple[float, float, float]  # [m] along the prop's own x, y, z
    yaw: float  # [deg] about z
    surface: Surface


@dataclass
class Light:
    position: tuple[float, float, float]
    intensity: float


@dataclass
class Agent:
    """A person: a cut-out photograph on a vertical billboard that turns to face the camera,
    walking along `path` (x, y) at `speed`, pausing `pause` seconds at each end, back and forth."""

    texture: str
    width: float  # [m]
    bottom: float  # [m] height of the picture's lower edge
    top: float  # [m] height of the picture's upper edge
    speed: float  # [m/s]
    path: list[tuple[float, float]]
    pause: float  # [s]
    start: float  # [s] time offset along the walk
    idle_until: float = 0.0  # [s] stands at the path's first point until then, then walks
    fidget_m: float = 0.0  # [m] while standing: a slow sideways shift of this amplitude


@dataclass
class Mover:
    """A box that is not a person (no COCO class a masker is told about): pushed along `path` at
    `speed` from time `start` and left at the end, or, with `carried_by` (an agent's index in the
    same cast), carried at `offset` (x, y) from that agent and `height` above the floor."""

    size: tuple[float, float, float]  # [m] along the box's own x, y, z
    yaw: float  # [deg] about z
    surface: Surface
    height: float  # [m] of the box's centre
    path: list[tuple[float, float]]
    speed: float = 0.0  # [m/s]
    start: float = 0.0  # [s]
    carried_by: int | None = None
    offset: tuple[float, float] = (0.0, 0.0)


@dataclass
class Cast:
    """Who is in the room in a scenario: people, and objects that move."""

    agents: list[Agent]
    movers: list[Mover] = field(default_factory=list)


@dataclass
class Route:
    waypoints: list[tuple[float, float]]  # (x, y) corners; the route returns to the first
    height: float  # [m] camera height
    speed: float  # [m/s] on straight runs
    turn_rate: float  # [deg/s] turning on the spot at corners
    sway_deg: float  # [deg] amplitude of the gentle yaw/pitch sway while moving
    bob_m: float = 0.02  # [m] amplitude of the vertical bob


@dataclass
class Scene:
    room_size: tuple[float, float, float] | None  # None: no room (people only, for compositing)
    walls: list[Surface]  # x = 0, x = max, y = 0, y = max
    floor: Surface
    ceiling: Surface
    props: list[Prop]
    lights: list[Light]
    ambient: float
    agents: list[Agent]
    route: Route
    source: Path | None = field(default=None)
    movers: list[Mover] = field(default_factory=list)
    casts: dict[str, Cast] = field(default_factory=dict)  # scenario casts besides `agents` (walkers)


class _Fields:
    """Reads one mapping of the YAML file, recording problems under its path."""

    def __init__(self, data: Any, where: str, problems: list[str]):
        self.where, self.problems = where, problems
        if not isinstance(data, dict):
            problems.append(f"{where}: expected a mapping")
            data = {}
        self.data, self.used = data, set()

    def _get(self, key: str, default: Any, required: bool) -> Any:
        self.used.add(key)
        if key not in self.data:
            if required:
                self.problems.append(f"{self.where}.{key}: missing")
            return default
        return self.data[key]

    def number(
        self, key: str, default: float | None = None, minimum: float | None = None, required: bool = False
    ) -> float:
        value = self._get(key, default, required or default is None)
        if value is None:
            return 0.0
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.problems.append(f"{self.where}.{key}: expected a number, got {value!r}")
            return default or 0.0
        if minimum is not None and value < minimum:
            self.problems.append(f"{self.where}.{key}: expected >= {minimum}, got {value}")
        return float(value)

    def vector(self, key: str, length: int, default: Any = None) -> tuple[float, ...]:
        value = self._get(key, default, default is None)
        if value is None:
            return (0.0,) * length
        if not (
            isinstance(value, list)
            and len(value) == length
            and all(isinstance(v, (int, float)) for v in value)
        ):
            self.problems.append(f"{self.where}.{key}: expected a list of {length} numbers, got {value!r}")
            return (0.0,) * length
        return tuple(float(v) for v in value)

    def points(self, key: str, minimum: int) -> list[tuple[float, float]]:
        value = self._get(key, None, True)
        if value is None:
            return []
        if not isinstance(value, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(c, (int, float)) for c in p) for p in value
        ):
            self.problems.append(f"{self.where}.{key}: expected a list of [x, y] points")
            return []
        if len(value) < minimum:
            self.problems.append(f"{self.where}.{key}: needs at least {minimum} points, got {len(value)}")
        return [(float(x), float(y)) for x, y in value]

    def texture(self, key: str = "texture") -> str:
        value = self._get(key, None, True)
        if value is None:
            return "plain"
        if value not in texture_names():
            self.problems.append(
                f"{self.where}.{key}: unknown texture '{value}' (known: {', '.join(texture_names())})"
            )
        return str(value)

    def child(self, key: str, default: Any = None) -> Any:
        return self._get(key, default, default is None)

    def finish(self) -> None:
        for key in self.data:
            if key not in self.used:
                self.problems.append(
                    f"{self.where}: unknown key '{key}' (valid: {', '.join(sorted(self.used))})"
                )


def _surface(data: Any, where: str, problems: list[str]) -> Surface:
    fields = _Fields(data, where, problems)
    surface = Surface(fields.texture(), fields.number("scale", 1.0, minimum=0.01))
    fields.finish()
    return surface


def _agents(data: Any, where: str, problems: list[str]) -> list[Agent]:
    agents = []
    for i, item in enumerate(data or []):
        fields = _Fields(item, f"{where}[{i}]", problems)
        agent = Agent(
            fields.texture(),
            fields.number("width", minimum=0.05),
            fields.number("bottom", minimum=0.0),
            fields.number("top", minimum=0.1),
            fields.number("speed", minimum=0.0),
            fields.points("path", 1),
            fields.number("pause", 0.0, minimum=0.0),
            fields.number("start", 0.0),
            fields.number("idle_until", 0.0, minimum=0.0),
            fields.number("fidget_m", 0.0, minimum=0.0),
        )
        if agent.top <= agent.bottom:
            problems.append(f"{where}[{i}]: top ({agent.top}) must be above bottom ({agent.bottom})")
        if not agent.texture.startswith("person:"):
            problems.append(f"{where}[{i}].texture: expected a person:<name> texture, got '{agent.texture}'")
        fields.finish()
        agents.append(agent)
    return agents


def _movers(data: Any, where: str, agent_count: int, problems: list[str]) -> list[Mover]:
    movers = []
    for i, item in enumerate(data or []):
        fields = _Fields(item, f"{where}[{i}]", problems)
        carried = fields.child("carried_by", -1)
        if not isinstance(carried, int) or isinstance(carried, bool) or carried >= agent_count:
            problems.append(
                f"{where}[{i}].carried_by: expected an agent index below {agent_count}, got {carried!r}"
            )
            carried = -1
        mover = Mover(
            fields.vector("size", 3),
            fields.number("yaw", 0.0),
            Surface(fields.texture(), fields.number("scale", 1.0, minimum=0.01)),
            fields.number("height", minimum=0.0),
            fields.points("path", 1) if carried < 0 else [],
            fields.number("speed", 0.0, minimum=0.0),
            fields.number("start", 0.0, minimum=0.0),
            None if carried < 0 else carried,
            tuple(fields.vector("offset", 2, [0.0, 0.0])),
        )
        if mover.surface.texture.startswith("person:"):
            problems.append(f"{where}[{i}].texture: a mover is an object, not a person texture")
        fields.finish()
        movers.append(mover)
    return movers


def parse_scene(data: Any, source: Path | None = None) -> Scene:
    problems: list[str] = []
    top = _Fields(data, "scene", problems)
    room = _Fields(top.child("room"), "room", problems)
    size = room.vector("size", 3)
    walls_data = room.child("walls")
    if isinstance(walls_data, dict):
        walls_data = [walls_data] * 4
    if not (isinstance(walls_data, list) and len(walls_data) == 4):
        problems.append("room.walls: expected one surface or a list of 4 (x=0, x=max, y=0, y=max)")
        walls_data = [{"texture": "plain"}] * 4
    walls = [_surface(w, f"room.walls[{i}]", problems) for i, w in enumerate(walls_data)]
    floor = _surface(room.child("floor"), "room.floor", problems)
    ceiling = _surface(room.child("ceiling"), "room.ceiling", problems)
    room.finish()
    props = []
    for i, item in enumerate(top.child("props", []) or []):
        fields = _Fields(item, f"props[{i}]", problems)
        props.append(
            Prop(
                fields.vector("center", 3),
                fields.vector("size", 3),
                fields.number("yaw", 0.0),
                Surface(fields.texture(), fields.number("scale", 1.0, minimum=0.01)),
            )
        )
        fields.finish()
    lights = []
    for i, item in enumerate(top.child("lights", []) or []):
        fields = _Fields(item, f"lights[{i}]", problems)
        lights.append(Light(fields.vector("position", 3), fields.number("intensity", 1.0, minimum=0.0)))
        fields.finish()
    agents = _agents(top.child("agents", []), "agents", problems)
    casts = {}
    casts_data = top.child("casts", {}) or {}
    if not isinstance(casts_data, dict):
        problems.append("casts: expected a mapping of cast names to {agents, movers}")
        casts_data = {}
    for name, data in casts_data.items():
        cast = _Fields(data, f"casts.{name}", problems)
        cast_agents = _agents(cast.child("agents", []), f"casts.{name}.agents", problems)
        movers = _movers(cast.child("movers", []), f"casts.{name}.movers", len(cast_agents), problems)
        cast.finish()
        casts[str(name)] = Cast(cast_agents, movers)
    route_fields = _Fields(top.child("route"), "route", problems)
    route = Route(
        route_fields.points("waypoints", 2),
        route_fields.number("height", minimum=0.05),
        route_fields.number("speed", minimum=0.01),
        route_fields.number("turn_rate", 90.0, minimum=1.0),
        route_fields.number("sway_deg", 2.0, minimum=0.0),
        route_fields.number("bob_m", 0.02, minimum=0.0),
    )
    route_fields.finish()
    ambient = top.number("ambient", 0.4, minimum=0.0)
    top.finish()
    where = f"{source}: " if source else ""
    if problems:
        raise StillpointError(f"{where}{len(problems)} problem(s) in the scene:\n  " + "\n  ".join(problems))
    return Scene(size, walls, floor, ceiling, props, lights, ambient, agents, route, source, casts=casts)


def load_scene(path: Path = DEFAULT_SCENE) -> Scene:
    path = Path(path)
    return parse_scene(load_yaml(path, "scene file"), path)
