"""The scenario generator against exact geometry: depth, poses, stereo, masks, determinism."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from stillpoint.cli import main as cli
from stillpoint.errors import StillpointError
from stillpoint.io.trajectory_files import read_tum
from stillpoint.sim.generate import DEPTH_FACTOR, SimRequest, generate
from stillpoint.sim.motion import CameraPath, agent_position
from stillpoint.sim.render import CAMERAS, CameraModel, Renderer
from stillpoint.sim.scene import DEFAULT_SCENE, load_scene, parse_scene
from stillpoint.sim.textures import load_texture

SMALL = CameraModel(160, 120, 131.25, 131.25, 79.5, 59.5, 0.07, 0.05, 10.0, 0.007)
DEPTH_TOLERANCE_M = 1e-3


@pytest.fixture(scope="module")
def ideal(tmp_path_factory) -> Path:
    """A short noise-free ideal sequence with the TUM-like camera."""
    out = tmp_path_factory.mktemp("sim") / "ideal"
    generate(SimRequest(out, "ideal", "tum", frames=16, sensor_noise=False, jobs=1))
    return out


def poses_by_name(folder: Path) -> dict[str, np.ndarray]:
    trajectory = read_tum(folder / "groundtruth.txt")
    names = [line.split()[0] for line in (folder / "groundtruth.txt").read_text().splitlines()[1:]]
    return dict(zip(names, trajectory.poses_se3))


def inverse_depth_bilinear(depth: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1/z is affine in (u, v) on a plane, so its bilinear interpolation is exact there; `planar`
    flags samples whose 2x2 neighbourhood is one plane (no occlusion edge in between)."""
    u0, v0 = np.floor(u).astype(int), np.floor(v).astype(int)
    fu, fv = u - u0, v - v0
    q = [1.0 / depth[v0 + dv, u0 + du] for dv in (0, 1) for du in (0, 1)]
    planar = np.abs(q[0] + q[3] - q[1] - q[2]) < 1e-4
    value = (q[0] * (1 - fu) + q[1] * fu) * (1 - fv) + (q[2] * (1 - fu) + q[3] * fu) * fv
    return 1.0 / value, planar


@pytest.mark.slow
def test_static_pixels_reproject_onto_the_same_surface(ideal):
    camera = CAMERAS["tum"]
    names = sorted(p.stem for p in (ideal / "rgb").glob("*.png"))
    poses = poses_by_name(ideal)
    first, last = names[0], names[-1]
    depth_i = cv2.imread(str(ideal / "depth" / f"{first}.png"), cv2.IMREAD_UNCHANGED) / DEPTH_FACTOR
    depth_j = cv2.imread(str(ideal / "depth" / f"{last}.png"), cv2.IMREAD_UNCHANGED) / DEPTH_FACTOR
    colour_i = cv2.imread(str(ideal / "rgb" / f"{first}.png")).astype(np.float32) / 255
    colour_j = cv2.imread(str(ideal / "rgb" / f"{last}.png")).astype(np.float32) / 255
    v, u = np.mgrid[2 : camera.height - 2 : 3, 2 : camera.width - 2 : 3]
    z = depth_i[v, u]
    keep = z > 0
    u, v, z = u[keep], v[keep], z[keep]
    points_i = np.stack([(u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z], axis=1)
    T_ji = np.linalg.inv(poses[last]) @ poses[first]
    points_j = points_i @ T_ji[:3, :3].T + T_ji[:3, 3]
    uj = camera.fx * points_j[:, 0] / points_j[:, 2] + camera.cx
    vj = camera.fy * points_j[:, 1] / points_j[:, 2] + camera.cy
    inside = (points_j[:, 2] > 0) & (uj >= 1) & (vj >= 1) & (uj < camera.width - 2) & (vj < camera.height - 2)
    z_seen, planar = inverse_depth_bilinear(depth_j, uj[inside], vj[inside])
    _, planar_source = inverse_depth_bilinear(
        depth_i, u[inside].astype(float) + 0.5, v[inside].astype(float) + 0.5
    )
    checked = planar & planar_source
    errors = np.abs(z_seen[checked] - points_j[inside][checked, 2])
    assert checked.sum() > 3000
    assert np.percentile(errors, 99) < DEPTH_TOLERANCE_M
    assert np.median(errors) < 0.2 * DEPTH_TOLERANCE_M
    seen = cv2.remap(
        colour_j,
        uj[inside][checked].astype(np.float32).reshape(1, -1),
        vj[inside][checked].astype(np.float32).reshape(1, -1),
        cv2.INTER_LINEAR,
    )[0]
    source = colour_i[v[inside][checked], u[inside][checked]]
    assert np.median(np.abs(seen - source)) < 0.03  # same surface colour (texture mip level aside)


@pytest.mark.slow
def test_depth_png_holds_the_rendered_depth(ideal):
    scene = load_scene()
    camera = CAMERAS["tum"]
    name = sorted(p.stem for p in (ideal / "depth").glob("*.png"))[5]
    pose = poses_by_name(ideal)[name]
    rendered = Renderer(scene, camera).render(pose, float(name), agents=False)
    stored = (
        cv2.imread(str(ideal / "depth" / f"{name}.png"), cv2.IMREAD_UNCHANGED).astype(float) / DEPTH_FACTOR
    )
    assert np.abs(stored - rendered.depth).max() <= 0.5 / DEPTH_FACTOR + 1e-4


INTEGER_DISPARITY_PX = 5


def fronto_parallel_wall_scene(tmp_path: Path, distance: float) -> Path:
    """A camera at (2, 4) looking along +x at the wall x = 2 + distance, nothing in between."""
    scene = yaml.safe_load(DEFAULT_SCENE.read_text())
    scene["props"], scene["agents"] = [], []
    scene["room"]["size"] = [2.0 + distance, 8.0, 3.0]
    scene["room"]["walls"] = [{"texture": "gravel", "scale": 1.0}] * 4
    scene["route"] = {
        "waypoints": [[2.0, 4.0], [2.0 + distance / 2, 4.0]],
        "height": 1.5,
        "speed": 0.5,
        "sway_deg": 0.0,
        "bob_m": 0.0,
    }
    path = tmp_path / "wall.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


def test_stereo_disparity_of_a_plane_is_fx_b_over_z(tmp_path):
    camera = CAMERAS["tum"]
    distance = camera.fx * camera.baseline / INTEGER_DISPARITY_PX  # 7.35 m: a whole-pixel disparity
    scene = load_scene(fronto_parallel_wall_scene(tmp_path, distance))
    renderer = Renderer(scene, camera)
    pose = CameraPath(scene.route).pose(0.0)
    left = renderer.render(pose, 0.0)
    right = renderer.render(pose, 0.0, offset_x=camera.baseline)
    rows, cols = slice(180, 300), slice(170, 470)  # the wall only (the ceiling starts above row 150)
    assert np.allclose(left.depth[rows, cols], distance, atol=1e-5)
    grey = [cv2.cvtColor(image.colour, cv2.COLOR_RGB2GRAY).astype(np.float64) for image in (left, right)]

    def ssd(shift: float) -> float:
        # the right image sampled at u - shift, compared with the left image at u
        xs = np.arange(cols.start, cols.stop, dtype=np.float32) - shift
        map_x = np.tile(xs, (rows.stop - rows.start, 1))
        map_y = np.repeat(np.arange(rows.start, rows.stop, dtype=np.float32)[:, None], len(xs), axis=1)
        moved = cv2.remap(grey[1].astype(np.float32), map_x, map_y, cv2.INTER_LINEAR)
        return float(np.sum((moved - grey[0][rows, cols]) ** 2))

    # The same surface point is exactly d = fx b / z pixels to the left in the right image ...
    assert ssd(INTEGER_DISPARITY_PX) < 1e-6 * ssd(INTEGER_DISPARITY_PX - 1)
    # ... and the sub-pixel minimum of the matching cost lies on it.
    before, at, after = (ssd(INTEGER_DISPARITY_PX + k) for k in (-1, 0, 1))
    offset = 0.5 * (before - after) / (before - 2 * at + after)
    assert abs(offset) < 0.05


def test_masks_are_exactly_the_people_pixels():
    scene = load_scene()
    renderer = Renderer(scene, SMALL)
    path = CameraPath(scene.route)
    seen_people = 0
    for t in (0.5, 3.0, 8.5):
        pose = path.pose(t)
        with_people = renderer.render(pose, t, agents=True)
        without = renderer.render(pose, t, agents=False)
        in_front = with_people.depth < without.depth - 1e-6
        assert np.array_equal(with_people.instance > 0, in_front)
        static = with_people.instance == 0
        assert np.array_equal(with_people.colour[static], without.colour[static])
        seen_people += int((with_people.instance > 0).sum())
    assert seen_people > 100


def file_hashes(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != "sim.json"
    }


@pytest.mark.slow
def test_same_seed_same_files_and_scenarios_share_route_and_time(tmp_path):
    a, b, c, d = (tmp_path / n for n in "abcd")
    generate(SimRequest(a, "dynamic", "reference", frames=3, seed=4, jobs=1))
    generate(SimRequest(b, "dynamic", "reference", frames=3, seed=4, jobs=2))
    generate(SimRequest(c, "dynamic", "reference", frames=3, seed=5, jobs=1))
    generate(SimRequest(d, "low_light", "reference", frames=3, seed=4, jobs=1))
    assert file_hashes(a) == file_hashes(b)  # parallel rendering changes nothing
    assert file_hashes(a)["rgb/0.000000.png"] != file_hashes(c)["rgb/0.000000.png"]
    for name in ("groundtruth.txt", "rgb.txt", "depth.txt"):
        assert (a / name).read_text() == (d / name).read_text()


def test_stereo_layout_with_config_and_masks(tmp_path, binary):
    import subprocess

    out = tmp_path / "stereo"
    generate(SimRequest(out, "dynamic", "reference", frames=3, stereo=True, jobs=1))
    for sub in ("left", "right", "depth", "mask"):
        assert len(list((out / sub).glob("*.png"))) == 3
    result = subprocess.run(
        [str(binary), "--config", str(out / "camera.yaml"), "--dataset", str(out), "--dry-run"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert (
        "3 stereo pairs" in result.stdout
        and "rectified pair: fx 477.225 px, baseline 0.0700 m" in result.stdout
    )
    assert cv2.imread(str(out / "left" / "0.000000.png")).shape == (540, 540, 3)


def test_monocular_layout_is_read_by_the_dry_run_and_the_evaluation(tmp_path, binary):
    from conftest import run_binary
    from stillpoint.io.datasets import find_groundtruth, frame_timestamps

    out = tmp_path / "mono"
    record = generate(SimRequest(out, "ideal", "reference", frames=3, monocular=True, jobs=1))
    assert record["monocular"] is True and not (out / "left").exists()
    assert [line.split() for line in (out / "frames.txt").read_text().splitlines()[1:]] == [
        [f"{i / 30:.6f}", f"rgb/{i / 30:.6f}.png"] for i in range(3)
    ]
    assert np.allclose(frame_timestamps(out), [0.0, 1 / 30, 2 / 30], atol=1e-6)
    assert find_groundtruth(out) == out / "groundtruth.txt"
    result = run_binary(binary, "--config", str(out / "camera.yaml"), "--dataset", str(out), "--dry-run")
    assert result.returncode == 0, result.stderr
    assert "sensor:       monocular" in result.stdout and "ground truth: yes" in result.stdout
    with pytest.raises(StillpointError, match="exclude each other"):
        generate(SimRequest(tmp_path / "both", frames=1, stereo=True, monocular=True))


def test_route_loops_back_and_people_walk_and_pause():
    scene = load_scene()
    path = CameraPath(scene.route)
    start, end = path.pose(0.0), path.pose(path.duration - 1e-9)
    assert np.linalg.norm(start[:3, 3] - end[:3, 3]) < 1e-6
    rotation = start[:3, :3]
    assert np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-12)
    speeds = [
        np.linalg.norm(path.pose(t + 0.01)[:3, 3] - path.pose(t)[:3, 3]) / 0.01 for t in np.arange(0, 40, 0.5)
    ]
    bob_speed = 2 * math.pi * scene.route.bob_m / 2.0  # the vertical bob adds a little
    assert max(speeds) < 1.5 * scene.route.speed + bob_speed  # eased (smoothstep peaks at 1.5x), no jumps
    walker = scene.agents[0]
    walk = math.dist(*walker.path) / walker.speed
    assert agent_position(walker, walk + 0.5 * walker.pause - walker.start) == pytest.approx(walker.path[1])


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda s: s.update(colour="red"), "scene: unknown key 'colour'"),
        (lambda s: s["props"][0].update(texture="marble"), "props[0].texture: unknown texture 'marble'"),
        (lambda s: s["route"].update(waypoints=[[1.0, 1.0]]), "route.waypoints: needs at least 2 points"),
        (lambda s: s["room"].pop("floor"), "room.floor: missing"),
        (lambda s: s["agents"][0].update(texture="brick"), "expected a person:<name> texture"),
        (lambda s: s["lights"][0].update(intensity="bright"), "lights[0].intensity: expected a number"),
    ],
)
def test_bad_scene_files_are_reported(edit, fragment):
    scene = yaml.safe_load(DEFAULT_SCENE.read_text())
    edit(scene)
    with pytest.raises(StillpointError) as raised:
        parse_scene(scene)
    assert fragment in str(raised.value)


def test_people_textures_and_unknown_names():
    for name in ("person:astronaut", "person:cameraman"):
        texture = load_texture(name)
        assert 0.2 < texture.alpha.mean() < 0.7
    with pytest.raises(StillpointError, match="unknown texture"):
        load_texture("velvet")


def test_cli_generates_and_reports(tmp_path, capsys):
    out = tmp_path / "cli"
    assert (
        cli.main(["sim", "--scenario", "low_texture", "--frames", "2", "--out", str(out), "--jobs", "1"]) == 0
    )
    printed = capsys.readouterr().out
    assert "scenario: low_texture" in printed and "frames/s" in printed
    assert (out / "camera.yaml").is_file() and (out / "sim.json").is_file()
    with pytest.raises(SystemExit):
        cli.main(["sim", "--scenario", "foggy", "--out", str(tmp_path / "x")])
    assert not (tmp_path / "x").exists()


def test_reuse_keeps_a_matching_output_and_regenerates_otherwise(tmp_path):
    out = tmp_path / "seq"
    generate(SimRequest(out, "ideal", "reference", frames=2, jobs=1))
    marker = out / "rgb" / "0.000000.png"
    stamp = marker.stat().st_mtime_ns
    assert generate(SimRequest(out, "ideal", "reference", frames=2, jobs=1, reuse=True))["reused"] is True
    assert marker.stat().st_mtime_ns == stamp
    record = generate(SimRequest(out, "ideal", "reference", frames=3, jobs=1, reuse=True))
    assert "reused" not in record and len(list((out / "rgb").glob("*.png"))) == 3


def test_an_existing_output_is_replaced_only_when_asked(tmp_path, capsys):
    out = tmp_path / "seq"
    arguments = ["sim", "--scenario", "ideal", "--frames", "2", "--out", str(out), "--jobs", "1"]
    assert cli.main(arguments) == 0
    (out / "stale.txt").write_text("from an older run")
    assert cli.main(arguments) == 1  # neither --force nor --reuse: refused, nothing touched
    assert "already exists; --force replaces it whole" in capsys.readouterr().err
    assert (out / "stale.txt").is_file()
    assert cli.main([*arguments, "--reuse"]) == 0  # the same options: kept as it is
    assert (out / "stale.txt").is_file()
    assert cli.main([*arguments, "--force"]) == 0  # replaced whole: no old file survives
    assert not (out / "stale.txt").exists() and len(list((out / "rgb").glob("*.png"))) == 2
    assert "enabled: false" in (out / "camera.yaml").read_text()  # says what it does about masking


def cast_scene(name: str):
    from stillpoint.sim.generate import SCENARIOS, scenario_scene

    return scenario_scene(load_scene(), SCENARIOS[name])


def labels(name: str, frames: int = 300) -> dict[int, list[int]]:
    from stillpoint.sim.generate import instance_labels

    record = instance_labels(cast_scene(name), SimRequest(Path("unused"), name, "tum", frames=frames))
    return {instance["id"]: instance["moving"] for instance in record["instances"]}


def test_static_people_are_labelled_static_and_the_late_walker_from_when_he_walks():
    moving = labels("static_people")
    assert not any(moving[1]) and not any(moving[2])  # standing / sitting, shifting 2-3 cm
    walker = moving[3]  # idle until 5 s: frame 150 at 30 Hz
    assert not any(walker[:150]) and all(walker[151:250])


def test_a_pushed_box_moves_while_pushed_and_rests_after_and_a_carried_box_moves_with_its_carrier():
    moving = labels("pushed_object")
    pushed = moving[3]  # from 2 s, 2.2 m at 0.5 m/s: frames 60..192
    assert not any(pushed[:60]) and all(pushed[61:192]) and not any(pushed[193:])
    assert all(moving[1][61:192])  # its pusher walks with it ...
    assert any(moving[1][193:])  # ... and walks on after leaving it
    assert moving[4] == moving[2]  # the carried box moves exactly when its carrier does


def test_object_masks_hold_the_boxes_and_people_masks_only_the_people():
    scene = cast_scene("pushed_object")
    renderer = Renderer(scene, SMALL)
    path = CameraPath(scene.route)
    people, boxes = len(scene.agents), len(scene.movers)
    seen = set()
    for t in (1.0, 3.3, 5.0):
        pose = path.pose(t)
        rendering = renderer.render(pose, t, agents=True)
        without = renderer.render(pose, t, agents=False)
        in_front = rendering.depth < without.depth - 1e-6
        assert np.array_equal(rendering.instance > 0, in_front)  # people and boxes, exactly
        seen |= set(np.unique(rendering.instance).tolist())
    assert seen == set(range(people + boxes + 1))  # 0, both people, both boxes


def test_a_scenario_whose_cast_the_scene_lacks_is_named(tmp_path):
    scene_file = tmp_path / "scene.yaml"
    data = yaml.safe_load(DEFAULT_SCENE.read_text())
    del data["casts"]
    scene_file.write_text(yaml.safe_dump(data))
    with pytest.raises(StillpointError, match="needs the cast 'pushed_object'"):
        generate(SimRequest(tmp_path / "out", "pushed_object", "tum", frames=2, scene=scene_file))
    data["casts"] = {
        "x": {"agents": [], "movers": [{"size": [1, 1, 1], "texture": "coins", "height": 1, "carried_by": 3}]}
    }
    scene_file.write_text(yaml.safe_dump(data))
    with pytest.raises(StillpointError, match="carried_by: expected an agent index below 0"):
        load_scene(scene_file)


@pytest.mark.slow
def test_the_new_scenarios_write_instances_and_object_masks(tmp_path):
    out = tmp_path / "pushed"
    record = generate(SimRequest(out, "pushed_object", "tum", frames=4, stereo=True, jobs=1))
    assert record["people"] == 2 and record["objects"] == 2
    instances = json.loads((out / "instances.json").read_text())
    assert [i["class"] for i in instances["instances"]] == ["person", "person", "box", "box"]
    assert len(list((out / "object_mask").glob("*.png"))) == 4 and (out / "right").is_dir()
    ideal = generate(SimRequest(tmp_path / "ideal", "ideal", "tum", frames=2, jobs=1))
    assert "objects" not in ideal and not (tmp_path / "ideal" / "instances.json").exists()
