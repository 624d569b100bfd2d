# SPDX-License-Identifier: GPL-3.0-or-later
"""The RenderEngine: extract the evaluated scene, run the core, write every pass."""
from __future__ import annotations

import ctypes
import ctypes.util
import queue
import sys
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor

import bpy
import numpy as np

from ..render.errors import RenderCancelled, RenderError
from . import extract, properties

# One renderer (one EGL context) per process, shared by final renders, previews and the
# preferences' OpenGL check. An EGL context can be current on one thread only, while
# Blender calls render() from a new job thread for each F12 and each preview, so every GL
# call runs on one long-lived worker thread; it also serializes concurrent renders.
_renderer = None
_executor = None
_executor_lock = threading.Lock()


def get_renderer():
    """The shared Renderer; only ever called on the GL thread."""
    global _renderer
    if _renderer is None:
        # Imported late so the add-on registers (and can report) without moderngl.
        from ..render.renderer import Renderer
        _renderer = Renderer()
    return _renderer


def run_on_gl_thread(fn):
    """Submit fn() to the GL thread; returns a Future."""
    global _executor
    with _executor_lock:
        if _executor is None:
            _executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="rsm_vsm_gl")
        return _executor.submit(fn)


def release():
    """Free the GL context (on its thread) and stop the thread."""
    global _executor

    def free():
        global _renderer
        if _renderer is not None:
            try:
                _renderer.release()
            finally:
                _renderer = None
        _release_egl_thread()

    with _executor_lock:
        executor, _executor = _executor, None
    if executor is None:
        return
    try:
        executor.submit(free).result()
    except RuntimeError:
        pass  # interpreter exit already stopped the thread; the context dies with the process
    finally:
        executor.shutdown(wait=True)


def _release_egl_thread():
    """Mesa keeps 6-15 MB of per-thread EGL state until eglReleaseThread(), which nothing
    else calls: without this every disable/enable of the add-on leaked that much."""
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(ctypes.util.find_library("EGL") or "libEGL.so.1").eglReleaseThread()
    except (OSError, AttributeError):
        pass  # no EGL: nothing was allocated


def gl_info():
    return run_on_gl_thread(lambda: get_renderer().gl_info()).result()


def describe_error(e) -> str:
    """One user-facing line for any failure."""
    if isinstance(e, (RenderError, extract.ExtractError)):
        return str(e)
    if isinstance(e, ImportError):
        return (f"RSM + VSM cannot load its OpenGL module ({e}). Reinstall the extension "
                f"for this platform")
    return f"RSM + VSM: unexpected {type(e).__name__}: {e} (details in the console)"


def list_passes(scene, view_layer):
    """(name, channels, chanid, type) of every pass this engine writes for view_layer."""
    yield "Combined", 4, "RGBA", 'COLOR'
    if view_layer.use_pass_z:
        yield "Depth", 1, "Z", 'VALUE'
    if view_layer.use_pass_normal:
        yield "Normal", 3, "XYZ", 'VECTOR'
    yield "Direct", 3, "RGB", 'COLOR'
    yield "Indirect", 3, "RGB", 'COLOR'
    yield "Shadow", 1, "X", 'VALUE'
    if scene.rsm_vsm.debug_rsm:
        yield "RSM", 3, "RGB", 'COLOR'


class RSMVSMRenderEngine(bpy.types.RenderEngine):
    bl_idname = "RSM_VSM"
    bl_label = "RSM + VSM"
    # Our own headless EGL context (moderngl) instead of Blender's: works under -b with no
    # display, and a moderngl context made while Blender's is current aborts Blender.
    bl_use_gpu_context = False
    # Keep the Shader Editor and Principled BSDF node trees (we read them).
    bl_use_shading_nodes_custom = False
    # Material Preview viewport mode uses EEVEE.
    bl_use_eevee_viewport = True
    # Material and light thumbnails go through render() with is_preview, on a cheap path.
    bl_use_preview = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)  # required since Blender 4.4
        # No per-instance state: Blender makes an engine per render and per preview, and
        # the GL context they share lives on the GL thread.

    def update_render_passes(self, scene=None, renderlayer=None):
        for name, channels, chanid, ptype in list_passes(scene, renderlayer):
            self.register_pass(scene, renderlayer, name, channels, chanid, ptype)

    def render(self, depsgraph):
        # Nothing may escape: Blender would save a blank frame and call it a success.
        try:
            self._render(depsgraph)
        except (RenderCancelled, KeyboardInterrupt):
            # After Esc Blender saves nothing itself; a stop it did not ask for (Ctrl+C in
            # Python, a killed job) must not be saved as a finished frame either, and an
            # ERROR report is what stops Blender from writing it.
            if not self.is_preview:
                self.report({'ERROR'}, "Render cancelled")
        except Exception as e:
            if not isinstance(e, (RenderError, extract.ExtractError)):
                traceback.print_exc()
            self._fail(describe_error(e))

    def _should_stop(self):
        return self.test_break()  # Esc in Blender

    def _fail(self, message):
        # Only report(): an ERROR report fails the frame (nothing saved). error_set() next
        # to it would add the same message as a second ERROR report.
        self.report({'ERROR'}, message)

    def _stats(self, info):
        self.update_stats("", f"RSM + VSM | {info}")

    def _render(self, depsgraph):
        scene = depsgraph.scene
        view_layer = depsgraph.view_layer
        render = scene.render
        width, height = self.resolution_x, self.resolution_y

        camera = self.camera_override or scene.camera
        if camera is None:
            self._fail("Cannot render, no camera")  # Blender's own wording
            return

        window = extract.border_pixels(render, width, height)
        if window is None:
            w, h = width, height
        else:
            w, h = window[2] - window[0], window[3] - window[1]

        self._stats("Synchronizing scene")
        self.update_progress(0.0)
        t0 = time.perf_counter()
        core_scene, stats = extract.extract_scene(depsgraph, camera, width, height, window,
                                                  should_stop=self._should_stop)
        if core_scene is None or self._should_stop():
            raise RenderCancelled("Synchronizing scene")
        t_extract = time.perf_counter() - t0
        settings = properties.to_settings(scene.rsm_vsm, render, w, h, preview=self.is_preview)
        summary = (f"{stats.instances} objects, {stats.triangles:,} triangles, "
                   f"{stats.lights} lights")
        self._stats(f"{summary} | synced in {t_extract:.2f}s")
        for kind, names in stats.skipped.items():
            shown = ", ".join(sorted(names)[:3]) + (", ..." if len(names) > 3 else "")
            self.report({'WARNING'}, f"RSM + VSM does not render {kind}: {shown}")
        if stats.instances == 0 and not self.is_preview:
            self.report({'INFO'}, f"RSM + VSM: no visible meshes in view layer "
                                  f"'{view_layer.name}'; the frame shows the world colour")

        def progress(stage, fraction):
            self.update_progress(max(0.0, min(1.0, float(fraction))))
            self._stats(f"{summary} | {stage}")

        res = self._run_core(core_scene, settings, progress)
        if self._should_stop():
            raise RenderCancelled("Writing the result")

        for w_msg in res.warnings:
            self.report({'WARNING'}, w_msg)

        # begin_result clips to the border; (0, 0) is the border's own corner.
        result = self.begin_result(0, 0, w, h, layer=view_layer.name)
        try:
            self._write_passes(result, res.passes, w, h)
        except BaseException:
            self.end_result(result, cancel=True)
            raise
        self.end_result(result)
        self.update_progress(1.0)
        total = sum(res.timings.values()) if res.timings else 0.0
        self._stats(f"{summary} | rendered in {total:.2f}s")

    def _run_core(self, core_scene, settings, progress):
        """Render on the GL thread. Blender's API is only called from the thread Blender
        called us on: progress is relayed here, and at each stage boundary the core waits
        while this thread asks test_break(), so Esc stops it before the next stage starts."""
        events = queue.SimpleQueue()
        gone = threading.Event()  # this thread has left (an exception): the core stops

        def should_stop():  # on the GL thread
            answer = queue.SimpleQueue()
            events.put((None, answer))
            while not gone.is_set():
                try:
                    return answer.get(timeout=0.1)
                except queue.Empty:
                    pass
            return True

        future = run_on_gl_thread(lambda: get_renderer().render(
            core_scene, settings, progress=lambda *e: events.put(e), should_stop=should_stop))
        future.add_done_callback(lambda _: events.put(_DONE))  # after the core's last event
        try:
            while True:
                try:
                    event = events.get(timeout=0.1)  # a timeout keeps Ctrl+C responsive
                except queue.Empty:
                    continue
                if event is _DONE:
                    return future.result()  # re-raises the core's exception here
                if event[0] is None:
                    event[1].put(bool(self._should_stop()))
                else:
                    progress(*event)
        finally:
            gone.set()

    def _write_passes(self, result, passes, w, h):
        layer = result.layers[0]
        if (result.resolution_x, result.resolution_y) != (w, h):
            raise RenderError(f"Render result is {result.resolution_x}x{result.resolution_y}"
                              f" but the frame is {w}x{h} pixels")
        for rpass in layer.passes:
            data = passes.get(rpass.name)
            if data is None:
                continue
            if data.size != w * h * rpass.channels:
                raise RenderError(f"Pass '{rpass.name}' has {data.size} values, expected "
                                  f"{w}x{h}x{rpass.channels}")
            rpass.rect.foreach_set(np.ascontiguousarray(data, np.float32).reshape(-1))


_DONE = ("done",)


classes = (RSMVSMRenderEngine,)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
    release()
