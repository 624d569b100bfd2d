"""The core never crashes, hangs or returns NaN on bad input; failures are one clear error."""
import math
import shutil

import numpy as np
import pytest

from rsm_engine.render import (GLUnavailableError, Light, Mesh, RenderError, Scene,
                               ShaderCompileError)
from rsm_engine.render import gl
from rsm_engine.render.demo_scene import BLOCK, cornell_box, wall_slabs
from rsm_engine.render.renderer import Renderer
from rsm_engine.render.transforms import light_matrix, look_at, perspective

from tests.core.helpers import fast_settings, plane_scene, point, spot, sun, top_camera


def all_finite(res):
    for name, img in res.passes.items():
        assert np.isfinite(img).all(), name
    for name in ("Combined", "Direct", "Indirect"):
        assert res.passes[name].min() >= 0.0, name


def test_missing_egl_is_one_clear_error(monkeypatch):
    monkeypatch.setenv(gl.BACKEND_ENV, "no_such_backend")
    with pytest.raises(GLUnavailableError) as err:
        Renderer().render(cornell_box((8, 8)), fast_settings(resolution=(8, 8)))
    assert "OpenGL" in str(err.value) and "no_such_backend" in str(err.value)


def test_shader_error_names_file_and_line(monkeypatch, tmp_path):
    shutil.copytree(gl.SHADER_DIR, tmp_path / "shaders")
    broken = tmp_path / "shaders" / "direct.frag"
    lines = broken.read_text().splitlines()
    line = lines.index("void main() {") + 2  # 1-based: the first line of main's body
    lines[line - 1] = "    this is not glsl;"
    broken.write_text("\n".join(lines))
    monkeypatch.setattr(gl, "SHADER_DIR", tmp_path / "shaders")
    with pytest.raises(ShaderCompileError) as err:
        Renderer().render(cornell_box((8, 8)), fast_settings(resolution=(8, 8)))
    assert f"direct.frag:{line}" in str(err.value)


def test_empty_scene_gives_the_world_colour(renderer):
    scene = Scene(camera=top_camera(), lights=[sun()])
    scene.world.color = (0.2, 0.3, 0.4)
    res = renderer.render(scene, fast_settings())
    assert np.allclose(res.passes["Combined"][..., :3], [0.2, 0.3, 0.4])
    all_finite(res)


def test_no_lights_is_ambient_and_emission_only(renderer):
    scene = plane_scene(sun())
    scene.lights = []
    scene.world.color = (0.1, 0.1, 0.1)
    res = renderer.render(scene, fast_settings())
    assert res.passes["Combined"][32, 32, :3] == pytest.approx([0.08] * 3, rel=1e-4)


def test_non_finite_and_degenerate_geometry_is_dropped(renderer):
    pos = np.array([[0, 0, 1], [1, 0, 1], [0, 1, 1], [np.nan, 0, 1], [np.inf, 1, 1],
                    [0, 0, 1], [0, 0, 1]], np.float32)
    nrm = np.array([[0, 0, 1]] * 5 + [[0, 0, 0]] * 2, np.float32)
    idx = np.array([[0, 1, 2], [0, 3, 4], [0, 5, 6], [1, 1, 1]], np.uint32)
    bad = Mesh("Bad", pos, nrm, idx, np.zeros(4, np.uint32))
    scene = plane_scene(point((0.3, 0.3, 3)))
    scene.meshes.append(bad)
    scene.instances.append(type(scene.instances[0])(1, np.eye(4), (0,)))
    all_finite(renderer.render(scene, fast_settings(indirect_downscale=2)))
    empty = Mesh("Empty", np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), [])
    scene.meshes.append(empty)
    scene.instances.append(type(scene.instances[0])(2, np.eye(4), (0,)))
    all_finite(renderer.render(scene, fast_settings()))


@pytest.mark.parametrize("light", [
    point((0, 0, 2), power=0.0), point((0, 0, 2), power=1e9),
    sun(direction=(1.0, 0.0, -1e-6)), sun(direction=(1.0, 0.0, 0.0)),
    spot((0, 0, 2), size_deg=180.0), spot((0, 0, 2), size_deg=1.0, blend=0.0),
    point((0.0, 0.0, 0.0)),  # in the floor plane
    Light("AREA", light_matrix((0, 0, 1e-4), (0, 0, -1)), power=100.0),
], ids=["zero", "1e9", "sun_horizon", "sun_parallel", "spot180", "spot1", "in_plane",
        "area_touching"])
def test_extreme_lights_stay_finite(renderer, light):
    all_finite(renderer.render(plane_scene(light), fast_settings(indirect_downscale=2)))


def test_light_inside_a_closed_mesh_and_camera_inside_a_wall(renderer):
    scene = cornell_box((48, 32), "POINT")
    inside_block = np.add(BLOCK["lo"], BLOCK["hi"]) / 2
    scene.lights[0].matrix = light_matrix(inside_block, (0, 0, -1))
    all_finite(renderer.render(scene, fast_settings(resolution=(48, 32))))
    scene = cornell_box((48, 32))
    in_red_wall = np.add(*wall_slabs()["-x"]) / 2
    scene.camera.view_matrix = look_at(in_red_wall, in_red_wall + (2.0, 0.0, 0.0))
    all_finite(renderer.render(scene, fast_settings(resolution=(48, 32))))


def test_extreme_clip_range(renderer):
    scene = cornell_box((48, 32))
    scene.camera.projection_matrix = perspective(math.tan(0.4), 1e-5, 1e6, 1.5)
    all_finite(renderer.render(scene, fast_settings(resolution=(48, 32))))


def test_resolution_limits(renderer):
    scene = cornell_box((1, 1))
    all_finite(renderer.render(scene, fast_settings(resolution=(1, 1), indirect_downscale=4)))
    limit = renderer.gl_info()["max_texture_size"]
    with pytest.raises(RenderError, match="maximum texture size"):
        renderer.render(scene, fast_settings(resolution=(limit + 1, 4)))
    with pytest.raises(RenderError):
        renderer.render(scene, fast_settings(resolution=(0, 4)))


def test_oversized_shadow_map_is_clamped_with_a_warning(renderer, monkeypatch):
    from rsm_engine.render import renderer as module
    monkeypatch.setattr(module, "MAX_SHADOW_MAP_SIZE", 512)  # keep the test's memory small
    scene = plane_scene(sun())
    res = renderer.render(scene, fast_settings(shadow_map_size=1 << 20))
    assert any("clamped to 512" in w and "'Light'" in w for w in res.warnings)
    assert renderer.capture_light_maps(scene, fast_settings(shadow_map_size=1 << 20))[
        "view"].size == 512
    all_finite(res)


def test_one_sample_and_the_maximum(renderer):
    from rsm_engine.render.renderer import MAX_SAMPLES
    scene = cornell_box((16, 12))
    for n in (1, MAX_SAMPLES):
        all_finite(renderer.render(scene, fast_settings(resolution=(16, 12), samples=n,
                                                        shadow_map_size=64)))


def test_unknown_light_type_names_the_light(renderer):
    scene = plane_scene(sun())
    scene.lights[0].type = "LASER"
    scene.lights[0].name = "Beam"
    with pytest.raises(RenderError, match="Beam"):
        renderer.render(scene, fast_settings())


def test_cancel_between_stages_then_render_again(renderer):
    from rsm_engine.render import RenderCancelled
    scene = cornell_box((32, 24))
    calls = []

    def stop():
        calls.append(1)
        return len(calls) > 3

    with pytest.raises(RenderCancelled):
        renderer.render(scene, fast_settings(resolution=(32, 24)), should_stop=stop)
    all_finite(renderer.render(scene, fast_settings(resolution=(32, 24))))


def test_many_renders_do_not_grow_gl_objects(renderer):
    import gc
    scene = cornell_box((32, 24))
    settings = fast_settings(resolution=(32, 24), indirect_downscale=2)
    for _ in range(3):
        renderer.render(scene, settings)
    gc.collect()
    before = renderer.ctx.gc_mode, len(renderer.held_targets), len(renderer.programs._cache)
    for _ in range(20):
        renderer.render(cornell_box((32, 24)), settings)  # new Mesh objects every frame
    assert (renderer.ctx.gc_mode, len(renderer.held_targets), len(renderer.programs._cache)) == before
    assert len(renderer.geometry._meshes) == 3
    assert renderer.geometry._frame == []


def test_light_at_infinity_is_left_out_with_a_warning(renderer):
    scene = plane_scene(point((3.4e38, 0, 2)))
    scene.lights[0].name = "Far"
    res = renderer.render(scene, fast_settings())
    assert any("'Far'" in w for w in res.warnings)
    all_finite(res)


def test_frames_too_large_for_memory_are_refused(renderer):
    with pytest.raises(RenderError, match="GB of render targets"):
        renderer.render(cornell_box((8, 8)), fast_settings(resolution=(16000, 16000)))


def test_the_frame_size_limit_counts_the_specular_lobes():
    """4400 x 4400 with 8 film samples: 6.3 GB of targets for Lambertian materials, 11.4 GB
    with GGX lobes (the G-buffer's and every film sample's), which is refused."""
    from dataclasses import replace

    from rsm_engine.render import Settings
    from rsm_engine.render.frame import plan_frame
    settings = Settings(resolution=(4400, 4400), film_samples=8)
    scene = cornell_box((8, 8))
    assert plan_frame(scene, settings, 16384, 8192, []).output_size == (4400, 4400)
    scene.materials = [replace(m, specular_ior_level=0.5) for m in scene.materials]
    with pytest.raises(RenderError, match="GB of render targets"):
        plan_frame(scene, settings, 16384, 8192, [])


def test_shader_error_after_an_include_in_a_false_ifdef_names_its_line(monkeypatch, tmp_path):
    """The #line marker after an include inside a skipped group is skipped with it; the one
    repeated after #endif puts the error on its line again."""
    (tmp_path / "piece.glsl").write_text("float piece() {\n    return 1.0;\n}\n")
    (tmp_path / "broken.frag").write_text(
        "out vec4 colour;\n#ifdef NOT_DEFINED\n#include \"piece.glsl\"\n#endif\n"
        "void main() {\n    this is not glsl;\n}\n")
    shutil.copy(gl.SHADER_DIR / "fullscreen.vert", tmp_path)
    monkeypatch.setattr(gl, "SHADER_DIR", tmp_path)
    ctx = gl.create_context()
    try:
        with pytest.raises(ShaderCompileError) as err:
            gl.Programs(ctx).get("fullscreen.vert", "broken.frag")
    finally:
        ctx.release()
    assert "broken.frag:6" in str(err.value), str(err.value)
