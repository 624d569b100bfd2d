"""The camera's G-buffer (gbuffer.frag) and the coarse view depth the gather's occlusion
test reads (occlusion_depth.frag)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .targets import set_uniforms
from .uniforms import set_base_color

if TYPE_CHECKING:
    from .frame import Device, Frame, Geometry
    from .targets import Target

OCCLUSION_DEPTH_SCALE = 4  # output pixels per texel edge of the occlusion test's depth


@dataclass(frozen=True)
class GBuffer:
    """What the camera sees, per full-resolution pixel."""

    target: Target  # position + view depth, normal (w 0: background), albedo[, emission]
    camera: dict  # the camera's u_camera_* uniforms, which the gather's occlusion test reads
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
        return self.target.textures[-1]


def camera_uniforms(camera) -> dict:
    view = np.asarray(camera.view_matrix, np.float64)
    cam_to_world = np.linalg.inv(view)
    return dict(u_camera_view_proj=np.asarray(camera.projection_matrix, np.float64) @ view,
                u_camera_pos=cam_to_world[:3, 3],
                u_camera_forward=-cam_to_world[:3, 2])


def render_gbuffer(device: Device, frame: Frame, geometry: Geometry) -> GBuffer:
    ctx, camera = device.ctx, frame.scene.camera
    target = device.targets.target("gbuffer", frame.size,
                                   [(4, "f4")] * (4 if frame.emission else 3), depth=True)
    target.fbo.use()
    target.fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"
    program = device.programs.get("scene.vert", "gbuffer.frag", **frame.emission_define(),
                                  **frame.textures_define())
    uniforms = camera_uniforms(camera)
    set_uniforms(program, u_view_proj=uniforms["u_camera_view_proj"], u_ortho=camera.is_ortho,
                 **uniforms)

    def set_material(material):
        set_base_color(program, material, device.geometry)
        set_uniforms(program, u_emission=material.emission.astype(np.float64))

    device.geometry.draw(program, geometry.visible, set_material)
    ctx.disable(moderngl.DEPTH_TEST)
    occlusion = (_occlusion_depth(device, frame, target.textures[0])
                 if frame.occlusion == "SCREEN" else None)
    return GBuffer(target, uniforms, occlusion)


def _occlusion_depth(device, frame, position) -> Target:
    w, h = frame.size
    scale = OCCLUSION_DEPTH_SCALE * frame.supersampling
    target = device.targets.target(
        "occlusion_depth", (math.ceil(w / scale), math.ceil(h / scale)), [(1, "f4")])
    program = device.programs.get("fullscreen.vert", "occlusion_depth.frag")
    set_uniforms(program, u_scale=scale)
    device.targets.draw_fullscreen(program, target, g_position=position)
    return target
