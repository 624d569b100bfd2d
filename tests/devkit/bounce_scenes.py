"""Core scenes (plain numpy, no bpy) whose surfaces of interest are lit only by the bounce,
for the structure metric of issue 14 (tests/devkit/bounce.py), and the halo room in numpy.
Each builder of SCENES takes the frame size and returns (Scene, mask_fn), where
mask_fn(world_positions, normals) says which pixels lie on the surface the metric reads."""
from __future__ import annotations

import math

import numpy as np

from rsm_engine.render import Camera, Instance, Light, Material, Scene
from rsm_engine.render.demo_scene import box, quad
from rsm_engine.render.transforms import light_matrix, look_at, object_matrix, perspective

WHITE = Material("White", (0.8, 0.8, 0.8))
GREY = Material("Grey", (0.5, 0.5, 0.5))


def _camera(eye, target, size, tan_half=math.tan(math.radians(30))):
    w, h = size
    return Camera(look_at(eye, target), perspective(tan_half, 0.05, 100.0, w / h), 0.05, 100.0)


def bounce_wall(size=(320, 240), light="SPOT"):
    """A 4 x 4 m floor (x in [0, 4]) and a 2.5 m wall at x = 0 facing +x. SPOT: a spot 2 m
    up at x = 1.5 lights a floor disc and none of the wall (its 2D map). POINT: a point
    light 0.3 m above the floor under a shade (a 6 cm square 1 cm above it that casts
    shadows but the camera does not see) lights the floor around it and, on the wall, only
    the band below 0.8 m (its cube map); the shade is small enough to stand in few paths
    from the lit floor to the wall (a few % of the wall's bounce, and world-space occlusion
    sees that). The metric reads the wall between 0.9 and 2.3 m."""
    floor = quad((0, -2, 0), (4, 0, 0), (0, 4, 0), "Floor")
    wall = quad((0, -2, 0), (0, 4, 0), (0, 0, 2.5), "Wall")  # normal +x
    meshes = [floor, wall]
    instances = [Instance(0, np.eye(4), (0,), name="Floor"),
                 Instance(1, np.eye(4), (0,), name="Wall")]
    if light == "SPOT":
        lights = [Light("SPOT", light_matrix((1.5, 0.0, 2.0), (0, 0, -1)), power=1500.0,
                        spot_size=math.radians(50), spot_blend=0.15, name="Spot")]
    else:
        lights = [Light("POINT", light_matrix((1.5, 0.0, 0.3), (0, 0, -1)), power=300.0,
                        name="Point")]
        meshes.append(box((0.06, 0.06, 0.01), "Shade"))
        instances.append(Instance(2, object_matrix((1.5, 0.0, 0.315)), (0,),
                                  visible_camera=False, name="Shade"))
    scene = Scene(camera=_camera((4.0, 0.0, 1.4), (0.0, 0.0, 1.4), size),
                  meshes=meshes, instances=instances, materials=[WHITE], lights=lights)

    def mask(p, n):
        return ((np.abs(p[..., 0]) < 1e-3) & (n[..., 0] > 0.99) & (p[..., 2] > 0.9)
                & (p[..., 2] < 2.3) & (np.abs(p[..., 1]) < 1.8))
    return scene, mask


def slab(lo, hi, name):
    """A box mesh between corners lo and hi, and its matrix."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return box(tuple(hi - lo), name), object_matrix(tuple((lo + hi) / 2))


def _room(slabs, camera, lights, extra=()) -> Scene:
    """Slabs (lo, hi, name) of white, and extra (mesh, matrix, name, material index)."""
    parts = [(*slab(lo, hi, name), name, 0) for lo, hi, name in slabs] + list(extra)
    meshes, instances, materials = [], [], [WHITE, GREY]
    for mesh, matrix, name, material in parts:
        meshes.append(mesh)
        instances.append(Instance(len(meshes) - 1, matrix, (material,), name=name))
    return Scene(camera=camera, meshes=meshes, instances=instances, materials=materials,
                 lights=lights)


def room_slabs(window=False, t=0.2):
    """A closed 4 x 4 x 2.5 m room of 0.2 m slabs (tests/devkit/scenes/_common.room); with
    ``window`` an opening y in (-0.7, 0.7), z in (1.0, 2.1) in the +x wall."""
    slabs = [((-2 - t, -2 - t, -t), (2 + t, 2 + t, 0.0), "Floor"),
             ((-2 - t, -2 - t, 2.5), (2 + t, 2 + t, 2.5 + t), "Ceiling"),
             ((-2 - t, -2 - t, 0.0), (-2.0, 2 + t, 2.5), "WallMinusX"),
             ((-2.0, -2 - t, 0.0), (2.0, -2.0, 2.5), "WallMinusY"),
             ((-2.0, 2.0, 0.0), (2.0, 2 + t, 2.5), "WallPlusY")]
    if not window:
        return slabs + [((2.0, -2 - t, 0.0), (2 + t, 2 + t, 2.5), "WallPlusX")]
    return slabs + [((2.0, -2 - t, 0.0), (2 + t, -0.7, 2.5), "WindowA"),
                    ((2.0, 0.7, 0.0), (2 + t, 2 + t, 2.5), "WindowB"),
                    ((2.0, -0.7, 0.0), (2 + t, 0.7, 1.0), "WindowSill"),
                    ((2.0, -0.7, 2.1), (2 + t, 0.7, 2.5), "WindowHead")]


def sun_room(size=(320, 240)):
    """The fidelity suite's sun room (tests/devkit/scenes/sun_room.py) in numpy: a closed
    room, the sun at 40 degrees through a window in the +x wall. The ceiling faces away from
    the sun: only the sunlit floor lights it. The camera looks up at the ceiling; the metric
    reads it away from the walls."""
    elevation = math.radians(40)
    sun = Light("SUN", light_matrix((6, 0, 5), (-math.cos(elevation), 0.0,
                                                -math.sin(elevation))),
                power=6.0, angle=math.radians(0.5), name="Sun")
    scene = _room(room_slabs(window=True), _camera((-1.2, -1.2, 0.6), (0.4, 0.3, 2.5), size),
                  [sun])

    def mask(p, n):
        return ((np.abs(p[..., 2] - 2.5) < 1e-3) & (n[..., 2] < -0.99)
                & (np.abs(p[..., 0]) < 1.8) & (np.abs(p[..., 1]) < 1.8))
    return scene, mask


# The halo room's boxes (tests/devkit/scenes/halo_room.py): lo, hi, turn about z (degrees).
HALO_BOXES = (((-1.15, -0.75, 0.0), (-0.55, -0.15, 0.6), 0.0),
              ((0.35, -0.95, 0.0), (0.95, -0.45, 0.9), 20.0),
              ((-0.45, 0.55, 0.0), (0.45, 0.95, 0.4), -10.0))


def halo_room(size=(320, 240)):
    """The halo room in numpy: the closed room, three boxes on the floor (the second grey),
    a point light; for timings (scripts/bench.py) and the core's tests."""
    boxes = []
    for k, (lo, hi, turn) in enumerate(HALO_BOXES):
        lo, hi = np.array(lo), np.array(hi)
        boxes.append((box(tuple(hi - lo), f"Box{k}"),
                      object_matrix(tuple((lo + hi) / 2), math.radians(turn)), f"Box{k}",
                      1 if k == 1 else 0))
    w, h = size
    camera = Camera(look_at((0.1, -1.85, 2.3), (-0.1, -0.2, 0.2)),
                    perspective(math.tan(math.radians(37)), 0.05, 100.0, w / h), 0.05, 100.0)
    light = Light("POINT", light_matrix((0.3, 0.4, 2.1), (0, 0, -1)), power=300.0,
                  name="Point")
    scene = _room(room_slabs(), camera, [light], boxes)

    def mask(p, n):  # the floor, away from the boxes
        return (np.abs(p[..., 2]) < 1e-3) & (n[..., 2] > 0.99)
    return scene, mask


SCENES = {
    "bounce_wall_spot": lambda size: bounce_wall(size, "SPOT"),
    "bounce_wall_point": lambda size: bounce_wall(size, "POINT"),
    "sun_room_ceiling": sun_room,
}


def world_positions(scene, depth, size) -> np.ndarray:
    """World position of every pixel centre (H, W, 3) from the Depth pass (view depth)."""
    w, h = size
    px, py = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    ndc = np.stack([px / w * 2 - 1, py / h * 2 - 1, np.zeros_like(px), np.ones_like(px)], -1)
    p = ndc @ np.linalg.inv(scene.camera.projection_matrix).T
    p = p[..., :3] / p[..., 3:]
    view = p / -p[..., 2:3] * depth[..., None]
    cam_to_world = np.linalg.inv(scene.camera.view_matrix)
    return view @ cam_to_world[:3, :3].T + cam_to_world[:3, 3]


def march_seed_frames(renderer, scene, size, seeds: int) -> np.ndarray:
    """The Indirect pass's luminance of `seeds` frames that differ only in the marches'
    random choices (indirect.frag's MARCH_SEED): (seeds, H, W), for bounce.march_noise."""
    from rsm_engine.render import Settings, indirect
    from .bounce import luminance
    out = []
    for seed in range(seeds):
        indirect.STUDY_DEFINES.update(MARCH_SEED=seed)
        try:
            res = renderer.render(scene, Settings(resolution=size, passes=("Indirect",)))
        finally:
            indirect.STUDY_DEFINES.clear()
        out.append(luminance(res.passes["Indirect"]))
    return np.array(out)


# -- the teeth along a wall's foot (scripts/study_teeth.py, tests/core/test_bounce_contact.py)
FOOT_SIZE = (480, 270)
FOOT_ALBEDO, FOOT_SUN = 0.8, 3.0
_FOOT_FLOOR = np.array([[0, -1, 0], [2, -1, 0], [2, 1, 0], [0, 1, 0.0]])  # wall at x = 0


def floor_form_factor(xl):
    """The foot scene's floor quad's form factor at wall points xl (..., 3) in the wall's
    frame, normal +x (Lambert's polygon formula)."""
    v = _FOOT_FLOOR[None] - xl.reshape(-1, 1, 3)
    u = v / np.linalg.norm(v, axis=-1, keepdims=True)
    un = np.roll(u, -1, axis=1)
    cr = np.cross(u, un)
    angle = np.arccos(np.clip((u * un).sum(-1), -1, 1))
    normal = cr / np.linalg.norm(cr, axis=-1, keepdims=True)
    return np.abs((angle * normal[..., 0]).sum(-1)) / (2 * math.pi)


def turned_foot(angle_deg=20.0, light="sun", spot_x=0.13):
    """A 2 m wall on a 2 x 2 m floor, both turned by angle_deg about z so the foot runs
    obliquely across the light map's lattice, seen from 1.6 m at FOOT_SIZE; a sun straight
    down (the floor's exitance uniform), or a spot spot_x in front of the wall (0: edge-on
    to it). Returns (scene, turn): turn takes the wall's frame to the world."""
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    turn = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    eye, target = turn[:3, :3] @ (1.6, 0.0, 0.25), turn[:3, :3] @ (0.0, 0.0, 0.05)
    lamp = (Light("SUN", light_matrix((0, 0, 10), (0, 0, -1)), power=FOOT_SUN)
            if light == "sun" else
            Light("SPOT", light_matrix(tuple(turn[:3, :3] @ (spot_x, 0.0, 1.97)), (0, 0, -1)),
                  power=150.0, spot_size=math.radians(130), spot_blend=0.3))
    meshes = [quad((0, -1, 0), (2, 0, 0), (0, 2, 0), "Floor"),
              quad((0, -1, 0), (0, 2, 0), (0, 0, 2), "Wall")]
    scene = Scene(camera=_camera(tuple(eye), tuple(target), FOOT_SIZE, math.tan(math.radians(16))),
                  meshes=meshes, instances=[Instance(0, turn, (0,)), Instance(1, turn, (0,))],
                  materials=[Material("White", (FOOT_ALBEDO,) * 3)], lights=[lamp])
    return scene, turn


def foot_teeth(scene, turn, result, bounce_map, light="sun", bands=(0, 0.5, 1, 2, 4, 8)):
    """Per height band on the wall (in bounce map texels, about: the map spans the scene's
    bounds): (pixels, mean, teeth) of the bounce over the floor's light on the wall (its
    form factor times the uniform exitance; with a spot each band's ratio over its mean),
    teeth the spread along the foot after a quartic trend."""
    bounce = result.passes["Indirect"][..., 0] * math.pi / FOOT_ALBEDO
    depth = result.passes["Depth"][..., 0]
    local = world_positions(scene, depth, FOOT_SIZE) @ turn[:3, :3]
    on_wall = ((np.abs(local[..., 0]) < 1e-3) & (np.abs(local[..., 1]) < 0.8)
               & (local[..., 2] < 0.25) & (depth > 0) & (depth < 40))
    scale = FOOT_ALBEDO * (FOOT_SUN if light == "sun" else 1.0)
    ratio = bounce[on_wall] / (scale * floor_form_factor(local[on_wall]))
    along, height = local[..., 1][on_wall], local[..., 2][on_wall]
    texel = 2.0 * math.sqrt(2) / bounce_map
    rows = []
    for lo, hi in zip(bands[:-1], bands[1:]):
        band = (height >= lo * texel) & (height < hi * texel)
        r = ratio[band] / (1.0 if light == "sun" else ratio[band].mean())
        trend = np.polyval(np.polyfit(along[band], r, 4), along[band])
        rows.append((int(band.sum()), float(r.mean()), float(np.std(r - trend))))
    return rows
