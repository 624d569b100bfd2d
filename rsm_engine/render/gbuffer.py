"""What the camera sees: the G-buffer at the pixel centres (gbuffer.frag), the film's extra
samples inside each pixel (the same shader, jittered), and the coarse view depth the
gather's occlusion test reads (occlusion_depth.frag). What a sample holds is laid out in
shaders/surface_sample.glsl."""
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
# The G-buffer at the pixel centres: position + view depth, normal (w 0: background),
# albedo[, emission]; the film's samples: view depth + packed normal, albedo[, emission].
GBUFFER_FORMAT = (4, "f4")
SAMPLE_FORMATS = ((2, "f4"), (4, "f1"))
SAMPLE_EMISSION_FORMAT = (4, "f2")


@dataclass(frozen=True)
class GBuffer:
    """What the camera sees, per full-resolution pixel."""

    target: Target  # position + view depth, normal (w 0: background), albedo[, emission]
    camera: dict  # the camera's u_camera_* uniforms, which the gather's occlusion test reads
    occlusion_depth: Target | None  # the coarse view depth, with Screen Space occlusion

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

    def textures(self) -> dict:
        """surface_sample.glsl's samplers of the pixel centres."""
        return dict(g_position=self.position, g_normal=self.normal, g_albedo=self.albedo,
                    g_emission=self.emission)


@dataclass(frozen=True)
class FilmSamples:
    """The film's extra samples of every pixel (frame.film.offsets[1:]), one target each."""

    targets: tuple  # sample k at targets[k - 1]: view depth + normal, albedo[, emission]

    def textures(self, k) -> dict:
        """surface_sample.glsl's samplers of sample k (1 to film.samples - 1)."""
        textures = self.targets[k - 1].textures
        return dict(f_geometry=textures[0], f_albedo=textures[1],
                    f_emission=textures[2] if len(textures) > 2 else None)


def camera_uniforms(camera, size) -> dict:
    """The camera's u_camera_* uniforms for a frame of ``size`` render pixels."""
    view = np.asarray(camera.view_matrix, np.float64)
    cam_to_world = np.linalg.inv(view)
    view_proj = np.asarray(camera.projection_matrix, np.float64) @ view
    forward = -cam_to_world[:3, 2]
    origins, rays = _camera_rays(view_proj, cam_to_world[:3, 3], forward, size)
    return dict(u_camera_view_proj=view_proj, u_camera_pos=cam_to_world[:3, 3],
                u_camera_forward=forward, u_camera_origins=origins, u_camera_rays=rays)


def _camera_rays(view_proj, eye, forward, size) -> tuple:
    """surface_sample.glsl's u_camera_origins and u_camera_rays: the point at planar depth
    t through window point w is O (1, w) + t R (1, w), exactly, for both projections."""
    inverse = np.linalg.inv(view_proj)

    def at_depth(window, depth):
        ndc = np.asarray(window, np.float64) / np.asarray(size, np.float64) * 2.0 - 1.0
        near, far = (inverse @ np.array([*ndc, z, 1.0]) for z in (-1.0, 1.0))
        near, far = near[:3] / near[3], far[:3] / far[3]
        dn, df = (float(np.dot(p - eye, forward)) for p in (near, far))
        return near + (far - near) * (depth - dn) / (df - dn)

    columns = []
    for w in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)):
        ray = at_depth(w, 2.0) - at_depth(w, 1.0)
        columns.append((at_depth(w, 1.0) - ray, ray))
    (o0, r0), (ox, rx), (oy, ry) = columns
    pack = lambda a, b, c: np.stack([a, b, c]).astype(np.float32).tobytes()  # noqa: E731
    return pack(o0, ox - o0, oy - o0), pack(r0, rx - r0, ry - r0)  # column-major


def render_gbuffer(device: Device, frame: Frame, geometry: Geometry) -> GBuffer:
    target = device.targets.target("gbuffer", frame.size,
                                   [GBUFFER_FORMAT] * (4 if frame.emission else 3), depth=True)
    uniforms = camera_uniforms(frame.scene.camera, frame.size)
    program = _program(device, frame, uniforms)
    _draw(device, geometry, program, target.fbo)
    occlusion = (_occlusion_depth(device, frame, target.textures[0])
                 if frame.occlusion == "SCREEN" else None)
    return GBuffer(target, uniforms, occlusion)


def render_film_samples(device: Device, frame: Frame, geometry: Geometry,
                        gbuffer: GBuffer) -> FilmSamples:
    """The scene seen at each of the film's extra sample positions (a sub-pixel shift of
    the whole image per sample), into targets of their own; the G-buffer's depth buffer
    is reused for the depth test."""
    film, (w, h) = frame.film, frame.size
    formats = SAMPLE_FORMATS + ((SAMPLE_EMISSION_FORMAT,) if frame.emission else ())
    program = _program(device, frame, gbuffer.camera, FILM_SAMPLE=1)
    targets = []
    for k in range(1, film.samples):
        target = device.targets.target(f"film_sample/{k}", frame.size, formats)
        # The image moves by minus the offset, so the pixel centre sees the offset point.
        set_uniforms(program, u_jitter=-2.0 * film.offsets[k] / np.array([w, h], np.float64))
        fbo = device.ctx.framebuffer(target.textures, gbuffer.target.depth)
        try:
            _draw(device, geometry, program, fbo)
        finally:
            fbo.release()
        targets.append(target)
    return FilmSamples(tuple(targets))


def _program(device, frame, camera, **defines):
    program = device.programs.get("scene.vert", "gbuffer.frag", **frame.emission_define(),
                                  **frame.textures_define(), **defines)
    set_uniforms(program, u_view_proj=camera["u_camera_view_proj"],
                 u_ortho=frame.scene.camera.is_ortho, u_jitter=np.zeros(2), **camera)
    return program


def _draw(device, geometry, program, fbo):
    """What the camera sees through ``program`` into ``fbo`` (cleared first)."""
    ctx = device.ctx
    fbo.use()
    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"

    def set_material(material):
        set_base_color(program, material, device.geometry)
        set_uniforms(program, u_emission=material.emission.astype(np.float64))

    device.geometry.draw(program, geometry.visible, set_material)
    ctx.disable(moderngl.DEPTH_TEST)


def _occlusion_depth(device, frame, position) -> Target:
    w, h = frame.size
    scale = OCCLUSION_DEPTH_SCALE * frame.supersampling
    target = device.targets.target(
        "occlusion_depth", (math.ceil(w / scale), math.ceil(h / scale)), [(1, "f4")])
    program = device.programs.get("fullscreen.vert", "occlusion_depth.frag")
    set_uniforms(program, u_scale=scale)
    device.targets.draw_fullscreen(program, target, g_position=position)
    return target
