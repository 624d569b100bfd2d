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

from .brdf_tables import brdf_textures
from .targets import set_uniforms
from .uniforms import set_material

if TYPE_CHECKING:
    from .frame import Device, Frame, Geometry
    from .targets import Target

OCCLUSION_DEPTH_SCALE = 4  # output pixels per texel edge of the occlusion test's depth
FLOAT = (4, "f4")
HALF = (4, "f2")  # the lobes' weights: 1e-3 relative is ample
LOBES = ("lobes0", "lobes1", "lobes2", "lobes3")


def _lobe_names(frame: Frame) -> list:
    """The lobes' attachments (SPECULAR), a fourth with METAL_TINT or COAT."""
    if not frame.specular:
        return []
    return list(LOBES[:4 if frame.metal_tint or frame.coat else 3])


def gbuffer_layout(frame: Frame) -> list:
    """The pixel centres' attachments in order, (sampler name, format), as gbuffer.frag
    writes them (shaders/surface_sample.glsl says what each holds)."""
    return ([("g_position", FLOAT), ("g_normal", FLOAT), ("g_albedo", FLOAT)]
            + [(f"g_{name}", HALF) for name in _lobe_names(frame)]
            + ([("g_emission", FLOAT)] if frame.emission else []))


def film_sample_layout(frame: Frame) -> list:
    """A film sample's attachments, as gbuffer.frag writes them with FILM_SAMPLE: view depth
    and the packed normal, the diffuse weight's square root (half floats with a coat, whose
    IOR goes in its alpha), the lobes, emission."""
    return ([("f_geometry", (2, "f4")), ("f_albedo", HALF if frame.coat else (4, "f1"))]
            + [(f"f_{name}", HALF) for name in _lobe_names(frame)]
            + ([("f_emission", HALF)] if frame.emission else []))



@dataclass(frozen=True)
class GBuffer:
    """What the camera sees, per full-resolution pixel."""

    target: Target  # gbuffer_layout's attachments
    names: tuple  # their sampler names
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
        return self.textures().get("g_emission", self.albedo)

    def textures(self) -> dict:
        """surface_sample.glsl's samplers of the pixel centres, by name."""
        return dict(zip(self.names, self.target.textures))


@dataclass(frozen=True)
class FilmSamples:
    """The film's extra samples of every pixel (frame.film.offsets[1:]), one target each."""

    targets: tuple  # sample k at targets[k - 1]: film_sample_layout's attachments
    names: tuple  # their sampler names

    def textures(self, k) -> dict:
        """surface_sample.glsl's samplers of sample k (1 to film.samples - 1), by name."""
        return dict(zip(self.names, self.targets[k - 1].textures))


def material_textures(device: Device, geometry: Geometry) -> dict:
    """What material_table.glsl reads: the lobes' lookup tables and the material table
    (none where nothing is drawn, as when every face of the scene was dropped)."""
    table = geometry.materials
    return dict(brdf_textures(device), u_material_table=table.texture if table else None)


def camera_uniforms(camera, size) -> dict:
    """The camera's u_camera_* uniforms for a frame of ``size`` render pixels."""
    view = np.asarray(camera.view_matrix, np.float64)
    cam_to_world = np.linalg.inv(view)
    view_proj = np.asarray(camera.projection_matrix, np.float64) @ view
    forward = -cam_to_world[:3, 2]
    origins, rays = _camera_rays(view_proj, cam_to_world[:3, 3], forward, size)
    return dict(u_camera_view_proj=view_proj, u_camera_pos=cam_to_world[:3, 3],
                u_camera_forward=forward, u_camera_ortho=camera.is_ortho,
                u_camera_origins=origins, u_camera_rays=rays)


def _camera_rays(view_proj, eye, forward, size) -> tuple:
    """surface_sample.glsl's u_camera_origins and u_camera_rays: the point at planar depth
    t through window point w is O (1, w) + t R (1, w), exactly, for both projections."""
    inverse = np.linalg.inv(view_proj)

    def at_depth(window, depth):
        ndc = np.asarray(window, np.float64) / np.asarray(size, np.float64) * 2.0 - 1.0
        # The near plane and the depth range's middle, not the far plane: with a clip range
        # of 1e-5 to 1e6 m the far plane's w is 0 in float64 (the rays came out NaN).
        near, far = (inverse @ np.array([*ndc, z, 1.0]) for z in (-1.0, 0.0))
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
    layout = gbuffer_layout(frame)
    target = device.targets.target("gbuffer", frame.size, [f for _, f in layout], depth=True)
    uniforms = camera_uniforms(frame.scene.camera, frame.size)
    program = _program(device, frame, uniforms)
    _draw(device, frame, geometry, program, target.fbo)
    occlusion = (_occlusion_depth(device, frame, target.textures[0])
                 if frame.occlusion == "SCREEN" else None)
    return GBuffer(target, tuple(name for name, _ in layout), uniforms, occlusion)


def render_film_samples(device: Device, frame: Frame, geometry: Geometry,
                        gbuffer: GBuffer) -> FilmSamples:
    """The scene seen at each of the film's extra sample positions (a sub-pixel shift of
    the whole image per sample), into targets of their own; the G-buffer's depth buffer
    is reused for the depth test."""
    film, (w, h) = frame.film, frame.size
    layout = film_sample_layout(frame)
    formats = [f for _, f in layout]
    program = _program(device, frame, gbuffer.camera, FILM_SAMPLE=1)
    targets = []
    for k in range(1, film.samples):
        target = device.targets.target(f"film_sample/{k}", frame.size, formats)
        # The image moves by minus the offset, so the pixel centre sees the offset point.
        set_uniforms(program, u_jitter=-2.0 * film.offsets[k] / np.array([w, h], np.float64))
        fbo = device.ctx.framebuffer(target.textures, gbuffer.target.depth)
        try:
            _draw(device, frame, geometry, program, fbo)
        finally:
            fbo.release()
        targets.append(target)
    return FilmSamples(tuple(targets), tuple(name for name, _ in layout))


def _program(device, frame, camera, **defines):
    program = device.programs.get("scene.vert", "gbuffer.frag", **frame.emission_define(),
                                  **frame.emission_map_define(),
                                  **frame.textures_define(), **frame.material_define(),
                                  **frame.surface_define(), **defines)
    set_uniforms(program, u_view_proj=camera["u_camera_view_proj"], u_jitter=np.zeros(2),
                 u_world=np.asarray(frame.scene.world.color[:3], np.float64), **camera)
    return program


def _draw(device, frame, geometry, program, fbo):
    """What the camera sees through ``program`` into ``fbo`` (cleared first)."""
    ctx = device.ctx
    fbo.use()
    fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"

    tables = material_textures(device, geometry) if frame.specular else None

    def set_surface(material):
        set_material(program, material, device.geometry, tables)
        set_uniforms(program, u_emission=material.emission.astype(np.float64))
        if frame.specular:
            set_uniforms(program, **geometry.materials.uniforms(material))

    device.geometry.draw(program, geometry.visible, set_surface)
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
