"""Scene geometry on the GPU: one vertex and index buffer per mesh, drawn instanced, and
the materials' images as mipmapped textures.

Mesh buffers and image textures stay cached between frames for as long as the host hands
in the same Mesh or ImageTexture object (the Blender bridge keeps unchanged meshes across
animation frames). Triangles are sorted by material slot once, so each slot is one ranged,
instanced draw call.
"""
from __future__ import annotations

import hashlib
import itertools
import math
from dataclasses import dataclass

import moderngl
import numpy as np

from .scene import Material, Scene
from .targets import bind_textures, set_uniforms

DEFAULT_MATERIAL = Material(name="Default")
INSTANCE_FORMAT = "4f 4f 4f 4f 3f 3f 3f/i"
INSTANCE_ATTRIBUTES = ("i_m0", "i_m1", "i_m2", "i_m3", "i_n0", "i_n1", "i_n2")
_UPLOADS = itertools.count(1)  # GpuMesh.serial: a new number for every upload


@dataclass
class GpuMesh:
    vbo: moderngl.Buffer
    ibo: moderngl.Buffer
    ranges: list  # (slot, first triangle, triangle count), sorted by slot
    lo: np.ndarray  # object-space bounds
    hi: np.ndarray
    serial: int = 0  # unique per upload: what was drawn from it can be keyed on it
    tangents: moderngl.Buffer | None = None  # (tangent xyz, bitangent sign) per vertex

    def release(self):
        self.vbo.release()
        self.ibo.release()
        if self.tangents is not None:
            self.tangents.release()

    def attributes(self) -> list:
        """The vertex buffers as vertex_array takes them (tangents only where the mesh has
        them: elsewhere a normal-mapping program reads the default (0, 0, 0, 1), none)."""
        out = [(self.vbo, "3f 3f 2f", "in_position", "in_normal", "in_uv")]
        if self.tangents is not None:
            out.append((self.tangents, "4f", "in_tangent"))
        return out


@dataclass
class Batch:
    """Instances sharing a mesh, materials and visibility flags: one draw per slot."""

    mesh: GpuMesh
    instances: moderngl.Buffer
    count: int
    materials: list  # Material per range of mesh.ranges
    cast_shadow: bool
    visible_camera: bool
    key: tuple = ()  # (mesh serial, digest of the instance matrices): equal while unmoved
    # The thinnest of the instances' object-space extents in world lengths (the bounds'
    # sides times the matrix's axis scales; a flat side, a plane's, does not count): how
    # far the voxel draws may move its surfaces in (voxels.INWARD) without folding it.
    thickness: float = math.inf


def upload_mesh(ctx, mesh) -> GpuMesh | None:
    """Buffers for one mesh; triangles touching a non-finite vertex are left out, so no
    NaN can reach a pixel (the bridge reports them by object name)."""
    finite = np.isfinite(mesh.positions).all(axis=1)
    keep = finite[mesh.indices].all(axis=1)
    if not keep.any():
        return None
    tris, slots_per_tri = mesh.indices[keep], mesh.material_indices[keep]
    order = np.argsort(slots_per_tri, kind="stable")
    indices = np.ascontiguousarray(tris[order])
    slots, first = np.unique(slots_per_tri[order], return_index=True)
    counts = np.diff(np.append(first, len(order)))
    normals = np.where(np.isfinite(mesh.normals), mesh.normals, 0.0)
    positions = np.where(finite[:, None], mesh.positions, 0.0)
    uvs = (np.zeros((len(positions), 2)) if mesh.uvs is None
           else np.where(np.isfinite(mesh.uvs), mesh.uvs, 0.0))
    referenced = np.zeros(len(positions), bool)
    referenced[indices.ravel()] = True
    used = positions[referenced]
    return GpuMesh(
        vbo=ctx.buffer(np.hstack([positions, normals, uvs]).astype(np.float32).tobytes()),
        ibo=ctx.buffer(indices.tobytes()),
        ranges=[(int(s), int(f), int(c)) for s, f, c in zip(slots, first, counts)],
        lo=used.min(axis=0).astype(np.float64),
        hi=used.max(axis=0).astype(np.float64),
        serial=next(_UPLOADS),
        tangents=None if mesh.tangents is None else ctx.buffer(
            np.where(np.isfinite(mesh.tangents), mesh.tangents, 0.0).astype(np.float32)
            .tobytes()),
    )


_SRGB_FORMATS = {3: 0x8C41, 4: 0x8C43}  # GL_SRGB8, GL_SRGB8_ALPHA8


def cycles_encoded(image) -> bool:
    """Whether an image is read as Cycles reads 8-bit sRGB: filtered as its bytes, then
    decoded (surface.glsl image_rgb); with Closest interpolation nothing is blended."""
    return image.srgb and image.pixels.dtype == np.uint8 and image.interpolation != "Closest"


def upload_image(ctx, image, programs) -> tuple:
    """(the mipmapped texture, its bytes, its levels from 1): an image the GL filters as
    it stands, and, where it is cycles_encoded, its bytes alone (level 0, bilinear) and a
    linear-light texture of its level 1 with its mip chain (image_levels.frag, on the
    GPU: the same rule in numpy took 3.5 s for a 4K image)."""
    h, w, components = image.pixels.shape
    if image.pixels.dtype == np.uint8:
        fmt = {"internal_format": _SRGB_FORMATS[components]} if image.srgb else {}
        tex = ctx.texture((w, h), components, image.pixels.tobytes(), dtype="f1", **fmt)
    else:
        tex = ctx.texture((w, h), components, image.pixels.tobytes(), dtype="f4")
    tex.build_mipmaps()
    if image.interpolation == "Closest":
        tex.filter = (moderngl.NEAREST_MIPMAP_NEAREST, moderngl.NEAREST)
    else:
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    repeat = image.extension == "REPEAT"
    tex.repeat_x = tex.repeat_y = repeat
    if not cycles_encoded(image):
        return tex, None, None
    level0 = ctx.texture((w, h), components, image.pixels.tobytes(), dtype="f1")
    level0.filter = (moderngl.LINEAR, moderngl.LINEAR)
    level0.repeat_x = level0.repeat_y = repeat
    size = (max(1, w // 2), max(1, h // 2))
    coarse = ctx.texture(size, 4, dtype="f2")
    fbo = ctx.framebuffer(color_attachments=[coarse])
    program = programs.get("fullscreen.vert", "image_levels.frag")
    set_uniforms(program, u_scale=(w / size[0], h / size[1]))
    bind_textures(program, u_bytes=level0)
    vao = ctx.vertex_array(program, [])
    fbo.use()  # its viewport too
    vao.render(moderngl.TRIANGLES, vertices=3)
    vao.release()
    fbo.release()
    coarse.build_mipmaps()
    coarse.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    coarse.repeat_x = coarse.repeat_y = repeat
    return tex, level0, coarse


def instance_data(matrices: np.ndarray) -> np.ndarray:
    """Per-instance columns of the model matrix and of its cofactor (normal) matrix.
    The cofactor matrix is the inverse transpose up to a scale the shaders normalise away,
    and it exists for singular matrices too."""
    m = np.asarray(matrices, np.float64).reshape(-1, 4, 4)
    c0, c1, c2 = m[:, :3, 0], m[:, :3, 1], m[:, :3, 2]
    normal = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=1)
    model_columns = np.transpose(m, (0, 2, 1)).reshape(-1, 16)
    return np.hstack([model_columns, normal.reshape(-1, 9)]).astype(np.float32)


class GeometryCache:
    def __init__(self, ctx, programs):
        self.ctx = ctx
        self.programs = programs  # gl.Programs: image_levels.frag for sRGB images
        self._meshes: dict = {}  # id(mesh) -> (mesh, GpuMesh | None)
        self._images: dict = {}  # id(image) -> (ImageTexture, upload_image's textures)
        self._frame: list = []  # per-frame buffers and vertex arrays

    def prepare(self, scene: Scene):
        """Upload what is new, drop what is gone, and group instances into batches.
        Returns the batches and the world bounds (lo, hi) of all of them, or None."""
        live = {}
        for mesh in scene.meshes:
            key = id(mesh)
            entry = self._meshes.pop(key, None)
            if entry is None or entry[0] is not mesh:
                if entry is not None and entry[1] is not None:
                    entry[1].release()
                entry = (mesh, upload_mesh(self.ctx, mesh))
            live[key] = entry
        for _, gpu in self._meshes.values():
            if gpu is not None:
                gpu.release()
        self._meshes = live
        self._prepare_images(scene)

        groups: dict = {}
        for inst in scene.instances:
            if not (inst.cast_shadow or inst.visible_camera):
                continue
            key = (inst.mesh, tuple(inst.materials), inst.cast_shadow, inst.visible_camera)
            groups.setdefault(key, []).append(inst.matrix)
        batches = []
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for (mesh_index, slots, cast, visible), matrices in groups.items():
            gpu = self._meshes[id(scene.meshes[mesh_index])][1]
            if gpu is None:
                continue
            matrices = np.asarray(matrices, np.float64).reshape(-1, 4, 4)
            world = np.einsum("nij,cj->nci", matrices, _corners(gpu.lo, gpu.hi))[..., :3]
            lo = np.minimum(lo, world.reshape(-1, 3).min(axis=0))
            hi = np.maximum(hi, world.reshape(-1, 3).max(axis=0))
            data = instance_data(matrices).tobytes()
            buffer = self.ctx.buffer(data)
            self._frame.append(buffer)
            materials = [_material(scene, slots, slot) for slot, _, _ in gpu.ranges]
            key = (gpu.serial, hashlib.blake2b(data, digest_size=16).digest())
            batches.append(Batch(gpu, buffer, len(matrices), materials, cast, visible, key,
                                 _thickness(gpu, matrices)))
        bounds = (lo, hi) if np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) else None
        return batches, bounds

    def _prepare_images(self, scene):
        live = {}
        for image in (i for material in scene.materials for i in material.images):
            if id(image) in live:
                continue
            entry = self._images.pop(id(image), None)
            if entry is None or entry[0] is not image:
                if entry is not None:
                    _release_image(entry)
                entry = (image, *upload_image(self.ctx, image, self.programs))
            live[id(image)] = entry
        for entry in self._images.values():
            _release_image(entry)
        self._images = live

    def image(self, image) -> moderngl.Texture:
        """The texture of an ImageTexture of the scene last prepared."""
        return self._images[id(image)][1]

    def encoded(self, image) -> tuple:
        """(its bytes, its levels from 1) of an image read as Cycles reads 8-bit sRGB
        (cycles_encoded), else (None, None)."""
        return self._images[id(image)][2:4]

    def draw(self, program, batches, uniforms_for_material):
        """Draw each batch's slots with per-material uniforms set by the callback."""
        for batch in batches:
            vao = self.ctx.vertex_array(
                program,
                [*batch.mesh.attributes(),
                 (batch.instances, INSTANCE_FORMAT, *INSTANCE_ATTRIBUTES)],
                index_buffer=batch.mesh.ibo, index_element_size=4, skip_errors=True,
            )
            self._frame.append(vao)
            for (slot, first, count), material in zip(batch.mesh.ranges, batch.materials):
                uniforms_for_material(material)
                vao.render(moderngl.TRIANGLES, vertices=count * 3, first=first * 3,
                           instances=batch.count)

    def frame_buffer(self, data: bytes):
        """A buffer released at the end of the frame."""
        buffer = self.ctx.buffer(data)
        self._frame.append(buffer)
        return buffer

    def frame_vertex_array(self, program, content):
        vao = self.ctx.vertex_array(program, content)
        self._frame.append(vao)
        return vao

    def end_frame(self):
        for obj in self._frame:
            obj.release()
        self._frame.clear()

    def release(self):
        self.end_frame()
        for _, gpu in self._meshes.values():
            if gpu is not None:
                gpu.release()
        self._meshes.clear()
        for entry in self._images.values():
            _release_image(entry)
        self._images.clear()


def _release_image(entry):
    for tex in entry[1:]:
        if tex is not None:
            tex.release()


def _material(scene, slots, slot) -> Material:
    if slot < len(slots):
        index = slots[slot]
        if index is not None and 0 <= index < len(scene.materials):
            return scene.materials[index]
    return DEFAULT_MATERIAL


def _corners(lo, hi) -> np.ndarray:
    return np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


def _thickness(gpu: GpuMesh, matrices: np.ndarray) -> float:
    """Batch.thickness: the smallest non-zero side of the object's bounds, scaled."""
    sides = np.abs(gpu.hi - gpu.lo)[None, :] * np.linalg.norm(matrices[:, :3, :3], axis=1)
    sides = sides[sides > 1e-9]
    return float(sides.min()) if sides.size else math.inf
