"""Cancellation, GL failure, shader errors and long runs, through bpy.

GL objects are counted in the engine's own context with glIs* over every name handed out
so far (names are not reused), so a leak of any buffer, texture, framebuffer, vertex
array, program or shader shows, whether or not Python still holds it.
"""
from __future__ import annotations

import ctypes
import ctypes.util
import shutil
import sys
import threading

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.bridge.helpers import (assert_physical, module, render_passes, reports,  # noqa: E402
                                  small)
from tests.devkit.blender import (ADDON, disable_addon, enable_addon,  # noqa: E402
                                  reset_startup_scene)

_GL_IS = ("glIsBuffer", "glIsTexture", "glIsFramebuffer", "glIsVertexArray", "glIsProgram",
          "glIsShader")


def _gl_is_functions():
    name = ctypes.util.find_library("EGL")
    if not sys.platform.startswith("linux") or name is None:
        return None
    egl = ctypes.CDLL(name)
    egl.eglGetProcAddress.restype = ctypes.c_void_p
    egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
    proto = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)
    return {n: proto(egl.eglGetProcAddress(n.encode())) for n in _GL_IS}


GL_IS = _gl_is_functions()


def gl_objects():
    """{glIsX: live objects} in the engine's context, counted on its GL thread."""
    if GL_IS is None:
        pytest.skip("counting GL objects needs EGL (Linux)")
    gl_thread = module("blender.gl_thread")

    def count():
        ctx = gl_thread.get_renderer().ctx
        # The next free names bound every name used so far, per namespace.
        buf, tex = ctx.buffer(reserve=4), ctx.texture((1, 1), 4)
        fbo, vao = ctx.framebuffer([tex]), ctx.vertex_array(
            ctx.program(vertex_shader="#version 410 core\nvoid main(){gl_Position=vec4(0);}",
                        fragment_shader="#version 410 core\nout vec4 c;void main(){c=vec4(0);}"),
            [])
        top = {"glIsBuffer": buf.glo, "glIsTexture": tex.glo, "glIsFramebuffer": fbo.glo,
               "glIsVertexArray": vao.glo, "glIsProgram": vao.program.glo + 8,
               "glIsShader": vao.program.glo + 8}
        for obj in (vao.program, vao, fbo, tex, buf):
            obj.release()
        return {n: sum(GL_IS[n](i) for i in range(1, top[n])) for n in _GL_IS}

    return gl_thread.run_on_gl_thread(count).result()


def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def tiny(scene):
    small(scene, 16, 12, samples=8, shadow_map_size=64)


@pytest.fixture
def startup(addon):
    reset_startup_scene()
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=20, location=(0, 0, -1.5))
    small(scene, 32, 24)
    return scene


def _record_stages(monkeypatch, break_when):
    """Patch the engine's two touch points with Blender: the stats line (stage names) and
    test_break. ``break_when(stages)`` decides test_break from the stages seen so far.
    Returns the event log: ("stage", name) and ("break", answer) in order."""
    final = module("blender.final")
    log = []

    def stats(engine, info):
        log.append(("stage", info.split(" | ")[-1]))

    def should_stop(engine):
        answer = bool(break_when([s for k, s in log if k == "stage"]))
        log.append(("break", answer))
        return answer

    monkeypatch.setattr(final, "show_stats", stats)
    monkeypatch.setattr(final, "should_stop", should_stop)
    return log


# --------------------------------------------------------------------------- cancellation

@pytest.mark.parametrize("stop_after", ["Synchronizing scene", "G-buffer", "Direct: Light"])
def test_escape_mid_frame_stops_within_one_stage_and_saves_nothing(startup, tmp_path, capfd,
                                                                    monkeypatch, stop_after):
    scene = startup
    reference = render_passes(scene, tmp_path / "ref.exr")
    log = _record_stages(monkeypatch, lambda stages: any(s.startswith(stop_after)
                                                         for s in stages))
    scene.render.filepath = str(tmp_path / "cancelled.exr")
    reports(capfd)
    with pytest.raises(RuntimeError, match="Render cancelled"):
        bpy.ops.render.render(write_still=True)
    rep, _ = reports(capfd)
    assert rep == [("Error", "Render cancelled")]
    assert not (tmp_path / "cancelled.exr").exists()
    first_yes = log.index(("break", True))
    # Nothing starts once test_break said yes: the stage running then was the last one.
    assert [e for e in log[first_yes:] if e[0] == "stage"] == []
    stages = [s for k, s in log[:first_yes] if k == "stage"]
    assert stages[-1].startswith(stop_after), stages
    if stop_after == "Direct: Light":  # the core asked at every stage boundary before
        assert [s.split(":")[0] for s in stages[-4:]] == ["Interpolation", "Light maps",
                                                          "Blur", "Direct"]
    monkeypatch.undo()
    # The next render works and is the same frame as before.
    again = render_passes(scene, tmp_path / "again.exr")
    for name in reference:
        np.testing.assert_array_equal(again[name], reference[name], err_msg=name)


def test_ctrl_c_in_python_is_a_cancel_not_a_blank_frame(startup, tmp_path, capfd,
                                                        monkeypatch):
    """KeyboardInterrupt while Blender waits for the core: before, it escaped render(),
    Blender logged a script error and saved the blank frame as a success."""
    scene = startup

    def interrupt(stages):
        if any(s.startswith("Blur") for s in stages):
            raise KeyboardInterrupt
        return False

    _record_stages(monkeypatch, interrupt)
    scene.render.filepath = str(tmp_path / "interrupted.exr")
    reports(capfd)
    with pytest.raises(RuntimeError, match="Render cancelled"):
        bpy.ops.render.render(write_still=True)
    rep, out = reports(capfd)
    assert rep == [("Error", "Render cancelled")] and "Traceback" not in out
    assert not (tmp_path / "interrupted.exr").exists()
    monkeypatch.undo()
    assert_physical(render_passes(scene, tmp_path / "again.exr"))


# --------------------------------------------------------------------------- GL failure

def test_no_opengl_context_is_one_error_naming_cause_and_fix(startup, tmp_path, capfd,
                                                             monkeypatch):
    scene = startup
    gl_thread = module("blender.gl_thread")
    gl_thread.release()  # the context is made once per process; force a new one
    monkeypatch.setenv("RSM_VSM_GL_BACKEND", "bogus")  # render.gl.BACKEND_ENV
    scene.render.filepath = str(tmp_path / "nogl.exr")
    reports(capfd)
    try:
        with pytest.raises(RuntimeError) as err:
            bpy.ops.render.render(write_still=True)
    finally:
        monkeypatch.undo()
        gl_thread.release()
    rep, out = reports(capfd)
    assert len(rep) == 1 and rep[0][0] == "Error", rep
    message = rep[0][1]
    assert message in str(err.value)
    assert message.startswith("Could not create an OpenGL 4.1 context with the 'bogus' "
                              "backend: ")
    assert "Unset the environment variable RSM_VSM_GL_BACKEND" in message  # the fix
    assert "Traceback" not in out
    assert not (tmp_path / "nogl.exr").exists()
    assert_physical(render_passes(scene, tmp_path / "next.exr"))  # and it recovers


def test_shader_compile_error_names_file_and_line(startup, tmp_path, capfd, monkeypatch):
    scene = startup
    gl = module("render.gl")
    shutil.copytree(gl.SHADER_DIR, tmp_path / "shaders")
    broken = tmp_path / "shaders" / "direct.frag"
    lines = broken.read_text().splitlines()
    line = lines.index("void main() {") + 2  # 1-based: the line after it
    lines.insert(line - 1, "    this is not glsl;")
    broken.write_text("\n".join(lines))
    gl_thread = module("blender.gl_thread")
    gl_thread.release()  # compiled programs are cached per context
    monkeypatch.setattr(gl, "SHADER_DIR", tmp_path / "shaders")
    scene.render.filepath = str(tmp_path / "broken.exr")
    reports(capfd)
    try:
        with pytest.raises(RuntimeError, match=rf"direct\.frag:{line}\b"):
            bpy.ops.render.render(write_still=True)
    finally:
        monkeypatch.undo()
        gl_thread.release()
    rep, out = reports(capfd)
    assert [k for k, _ in rep] == ["Error"] and "Traceback" not in out
    assert not (tmp_path / "broken.exr").exists()


# --------------------------------------------------------------------------- long runs

def test_200_renders_keep_gl_objects_and_memory_flat(startup):
    scene = startup
    tiny(scene)
    for _ in range(20):  # warm-up: programs compiled, targets allocated, caches filled
        bpy.ops.render.render()
    before, rss, threads = gl_objects(), rss_mb(), threading.active_count()
    for _ in range(180):
        bpy.ops.render.render()
    after = gl_objects()
    assert after == before
    assert rss_mb() - rss < 8.0
    assert threading.active_count() == threads
    assert before["glIsTexture"] > 0 and before["glIsProgram"] > 0  # the count sees them


def test_100_frame_animation_with_changing_meshes_stays_flat(startup, tmp_path):
    scene = startup
    tiny(scene)
    cube = bpy.data.objects["Cube"]
    array = cube.modifiers.new("Array", 'ARRAY')  # 1 to 6 copies: new topology every frames
    for frame, count in ((1, 1), (100, 6)):
        array.count = count
        array.keyframe_insert("count", frame=frame)
    cube.rotation_euler = (0, 0, 0)
    cube.keyframe_insert("rotation_euler", frame=1)
    cube.rotation_euler = (0, 0, 6.0)
    cube.keyframe_insert("rotation_euler", frame=100)
    scene.frame_start, scene.frame_end = 1, 100
    im = scene.render.image_settings
    if hasattr(im, "media_type"):
        im.media_type = 'IMAGE'
    im.file_format, im.exr_codec, im.color_depth = 'OPEN_EXR', 'NONE', '32'
    scene.render.filepath = str(tmp_path / "f_####")
    samples = []

    def sample(*_):
        samples.append((scene.frame_current, gl_objects(), rss_mb()))

    bpy.app.handlers.render_post.append(sample)
    try:
        assert bpy.ops.render.render(animation=True) == {'FINISHED'}
    finally:
        bpy.app.handlers.render_post.remove(sample)
    assert [f for f, _, _ in samples] == list(range(1, 101))
    counts = [c for _, c, _ in samples[10:]]
    assert all(c == counts[0] for c in counts), counts
    # Flat after the first frames (the pool and Mesa's caches warm up by about frame 20); a
    # mean over 20 frames at each end, as the allocator's high-water mark steps by a few MB
    # now and then (measured plateaus 429-450 MB; a leak of 0.2 MB a frame adds 12 MB here).
    rss = [r for _, _, r in samples]
    assert np.mean(rss[-20:]) - np.mean(rss[20:40]) < 8.0, rss[::5]
    from tests.devkit.blender import read_exr
    first, last = read_exr(tmp_path / "f_0001.exr"), read_exr(tmp_path / "f_0100.exr")
    assert np.abs(first["R"] - last["R"]).max() > 0.05  # the mesh did change


def _our_registrations():
    engines = [c for c in bpy.types.RenderEngine.__subclasses__()
               if getattr(c, "bl_idname", "") == 'RSM_VSM' and c.is_registered]
    classes = [c.__name__ for base in (bpy.types.Panel, bpy.types.Operator,
                                       bpy.types.PropertyGroup, bpy.types.AddonPreferences)
               for c in base.__subclasses__()
               if c.__name__.startswith("RSMVSM") and getattr(c, "is_registered", False)]
    handlers = [h.__name__ for hs in (bpy.app.handlers.load_post,
                                      bpy.app.handlers.version_update,
                                      bpy.app.handlers.depsgraph_update_post)
                for h in hs if getattr(h, "__module__", "").startswith(ADDON)]
    modules = [m for m in sys.modules if m.startswith(ADDON)]
    return len(engines), sorted(classes), sorted(handlers), len(modules)


def test_unregister_and_register_20_times_leaks_nothing(startup, tmp_path):
    def cycle():
        disable_addon()
        enable_addon()
        scene = bpy.context.scene
        tiny(scene)
        p = render_passes(scene, tmp_path / "cycle.exr")
        assert p["Direct"].max() > 0.01
        return _our_registrations(), gl_objects()

    first, gl_first = cycle()
    threads, rss = threading.active_count(), [rss_mb()]
    for _ in range(19):
        regs, gl = cycle()
        assert regs == first
        assert gl == gl_first  # a fresh context each time, holding the same objects
        rss.append(rss_mb())
    engines, classes, handlers, _ = first
    assert engines == 1 and len(classes) == len(set(classes)) > 3
    assert sorted(set(handlers)) == handlers and len(handlers) == 3
    assert threading.active_count() == threads  # each GL thread ends with its add-on
    # Each GL thread used to leave 6-15 MB of EGL state behind (no eglReleaseThread): a
    # leak grows every cycle, while the allocator grows once in a while (~20 MB once).
    growth = np.diff(rss)
    assert np.median(growth) < 1.0 and rss[-1] - rss[0] < 40.0, growth
