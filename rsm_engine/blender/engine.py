# SPDX-License-Identifier: GPL-3.0-or-later
"""The RenderEngine Blender knows: its flags, and each callback handed to the module that
does the work (final.py for F12 and previews, viewport.py for Rendered shading)."""
from __future__ import annotations

import bpy

from . import final, gl_thread, viewport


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
        # No per-instance state but a viewport's (made at its first call): Blender makes an
        # engine per render and per preview, and the GL context they share lives on the GL
        # thread (gl_thread.py).

    def update_render_passes(self, scene=None, renderlayer=None):
        for info in final.list_passes(scene, renderlayer):
            self.register_pass(scene, renderlayer, final.blender_pass_name(info.name),
                               info.channels, info.chanid, info.kind)

    def render(self, depsgraph):
        final.render(self, depsgraph)

    # -- Rendered shading in the 3D viewport. Blender keeps one engine per viewport region
    # while it shows our render, and calls these on its main thread.
    def view_update(self, context, depsgraph):
        self._viewport().view_update(self, depsgraph)

    def view_draw(self, context, depsgraph):
        self._viewport().view_draw(self, context, depsgraph)

    def _viewport(self):
        rendered = getattr(self, "_rendered_viewport", None)
        if rendered is None:
            rendered = self._rendered_viewport = viewport.RenderedViewport(self)
        return rendered

    def __del__(self):
        try:
            rendered = self.__dict__.get("_rendered_viewport")
        except ReferenceError:  # Blender freed the engine first: no viewport state to read
            return
        if rendered is not None:
            rendered.free()


classes = (RSMVSMRenderEngine,)
register, _unregister_classes = bpy.utils.register_classes_factory(classes)


def unregister():
    _unregister_classes()
    gl_thread.release()
