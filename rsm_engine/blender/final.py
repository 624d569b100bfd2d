# SPDX-License-Identifier: GPL-3.0-or-later
"""F12 and material previews: what RenderEngine.render() does, on Blender's render job thread.

``render(engine, depsgraph)`` extracts the evaluated scene, turns the scene's settings into
the core's, runs the core on the GL thread while relaying its progress to Blender and
Blender's Esc to it, and writes every pass the view layer asks for (``list_passes``).
"""
from __future__ import annotations

import queue
import threading
import time
import traceback

import bpy
import numpy as np

from ..render.errors import RenderCancelled, RenderError
from ..render.passes import PASSES
from . import extract, gl_thread, properties, scene_cache
from .errors import USER_ERRORS, describe_error

_DONE = ("done",)  # the core's last event
# Cycles' light passes have these names before Blender 5.0 (checked in 4.3), so compositor
# setups made for Cycles find them under the names they know.
_SHORT_PASS_NAMES = {"Diffuse Direct": "DiffDir", "Diffuse Color": "DiffCol",
                     "Glossy Direct": "GlossDir", "Glossy Color": "GlossCol"}


def list_passes(scene, view_layer):
    """The core's passes (PassInfo) that view_layer asks for, in Blender's order. Cycles'
    light passes follow the view layer's own toggles, as Cycles' do."""
    ours, settings = view_layer.rsm_vsm, scene.rsm_vsm
    wanted = {"Combined": True, "Depth": view_layer.use_pass_z,
              "Normal": view_layer.use_pass_normal, "Direct": ours.use_pass_direct,
              "Indirect": ours.use_pass_indirect, "Shadow": ours.use_pass_shadow,
              "Diffuse Direct": view_layer.use_pass_diffuse_direct,
              "Diffuse Color": view_layer.use_pass_diffuse_color,
              "Glossy Direct": view_layer.use_pass_glossy_direct,
              "Glossy Color": view_layer.use_pass_glossy_color,
              "RSM": settings.debug_rsm, "ShadowDepth": settings.debug_shadow_depth,
              "IndirectRecomputed": settings.debug_interpolation}
    return [p for p in PASSES if wanted[p.name]]


def blender_pass_name(name: str) -> str:
    """The name a core pass has in Blender's render result (Cycles' for its light passes)."""
    return name if bpy.app.version >= (5, 0, 0) else _SHORT_PASS_NAMES.get(name, name)


def render(engine, depsgraph):
    """RenderEngine.render(). Nothing may escape: Blender would save a blank frame and call
    it a success."""
    try:
        _render(engine, depsgraph)
    except (RenderCancelled, KeyboardInterrupt):
        # After Esc Blender saves nothing itself; a stop it did not ask for (Ctrl+C in
        # Python, a killed job) must not be saved as a finished frame either, and an
        # ERROR report is what stops Blender from writing it.
        if not engine.is_preview:
            engine.report({'ERROR'}, "Render cancelled")
    except Exception as e:
        if not isinstance(e, USER_ERRORS):
            traceback.print_exc()
        fail(engine, describe_error(e))


# -- the engine's touch points with Blender (only on the thread Blender called us on) -------
def should_stop(engine) -> bool:
    """Esc in Blender: the one place test_break() is read."""
    return engine.test_break()


def fail(engine, message):
    # Only report(): an ERROR report fails the frame (nothing saved). error_set() next
    # to it would add the same message as a second ERROR report.
    engine.report({'ERROR'}, message)


def show_stats(engine, info):
    engine.update_stats("", f"RSM + VSM | {info}")


# -- the frame, step by step ------------------------------------------------------------------
def _render(engine, depsgraph):
    scene, view_layer = depsgraph.scene, depsgraph.view_layer
    width, height = engine.resolution_x, engine.resolution_y
    camera = engine.camera_override or scene.camera
    if camera is None:
        fail(engine, "Cannot render, no camera")  # Blender's own wording
        return
    window = extract.border_pixels(scene.render, width, height)
    size = (width, height) if window is None else (window[2] - window[0], window[3] - window[1])
    settings = properties.to_settings(scene.rsm_vsm, scene.render, *size,
                                      preview=engine.is_preview)
    rendered, crop = _film_margin(settings, window, width, height)
    if rendered is not None:
        settings.resolution = (rendered[2] - rendered[0], rendered[3] - rendered[1])

    core_scene, stats, seconds = _synchronize(engine, depsgraph, camera, width, height,
                                              rendered)
    settings.passes = tuple(p.name for p in list_passes(scene, view_layer))  # read only these
    summary = (f"{stats.instances} objects, {stats.triangles:,} triangles, "
               f"{stats.lights} lights")
    show_stats(engine, f"{summary} | synced in {seconds:.2f}s")
    _report_scene(engine, stats, view_layer)

    result = _run_core(engine, core_scene, settings, summary)
    if should_stop(engine):
        raise RenderCancelled("Writing the result")
    for message in result.warnings:
        engine.report({'WARNING'}, message)
    x, y = crop
    passes = {name: data[y:y + size[1], x:x + size[0]] for name, data in result.passes.items()}
    _write_result(engine, view_layer.name, passes, size)
    engine.update_progress(1.0)
    total = sum(result.timings.values()) if result.timings else 0.0
    show_stats(engine, f"{summary} | rendered in {total:.2f}s")


def _film_margin(settings, window, width, height):
    """(the window rendered, (x, y) of the border's corner in it): a border render with the
    film renders a margin around the border and cuts it off, since the film's filter
    reaches filter_size pixels past each pixel: the border's edge pixels then come out as in
    the full frame (an edge pixel stands in for what lies beyond a frame)."""
    margin = int(np.ceil(settings.filter_size)) if settings.film_samples > 1 else 0
    if window is None or margin <= 0:
        return window, (0, 0)
    x0, y0, x1, y1 = window
    wider = (max(0, x0 - margin), max(0, y0 - margin),
             min(width, x1 + margin), min(height, y1 + margin))
    return wider, (x0 - wider[0], y0 - wider[1])


def _synchronize(engine, depsgraph, camera, width, height, window):
    """(core Scene, extraction Stats, seconds it took); Esc cancels it."""
    show_stats(engine, "Synchronizing scene")
    engine.update_progress(0.0)
    start = time.perf_counter()
    # Material previews keep their own cache slot, so they don't empty the final one.
    cache = scene_cache.shared().begin("preview" if engine.is_preview else "final")
    core_scene, stats = extract.extract_scene(depsgraph, camera, width, height, window,
                                              should_stop=lambda: should_stop(engine),
                                              cache=cache)
    if core_scene is None or should_stop(engine):
        raise RenderCancelled("Synchronizing scene")
    return core_scene, stats, time.perf_counter() - start


def _report_scene(engine, stats, view_layer):
    """A warning per kind of data left out, and a note when nothing is visible; not for
    material and light thumbnails."""
    if engine.is_preview:
        return
    for kind, names in stats.skipped.items():
        shown = ", ".join(sorted(names)[:3]) + (", ..." if len(names) > 3 else "")
        engine.report({'WARNING'}, f"RSM + VSM does not render {kind}: {shown}")
    if stats.instances == 0:
        engine.report({'INFO'}, f"RSM + VSM: no visible meshes in view layer "
                                f"'{view_layer.name}'; the frame shows the world colour")


def _run_core(engine, core_scene, settings, summary):
    """Render on the GL thread and wait: the core's RenderResult. Blender's API is only
    called from the thread Blender called us on: progress is relayed here, and at each
    stage boundary the core waits while this thread asks test_break(), so Esc stops it
    before the next stage starts."""
    events = queue.SimpleQueue()  # (stage, fraction), a question (its answer queue), _DONE
    gone = threading.Event()  # this thread has left (an exception): the core stops

    def core_should_stop():  # on the GL thread
        answer = queue.SimpleQueue()
        events.put(answer)
        while not gone.is_set():
            try:
                return answer.get(timeout=0.1)
            except queue.Empty:
                pass
        return True

    def core_progress(stage, fraction):  # on the GL thread
        events.put((stage, fraction))

    future = gl_thread.run_on_gl_thread(lambda: gl_thread.get_renderer().render(
        core_scene, settings, progress=core_progress, should_stop=core_should_stop))
    future.add_done_callback(lambda _: events.put(_DONE))  # after the core's last event
    try:
        while True:
            try:
                event = events.get(timeout=0.1)  # a timeout keeps Ctrl+C responsive
            except queue.Empty:
                continue
            if event is _DONE:
                return future.result()  # re-raises the core's exception here
            if isinstance(event, queue.SimpleQueue):
                event.put(bool(should_stop(engine)))
            else:
                stage, fraction = event
                engine.update_progress(max(0.0, min(1.0, float(fraction))))
                show_stats(engine, f"{summary} | {stage}")
    finally:
        gone.set()


def _write_result(engine, layer_name, passes, size):
    width, height = size
    # begin_result clips to the border; (0, 0) is the border's own corner.
    result = engine.begin_result(0, 0, width, height, layer=layer_name)
    try:
        write_passes(result, passes, width, height)
    except BaseException:
        engine.end_result(result, cancel=True)
        raise
    engine.end_result(result)


def write_passes(result, passes, width, height):
    """Copy the core's float passes into the RenderResult's passes of the same names."""
    passes = {blender_pass_name(name): data for name, data in passes.items()}
    layer = result.layers[0]
    if (result.resolution_x, result.resolution_y) != (width, height):
        raise RenderError(f"Render result is {result.resolution_x}x{result.resolution_y}"
                          f" but the frame is {width}x{height} pixels")
    for rpass in layer.passes:
        data = passes.get(rpass.name)
        if data is None:
            continue
        if data.size != width * height * rpass.channels:
            raise RenderError(f"Pass '{rpass.name}' has {data.size} values, expected "
                              f"{width}x{height}x{rpass.channels}")
        rpass.rect.foreach_set(np.ascontiguousarray(data, np.float32).reshape(-1))
