"""The voxel grid of the casters (rsm_engine/render/voxels.py) and the gather's world-space
occlusion through it: the bits it sets for known geometry, its dilated levels, when it is
built again, the march against a dense march of the same grid, and the bounce against a
brute-force sum with exact visibility."""
import math

import moderngl
import numpy as np
import pytest

from rsm_engine.render import Camera, Instance, Material, Scene
from rsm_engine.render import gl as G
from rsm_engine.render import voxels as V
from rsm_engine.render.frame import Device
from rsm_engine.render.transforms import look_at, object_matrix, perspective
from tests.core.helpers import box, fast_settings, pixel_world, quad, spot
from tests.core.test_indirect_light import (SIZE, blocked_wall, floor_and_wall,
                                            segments_hit_box, wall_against_exact)

WHITE = Material("White", (0.8, 0.8, 0.8))


BOUNDS = (np.array([-2.0, -2.0, 0.0]), np.array([2.0, 2.0, 2.0]))  # thin_things' casters


def pole_place(n):
    """A point a quarter voxel past a voxel's corner, in x and y: the draws' pixel centres
    lie there at SUPERSAMPLE 2, half a voxel from it (farther than the pole reaches) at 1."""
    box_ = V.GridBox.around(BOUNDS, n)
    return box_.lo[:2] + (np.floor((np.array([1.0, 0.5]) - box_.lo[:2]) / box_.voxel)
                          + 0.25) * box_.voxel


def thin_things(n) -> Scene:
    """A 4 m floor; a wall 1 cm thick facing x and one facing y (thinner than a voxel,
    edge-on from above); a pole 1.5 cm across, which covers no voxel centre in any view
    unless the draws are finer than the grid."""
    px, py = pole_place(n)
    meshes = [quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor"), box((0.01, 3.0, 2.0), "WallX"),
              box((2.0, 0.01, 1.5), "WallY"), box((0.015, 0.015, 1.5), "Pole")]
    instances = [Instance(0, np.eye(4), (0,)), Instance(1, object_matrix((-1.0, 0.0, 1.0)), (0,)),
                 Instance(2, object_matrix((0.6, 1.2, 0.75)), (0,)),
                 Instance(3, object_matrix((px, py, 0.75)), (0,))]
    camera = Camera(look_at((0, -5, 1), (0, 0, 1)), perspective(0.5, 0.1, 50), 0.1, 50)
    return Scene(camera=camera, meshes=meshes, instances=instances, materials=[WHITE],
                 lights=[spot((0, 0, 3))])


def build(renderer, scene, n, max_texture=16384):
    ctx = renderer._context()
    batches, bounds = renderer.geometry.prepare(scene)
    device = Device(ctx, renderer.programs, renderer.targets, renderer.geometry,
                    renderer.voxels)
    try:
        return V.build_grid(device, batches, V.GridBox.around(bounds, n, max_texture))
    finally:
        renderer.geometry.end_frame()


def index(box_, p):
    return tuple(int(v) for v in np.floor((np.asarray(p) - box_.lo) / box_.voxel))


def test_grid_box_holds_the_bounds_in_cubic_voxels():
    box_ = V.GridBox.around((np.array([-2.0, -1.0, 0.0]), np.array([2.0, 1.0, 0.3])), 256)
    assert box_.counts[0] == 256 and all(c % 8 == 0 for c in box_.counts)
    assert box_.counts[2] < 32  # a flat scene gets few slices, not 256
    hi = box_.lo + box_.extent
    assert np.all(box_.lo < np.array([-2.0, -1.0, 0.0]) - box_.voxel)
    assert np.all(hi > np.array([2.0, 1.0, 0.3]) + box_.voxel)


@pytest.mark.parametrize("n", [128, 256])
def test_voxels_of_floor_thin_walls_and_pole(renderer, n):
    grid = build(renderer, thin_things(n), n)
    try:
        bits, b = grid.read(), grid.box
    finally:
        grid.release()
    assert np.allclose(b.lo, V.GridBox.around(BOUNDS, n).lo)
    h = b.voxel
    kz = index(b, (0, 0, 0))[2]  # the floor: one slice under every column over it
    assert all(bits[i, j, kz] for i, j in (index(b, (x, y, 0))[:2] for x in np.linspace(
        -1.9, 1.9, 9) for y in np.linspace(-1.9, 1.9, 9)))
    # The thin walls (the x and y draws, turned into z columns): no hole in their faces.
    i = index(b, (-1.0, 0, 0))[0]
    (_, j0, z0), (_, j1, z1) = index(b, (0, -1.4, 0.1)), index(b, (0, 1.4, 1.9))
    assert bits[i - 1:i + 2, j0:j1, z0:z1].any(axis=0).all()
    j = index(b, (0, 1.2, 0))[1]
    (i0, _, z0), (i1, _, z1) = index(b, (-0.3, 0, 0.1)), index(b, (1.5, 0, 1.4))
    assert bits[i0:i1, j - 1:j + 2, z0:z1].any(axis=1).all()
    # The pole, thinner than a voxel: present in every slice of its height.
    i, j = index(b, (*pole_place(n), 0))[:2]
    z0, z1 = index(b, (0, 0, 0.05))[2], index(b, (0, 0, 1.45))[2]
    assert bits[i - 1:i + 2, j - 1:j + 2, z0:z1].any(axis=(0, 1)).all()
    assert not bits[index(b, (0.5, -0.5, 1.0))]  # 10 cm from every surface: empty
    surfaces = (4 / h) ** 2 + 2 * (3 / h) * (2 / h) + 2 * (2 / h) * (1.5 / h) + 50 * 1.5 / h
    assert bits.sum() < 1.3 * surfaces


def test_without_finer_draws_the_pole_is_lost(renderer, monkeypatch):
    """Why the draws are twice as fine as the grid."""
    monkeypatch.setattr(V, "SUPERSAMPLE", 1)
    grid = build(renderer, thin_things(128), 128)
    try:
        bits, b = grid.read(), grid.box
    finally:
        grid.release()
    i, j = index(b, (*pole_place(128), 0))[:2]
    z0, z1 = index(b, (0, 0, 0.05))[2], index(b, (0, 0, 1.45))[2]
    assert not bits[i - 1:i + 2, j - 1:j + 2, z0:z1].any(axis=(0, 1)).all()


def dilate(bits, r):
    """Set where a set voxel lies within r (a cube), by shifting along each axis."""
    out = bits.copy()
    for axis in range(3):
        grown = out.copy()
        n = out.shape[axis]
        for offset in range(1, r + 1):
            for sign in (1, -1):
                shifted = np.roll(out, sign * offset, axis)
                keep = np.arange(n) >= offset if sign > 0 else np.arange(n) < n - offset
                grown |= shifted & keep.reshape([-1 if a == axis else 1 for a in range(3)])
        out = grown
    return out


def test_levels_are_the_voxels_grown_by_their_radii(renderer):
    grid = build(renderer, blocked_wall(), 64)
    try:
        bits = grid.read(0)
        for level, radius in enumerate(V.RADII[1:5], 1):
            np.testing.assert_array_equal(grid.read(level), dilate(bits, radius))
    finally:
        grid.release()


def test_the_grid_is_built_again_only_when_casters_move(renderer):
    scene = blocked_wall()
    settings = fast_settings(resolution=(32, 32), samples=16)
    renderer.render(scene, settings)
    builds = renderer.voxels.builds
    scene.camera = Camera(look_at((0.5, -6.0, 1.0), (0.0, 0.0, 1.0)),
                          perspective(0.4, 0.1, 50.0), 0.1, 50.0)
    result = renderer.render(scene, settings)  # the camera moved: the grid stays
    assert renderer.voxels.builds == builds and "Voxels" in result.timings
    scene.instances[2].matrix = object_matrix((0.1, 0, 1.0))  # the block moved
    renderer.render(scene, settings)
    assert renderer.voxels.builds == builds + 1
    renderer.render(scene, fast_settings(resolution=(32, 32), samples=16, voxel_resolution=64))
    assert renderer.voxels.builds == builds + 2
    renderer.render(scene, fast_settings(resolution=(32, 32), samples=16,
                                         occlusion_method="SCREEN"))
    assert renderer.voxels.builds == builds + 2  # not wanted: not built
    renderer.render(scene, settings)  # the viewport's two resolutions are both kept
    assert renderer.voxels.builds == builds + 2
    renderer.render(scene, fast_settings(resolution=(32, 32), samples=16, voxel_resolution=96))
    renderer.render(scene, settings)
    assert renderer.voxels.builds == builds + 3  # the third one replaced the oldest


PROBE = """
uniform sampler2D u_a;
uniform sampler2D u_b;
uniform int u_loop;
out vec4 out_visible;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 a = texelFetch(u_a, p, 0).xyz, b = texelFetch(u_b, p, 0).xyz;
    float sum = 0.0;
    for (int i = 0; i < u_loop; ++i) sum += voxel_visibility(a, b, 0.0);
    out_visible = vec4(sum / float(u_loop));
}
"""


def march(renderer, grid, a, b, loop=1, **defines):
    """voxel_trace.glsl's visibility of each segment a[i] -> b[i] (64 x 64 of them)."""
    ctx = renderer._context()
    source = G.load_source("voxel_trace.glsl", {**grid.defines(), **defines})[0] + PROBE
    program = ctx.program(vertex_shader=G.load_source("fullscreen.vert")[0],
                          fragment_shader=source)
    made = [program]

    def texture(points):
        t = ctx.texture((64, 64), 4, np.hstack([points, np.ones((len(points), 1))]).astype(
            "f4").tobytes(), dtype="f4")
        t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        made.append(t)
        return t

    try:
        for unit, (name, tex) in enumerate(dict(u_a=texture(a), u_b=texture(b),
                                                **grid.textures()).items()):
            tex.use(location=unit)
            program[name].value = unit
        for name, value in grid.uniforms().items():
            program[name].value = tuple(value) if np.ndim(value) else value
        program["u_voxel_steps"].value = 4000
        program["u_loop"].value = loop
        out = ctx.texture((64, 64), 4, dtype="f4")
        fbo = ctx.framebuffer([out])
        vao = ctx.vertex_array(program, [])
        made += [out, fbo, vao]
        fbo.use()
        vao.render(moderngl.TRIANGLES, vertices=3)
        return np.frombuffer(out.read(), np.float32).reshape(-1, 4)[:, 0]
    finally:
        for obj in made:
            obj.release()


def dense_march(grid, a, b):
    """numpy: each segment sampled at 1/8 voxel steps; blocked where a set voxel lies
    between the run of set ones it starts in and the run it ends in (voxel_trace.glsl)."""
    bits, box_ = grid.read(), grid.box
    steps = int(np.linalg.norm(b - a, axis=1).max() / box_.voxel * 8)
    t = np.linspace(0, 1, steps)[None, :, None]
    idx = np.floor((a[:, None] + t * (b - a)[:, None] - box_.lo) / box_.voxel).astype(int)
    hit = bits[tuple(np.clip(idx, 0, np.array(box_.counts) - 1).transpose(2, 0, 1))]
    open_ = np.ones(len(a), bool)
    for k, row in enumerate(hit):
        empty = np.flatnonzero(~row)
        if len(empty):
            open_[k] = not row[empty[0]:empty[-1] + 1].any()
    return open_


def test_march_agrees_with_a_dense_march_of_the_same_grid(renderer):
    """Segments from the wall behind the block to the floor, some past the block, some
    through it: the march skips no voxel a segment crosses and invents none (also inside a
    loop of calls, whose iterations llvmpipe counts together)."""
    grid = build(renderer, blocked_wall(), 128)
    rng = np.random.default_rng(1)
    n = 64 * 64
    a = np.stack([np.full(n, -1.95), rng.uniform(-1, 1, n), rng.uniform(0.1, 1.9, n)], 1)
    b = np.stack([rng.uniform(0.4, 2.0, n), rng.uniform(-1, 1, n), np.full(n, 0.05)], 1)
    try:
        dense = dense_march(grid, a, b)
        assert 0.2 < dense.mean() < 0.8  # both kinds of segment are there
        for loop in (1, 20):
            marched = march(renderer, grid, a, b, loop) > 0.5
            assert (marched != dense).mean() < 0.003, loop
    finally:
        grid.release()


def turned_wall() -> Scene:
    """A floor and a wall 1 cm thick turned 45 deg about z: its voxels are a diagonal chain,
    each touching the next only along an edge (every draw sees one slice a column)."""
    turn = np.eye(4)
    turn[:2, :2] = np.array([[1.0, -1.0], [1.0, 1.0]]) / math.sqrt(2.0)
    scene = thin_things(128)
    return Scene(camera=scene.camera, meshes=[quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor"),
                                              box((3.0, 0.01, 1.8), "Turned")],
                 instances=[Instance(0, np.eye(4), (0,)),
                            Instance(1, object_matrix((0.0, 0.0, 1.0)) @ turn, (0,))],
                 materials=[WHITE], lights=scene.lights)


def test_a_wall_turned_45_degrees_blocks_what_crosses_it(renderer):
    """Its voxels meet only along edges, so a segment across it often crosses only a
    corner of one voxel, a chord far under VOXEL_GRAZE: the crack test blocks every one."""
    grid = build(renderer, turned_wall(), 128)
    rng = np.random.default_rng(2)
    n = 64 * 64
    s, z = rng.uniform(-1.0, 1.0, n), rng.uniform(0.4, 1.6, n)
    on = np.stack([s, s, z], 1) / np.array([math.sqrt(2.0), math.sqrt(2.0), 1.0])
    across = np.array([0.4, -0.4, 0.0]) + rng.uniform(-0.1, 0.1, (n, 3))
    try:
        assert march(renderer, grid, on - across, on + across).max() < 0.5
        assert march(renderer, grid, on - across, on + across, VOXEL_GRAZES=1).max() < 0.5
    finally:
        grid.release()


def test_grazes_of_the_rounding_do_not_block(renderer):
    """Segments from the wall behind the block to the floor, against exact segment-box
    visibility: the grid's outward rounding blocks some that pass the block; the runs
    crossed for less than VOXEL_GRAZE voxels are let through, which removes a third of
    those false blocks at 64 voxels (0.037 -> 0.025 of the segments) and opens none that
    the block stops."""
    grid = build(renderer, blocked_wall(), 64)
    rng = np.random.default_rng(3)
    n = 64 * 64
    a = np.stack([np.full(n, -1.95), rng.uniform(-1, 1, n), rng.uniform(0.1, 1.9, n)], 1)
    b = np.stack([rng.uniform(0.4, 2.0, n), rng.uniform(-1, 1, n), np.full(n, 0.05)], 1)
    exact = ~segments_hit_box(a, b, np.array([-0.3, -0.3, 0.0]), np.array([0.3, 0.3, 2.0]))
    try:
        ours = march(renderer, grid, a, b, VOXEL_GRAZES=1) > 0.5
        every_run = march(renderer, grid, a, b) > 0.5
    finally:
        grid.release()
    false_blocks = (~ours & exact).mean()
    assert 0.02 < false_blocks < 0.75 * (~every_run & exact).mean()
    assert not (ours & ~exact).any() and not (every_run & ~exact).any()


def test_a_grid_wider_than_the_textures_lies_in_rows(renderer):
    """A grid whose codes would not fit one row of the GPU's textures (a 512-voxel cube:
    32768 texels; llvmpipe takes 16384) stacks its z groups in rows: the same voxels, the
    same levels, the same marches as one row."""
    wide = build(renderer, blocked_wall(), 128)
    rows = build(renderer, blocked_wall(), 128, max_texture=4 * 128 + 1)
    try:
        assert wide.box.row_shift is None and rows.box.row_shift == 2
        assert rows.codes.width <= 513 < wide.codes.width and rows.codes.height > 128
        np.testing.assert_array_equal(rows.empty_levels(), wide.empty_levels())
        assert rows.read().sum() > 1000  # the floor, the wall and the block are there
        rng = np.random.default_rng(2)
        n = 64 * 64
        a = np.stack([np.full(n, -1.95), rng.uniform(-1, 1, n), rng.uniform(0.1, 1.9, n)], 1)
        b = np.stack([rng.uniform(0.4, 2.0, n), rng.uniform(-1, 1, n), np.full(n, 0.05)], 1)
        np.testing.assert_array_equal(march(renderer, rows, a, b), march(renderer, wide, a, b))
    finally:
        wide.release()
        rows.release()


def test_voxel_resolution_512_renders_a_cube_shaped_room(renderer):
    """Voxel Resolution's maximum on a room as tall as it is wide: its grid (512 cubed)
    needs the rows on this GPU, and gives the bounce of a 256 grid within a few percent."""
    scene = blocked_wall()
    scene.meshes[1] = quad((-2, -1, 0), (0, 2, 0), (0, 0, 4), "Wall")  # 4 x 2 x 4 m
    out = {n: renderer.render(scene, fast_settings(resolution=(64, 48), samples=64,
                                                   voxel_resolution=n)).passes["Indirect"]
           for n in (256, 512)}
    box_ = renderer.voxels.grid.box
    assert box_.counts[0] == box_.counts[2] == 512
    assert abs(out[512].mean() / out[256].mean() - 1) < 0.05 and out[256].mean() > 0


def wall_sums(renderer, scene, **settings):
    """Summed bounce on the wall x = -2 at two rows, ours and a brute-force sum with exact
    segment-box visibility (tests/core/test_indirect_light.py)."""
    total, exact = wall_against_exact(renderer, scene, (40, 60), 3, **settings)
    return total[0], exact[0]


def test_voxel_occlusion_matches_exact_visibility(renderer):
    """The block between the lit floor and the wall: the screen-space test cannot see
    behind it, the voxel grid can (within 10% of exact visibility)."""
    scene = blocked_wall()
    screen, exact = wall_sums(renderer, scene, occlusion_method="SCREEN")
    voxels, _ = wall_sums(renderer, scene)
    for downscale in (1, 4):  # the dense gather, and the grid (with its listed pixels)
        grid, _ = wall_sums(renderer, scene, indirect_downscale=downscale,
                            small_frame_boost=False)
        assert grid == pytest.approx(exact, rel=0.1), downscale
    assert screen > 1.3 * exact
    assert voxels == pytest.approx(exact, rel=0.1)


def test_voxel_occlusion_leaves_an_open_view_and_its_crease_alone(renderer):
    """No occluder between the spot-lit floor and the wall: within 1% of no occlusion on
    the wall, and within 3% in the 5 cm beside the crease, where both surfaces' voxels
    meet (the runs at a segment's ends are the ends' own: voxel_trace.glsl)."""
    scene = floor_and_wall()
    settings = dict(resolution=SIZE, samples=1024, shadow_map_size=256)
    on = renderer.render(scene, fast_settings(**settings)).passes
    off = renderer.render(scene, fast_settings(indirect_occlusion=False, **settings)).passes
    depth = on["Depth"][..., 0]
    crease, wall = [], []
    for py in range(0, SIZE[1], 2):
        for px in range(20, 76, 2):
            x = pixel_world(scene, depth[py, px], px, py, SIZE)
            if abs(x[0]) < 1e-3 and abs(x[1]) < 0.8:
                (crease if x[2] < 0.05 else wall).append((py, px))
    assert len(crease) > 5 and len(wall) > 100
    for pixels, tolerance in ((wall, 0.01), (crease, 0.03)):
        rows, cols = np.array(pixels).T
        assert on["Indirect"][rows, cols].sum() == pytest.approx(
            off["Indirect"][rows, cols].sum(), rel=tolerance)


def test_without_glLogicOp_the_frame_falls_back_to_screen_space(renderer, monkeypatch):
    def no_logic_op(self, ctx):
        raise V.VoxelError("this OpenGL driver does not expose glLogicOp")
    renderer.voxels.release()
    monkeypatch.setattr(V.GlCalls, "__init__", no_logic_op)
    renderer.voxels._gl = None
    scene = blocked_wall()
    fallback = renderer.render(scene, fast_settings(resolution=(48, 48)))
    screen = renderer.render(scene, fast_settings(resolution=(48, 48), occlusion_method="SCREEN"))
    assert any("Screen Space" in w and "glLogicOp" in w for w in fallback.warnings)
    np.testing.assert_array_equal(fallback.passes["Indirect"], screen.passes["Indirect"])
