"""The camera's G-buffer (gbuffer.frag) and the coarse view depth the gather's occlusion
test reads (occlusion_depth.frag)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .brdf_tables import brdf_textures
from .targets import set_uniforms
from .uniforms import set_material

if TYPE_CHECKING:
    from .frame import Device, Frame, Geometry
    from .targets import Target

OCCLUSION_DEPTH_SCALE = 4  # output pixels per texel edge of the occlusion test's depth
FLOAT = (4, "f4")
HALF = (4, "f2")  # the lobes' weights: 1e-3 relative is ample


def gbuffer_layout(frame: Frame) -> list:
    """The G-buffer's attachments in order, (sampler name, format), as gbuffer.frag writes
    them (shaders/surface_sample.glsl says what each holds)."""
    layout = [("g_position", FLOAT), ("g_normal", FLOAT), ("g_albedo", FLOAT)]
    if frame.specular:
        layout += [("g_lobes0", HALF), ("g_lobes1", HALF), ("g_lobes2", HALF)]
        if frame.metal_tint or frame.coat:
            layout.append(("g_lobes3", HALF))
    if frame.emission:
        layout.append(("g_emission", FLOAT))
    return layout


@dataclass(frozen=True)
class GBuffer:
    """What the camera sees, per full-resolution pixel."""

    target: Target  # gbuffer_layout's attachments
    names: tuple  # their sampler names
    camera: dict  # the camera's u_camera_* uniforms (and u_ortho)
    occlusion_depth: Target | None  # the coarse view depth, with indirect occlusion on

    @property
    def position(self):
        return self.target.textures[0]

    @property
    def normal(self):
        return self.target.textures[1]

    @property
    def albedo(self):
        return self.target.textures[2]

    @property
    def emission(self):
        """The emission attachment; the albedo when no material emits (then unread)."""
        return self.textures().get("g_emission", self.albedo)

    def textures(self) -> dict:
        """Every attachment by its sampler name (surface_sample.glsl's)."""
        return dict(zip(self.names, self.target.textures))


def material_textures(device: Device, geometry: Geometry) -> dict:
    """What material_table.glsl reads: the lobes' lookup tables and the material table
    (none where nothing is drawn, as when every face of the scene was dropped)."""
    table = geometry.materials
    return dict(brdf_textures(device), u_material_table=table.texture if table else None)


def camera_uniforms(camera) -> dict:
    view = np.asarray(camera.view_matrix, np.float64)
    cam_to_world = np.linalg.inv(view)
    return dict(u_camera_view_proj=np.asarray(camera.projection_matrix, np.float64) @ view,
                u_camera_pos=cam_to_world[:3, 3],
                u_camera_forward=-cam_to_world[:3, 2], u_ortho=camera.is_ortho)


def render_gbuffer(device: Device, frame: Frame, geometry: Geometry) -> GBuffer:
    ctx, camera = device.ctx, frame.scene.camera
    layout = gbuffer_layout(frame)
    target = device.targets.target("gbuffer", frame.size, [f for _, f in layout], depth=True)
    target.fbo.use()
    target.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"
    program = device.programs.get("scene.vert", "gbuffer.frag", **frame.emission_define(),
                                  **frame.textures_define(), **frame.material_define())
    uniforms = camera_uniforms(camera)
    set_uniforms(program, u_view_proj=uniforms["u_camera_view_proj"],
                 u_world=np.asarray(frame.scene.world.color[:3], np.float64), **uniforms)
    tables = material_textures(device, geometry) if frame.specular else None

    def set_surface(material):
        set_material(program, material, device.geometry, tables)
        set_uniforms(program, u_emission=material.emission.astype(np.float64))
        if frame.specular:
            set_uniforms(program, **geometry.materials.uniforms(material))

    device.geometry.draw(program, geometry.visible, set_surface)
    ctx.disable(moderngl.DEPTH_TEST)
    occlusion = (_occlusion_depth(device, frame, target.textures[0])
                 if frame.settings.indirect_occlusion else None)
    return GBuffer(target, tuple(name for name, _ in layout), uniforms, occlusion)


def _occlusion_depth(device, frame, position) -> Target:
    w, h = frame.size
    scale = OCCLUSION_DEPTH_SCALE * frame.supersampling
    target = device.targets.target(
        "occlusion_depth", (math.ceil(w / scale), math.ceil(h / scale)), [(1, "f4")])
    program = device.programs.get("fullscreen.vert", "occlusion_depth.frag")
    set_uniforms(program, u_scale=scale)
    device.targets.draw_fullscreen(program, target, g_position=position)
    return target
