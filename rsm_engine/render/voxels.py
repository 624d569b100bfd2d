"""Pass: a binary voxel grid of the shadow casters, for the gather's world-space occlusion
(indirect.frag marches it from each receiver towards its RSM samples, voxel_trace.glsl).

Binary voxelization after Eisemann & Decoret 2006 ("Fast scene voxelization and
applications"): each fragment ORs one bit, its depth slice, into RGBA32UI targets, 128
slices a texel. OpenGL 4.1 has no integer blending but has logical operations on integer
colour buffers, glEnable(GL_COLOR_LOGIC_OP) with glLogicOp(GL_OR); moderngl has no call
for glLogicOp, so it is loaded through the context's own loader (glcontext: EGL, WGL, CGL
or GLX alike), as is glClearBufferuiv (glClear is undefined on integer buffers).

The build, only when the casters, their places or the resolution change (VoxelCache):
1. the casters drawn along each axis, SUPERSAMPLE times finer than the grid across the
   image (voxelize.vert/.frag): a surface seen edge-on along one axis leaves no fragments
   there, but it does along another;
2. each draw reduced to one texel a voxel column (voxel_reduce.frag); the z draw's is the
   grid's layout already: z columns, texel (x + n_x * (z >> 7), y) holding 128 slices;
3. the x and y draws turned into z columns, 8 columns a fragment into 8 targets
   (voxel_transpose.frag), and ORed into the grid (voxel_interleave.frag);
4. dilated levels: the set voxels grown by 1, 2, 4 ... 32 voxels in every direction
   (voxel_dilate.frag, a cube each, by doubling), and from them one 4-bit code a voxel
   (voxel_codes.frag): how many levels are empty there. Where the level of radius r is
   empty, the segment may step out of the cube of that radius around the voxel without
   crossing a set voxel, so the march needs one lookup a step (voxel_trace.glsl).

The grid is the casters' bounding box in cubic voxels, `resolution` of them along its
longest side (as Blender's fluid domains count their divisions), every count a multiple
of 8; docs/design.md weighs the resolution.
"""
from __future__ import annotations

import ctypes
import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING

import moderngl
import numpy as np

if TYPE_CHECKING:
    from .frame import Device, Frame, Geometry

GL_COLOR_LOGIC_OP = 0x0BF2
GL_OR = 0x1507
GL_COPY = 0x1503
GL_COLOR = 0x1800
SUPERSAMPLE = 2  # draw pixels per voxel edge: thin objects that cover no voxel centre land
# The surfaces are moved this many voxels in, against their normals, before the draws
# (voxelize.vert; at most a quarter of an object's thickness, geometry.Batch.thickness): a
# voxel is set wherever a surface crosses it, so the grid reaches 0 to 1 voxel past every
# surface, half a voxel on average, and closed gaps and darkened the bounce beside
# occluders (docs/design.md "The voxels' reach"). Moved in by half a voxel the grid
# reaches -0.5 to 0.5 voxel past it, none on average; the march's ends need only half the
# push (indirect.VOXEL_PUSH).
INWARD = 0.5
MARGIN = 1.5  # voxels around the casters' box, so surfaces on it lie inside the grid
RESOLUTIONS = (32, 512)  # the range a grid's longest side may have, in voxels
RADII = (0, 1, 2, 4, 8, 16, 32)  # voxels each stacked level is grown by (0: the voxels)


class VoxelError(RuntimeError):
    """This OpenGL driver cannot build the grid (no glLogicOp)."""


@dataclass(frozen=True)
class GridBox:
    """Where the grid lies: its world corner, the voxel edge, and the voxels per axis."""

    lo: np.ndarray
    voxel: float
    counts: tuple  # (n_x, n_y, n_z), multiples of 8
    # The codes' texture holds 2^row_shift groups of 8 z slices a row of n_x texels: all
    # n_z / 8 in one row where the texture is that wide (row_shift None), else in rows of
    # n_y texels stacked (a 512-voxel cube's one row is 32768 texels; llvmpipe and most
    # GPUs take 16384).
    row_shift: int | None = None

    @classmethod
    def around(cls, bounds, resolution: int, max_texture: int = 16384) -> GridBox:
        lo, hi = (np.asarray(b, np.float64) for b in bounds)
        extent = hi - lo
        longest = max(float(extent.max()), 1e-6)
        n = int(min(max(resolution, RESOLUTIONS[0]), RESOLUTIONS[1]))
        # The longest side gets n voxels including the margin on both ends.
        voxel = longest / (n - 2 * MARGIN)
        counts = tuple(int(min(n, 8 * math.ceil((e / voxel + 2 * MARGIN) / 8)))
                       for e in extent)
        centre = (lo + hi) / 2
        return cls(centre - voxel * np.array(counts) / 2, voxel, counts,
                   _row_shift(counts, max_texture))

    @property
    def codes_size(self) -> tuple:
        """The codes' texture (width, height) in texels."""
        nx, ny, nz = self.counts
        if self.row_shift is None:
            return nx * nz // 8, ny
        per_row = 1 << self.row_shift
        return nx * per_row, ny * -(-(nz // 8) // per_row)

    def defines(self) -> dict:
        return {} if self.row_shift is None else {"VOXEL_ROW_SHIFT": self.row_shift}

    @property
    def extent(self) -> np.ndarray:
        return self.voxel * np.array(self.counts, np.float64)


@dataclass
class VoxelGrid:
    """The grid on the GPU: per voxel the count of empty levels (RADII), 4 bits, 8 voxels
    along z a texel: texel (x + n_x * (z >> 3), y), bits 4 (z & 7) ... (voxel_codes.frag)."""

    box: GridBox
    codes: moderngl.Texture  # R32UI

    def uniforms(self) -> dict:
        return dict(u_grid_lo=self.box.lo, u_voxel=float(self.box.voxel),
                    u_grid_counts=tuple(self.box.counts))

    def textures(self) -> dict:
        return dict(u_voxels=self.codes)

    def defines(self) -> dict:
        return self.box.defines()

    @property
    def nbytes(self) -> int:
        return self.codes.width * self.codes.height * 4

    def empty_levels(self) -> np.ndarray:
        """The codes as an int array [x, y, z] (tests): 0 a set voxel, c > 0 the levels
        0 ... c - 1 empty there."""
        nx, ny, nz = self.box.counts
        width, height = self.box.codes_size
        words = np.frombuffer(self.codes.read(), np.uint32).reshape(height // ny, ny,
                                                                      width // nx, nx)
        words = words.transpose(1, 0, 2, 3).reshape(ny, -1, nx)[:, :nz // 8]
        nibbles = (words[..., None] >> (4 * np.arange(8, dtype=np.uint32))) & 15
        return nibbles.transpose(2, 0, 1, 3).reshape(nx, ny, nz).astype(np.int32)

    def read(self, level: int = 0) -> np.ndarray:
        """One level as a bool array [x, y, z] (tests): the voxels set, or within RADII[level]
        of a set one."""
        return self.empty_levels() <= level

    def release(self):
        self.codes.release()


class VoxelCache:
    """The last grids built, kept while the casters, their places and the resolution are
    the same (an unchanged frame of an animation, a viewport redraw). Up to KEEP grids of
    different resolutions are kept: the Rendered viewport's first frame after a change
    takes its own (Viewport Voxel Resolution) and its refined frames the render's, so
    navigating does not build both again for every change."""

    KEEP = 2

    def __init__(self):
        self._grids: dict = {}  # key -> VoxelGrid, the last used last
        self.builds = 0  # grids built so far (tests, scripts/bench.py)
        self._gl: GlCalls | None = None

    @property
    def grid(self) -> VoxelGrid | None:
        """The grid used last (scripts/bench_indirect.py reads its size)."""
        return next(reversed(self._grids.values()), None)

    def get(self, device: Device, frame: Frame, geometry: Geometry) -> VoxelGrid:
        box = GridBox.around(geometry.bounds, frame.voxel_resolution,
                             int(device.ctx.info["GL_MAX_TEXTURE_SIZE"]))
        casters = tuple(b.key for b in geometry.casters)
        key = (casters, tuple(box.lo), box.voxel, box.counts, INWARD)
        grid = self._grids.pop(key, None)
        if grid is None:
            for old in [k for k in self._grids if k[0] != casters]:  # the casters moved
                self._grids.pop(old).release()
            while len(self._grids) >= self.KEEP:
                self._grids.pop(next(iter(self._grids))).release()
            if self._gl is None:
                self._gl = GlCalls(device.ctx)
            grid = build_grid(device, geometry.casters, box, self._gl)
            self.builds += 1
        self._grids[key] = grid
        return grid

    def release(self):
        for grid in self._grids.values():
            grid.release()
        self._grids.clear()


def _row_shift(counts, max_texture: int) -> int | None:
    nx, ny, nz = counts
    if nx * nz // 8 <= max_texture:
        return None
    shift = int(math.floor(math.log2(max_texture // nx)))
    if ny * -(-(nz // 8) >> shift) > max_texture:  # (nx, ny, nz <= 512 never get here)
        raise VoxelError(f"a voxel grid of {nx}x{ny}x{nz} does not fit this GPU's textures")
    return shift


# -- the build -----------------------------------------------------------------------------
class GlCalls:
    """The two GL calls moderngl lacks, through the context's own loader."""

    def __init__(self, ctx):
        load = getattr(getattr(ctx.mglo, "_context", None), "load", None)
        logic_op = load("glLogicOp") if load is not None else 0
        clear = load("glClearBufferuiv") if load is not None else 0
        if not logic_op or not clear:
            raise VoxelError("this OpenGL driver does not expose glLogicOp")
        self.logic_op = ctypes.CFUNCTYPE(None, ctypes.c_uint)(logic_op)
        self._clear = ctypes.CFUNCTYPE(None, ctypes.c_uint, ctypes.c_int,
                                       ctypes.POINTER(ctypes.c_uint))(clear)
        self._zero = (ctypes.c_uint * 4)()

    def clear(self, fbo, attachments):
        fbo.use()
        for i in range(attachments):
            self._clear(GL_COLOR, i, self._zero)


class _Build:
    """The textures of one build: released at the end but for the grid's levels."""

    def __init__(self, device: Device, gl: GlCalls):
        self.device, self.ctx, self.gl = device, device.ctx, gl
        self.made: list = []

    def textures(self, size, count=1):
        out = []
        for _ in range(count):
            texture = self.ctx.texture(tuple(int(v) for v in size), 4, dtype="u4")
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            out.append(texture)
        fbo = self.ctx.framebuffer(out)
        self.made += out + [fbo]
        return out, fbo

    def fullscreen(self, program, fbo, **textures):
        fbo.use()
        for unit, (name, texture) in enumerate(textures.items()):
            texture.use(location=unit)
            if program.get(name, None) is not None:
                program[name].value = unit
        vao = self.ctx.vertex_array(program, [])
        vao.render(moderngl.TRIANGLES, vertices=3)
        vao.release()

    @contextmanager
    def logic_or(self):
        """Draws inside OR their output into the target's bits."""
        self.ctx.enable_direct(GL_COLOR_LOGIC_OP)
        self.gl.logic_op(GL_OR)
        try:
            yield
        finally:
            self.gl.logic_op(GL_COPY)
            self.ctx.disable_direct(GL_COLOR_LOGIC_OP)

    def keep(self, texture):
        self.made.remove(texture)
        return texture

    def release(self):
        for obj in self.made:
            obj.release()


def _set(program, **uniforms):
    for name, value in uniforms.items():
        if program.get(name, None) is not None:
            program[name].value = value


def build_grid(device: Device, casters, box: GridBox, gl: GlCalls | None = None) -> VoxelGrid:
    build = _Build(device, gl or GlCalls(device.ctx))
    device.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
    try:
        draws = [_draw_axis(build, casters, box, axis) for axis in range(3)]
        counts = box.counts
        nx, ny, nz = counts
        blocks = -(-nz // 128)
        (levels,), stack = build.textures((nx * blocks, ny * len(RADII)))
        stack.viewport = (0, 0, nx * blocks, ny)  # level 0
        _reduce(build, draws[2], stack, nx)  # the z draw: z columns already
        for axis in (0, 1):
            columns = counts[(axis + 1) % 3]
            (reduced,), fbo = build.textures((columns * -(-counts[axis] // 128),
                                              counts[(axis + 2) % 3]))
            _reduce(build, draws[axis], fbo, columns)
            _transpose(build, reduced, counts, axis, stack)
        _dilate(build, levels, stack, counts)
        grid = VoxelGrid(box, build.keep(_codes(build, levels, box)))
    finally:
        build.release()
    return grid


def _draw_axis(build: _Build, casters, box: GridBox, axis: int):
    """The casters seen along one axis into SUPERSAMPLE-times finer targets (bits ORed)."""
    counts = box.counts
    u, v, depth = counts[(axis + 1) % 3], counts[(axis + 2) % 3], counts[axis]
    attachments = -(-depth // 128)
    textures, fbo = build.textures((u * SUPERSAMPLE, v * SUPERSAMPLE), attachments)
    build.gl.clear(fbo, attachments)
    program = build.device.programs.get("voxelize.vert", "voxelize.frag",
                                        SLICE_TARGETS=attachments)
    _set(program, u_grid_lo=tuple(box.lo), u_grid_extent=tuple(box.extent), u_axis=axis,
         u_slices=depth)
    with build.logic_or():
        fbo.use()
        for batch in casters:  # each moved in by INWARD voxels, a quarter of its thickness
            _set(program, u_inward=min(INWARD * box.voxel, batch.thickness / 4))
            build.device.geometry.draw(program, [batch], lambda material: None)
    return textures


def _reduce(build: _Build, draw, fbo, columns):
    program = build.device.programs.get("fullscreen.vert", "voxel_reduce.frag")
    _set(program, u_columns=columns, u_super=SUPERSAMPLE)
    samplers = {f"u_draw{i}": draw[min(i, len(draw) - 1)] for i in range(4)}
    build.fullscreen(program, fbo, **samplers)


def _transpose(build: _Build, reduced, counts, axis, level0_fbo):
    """The x (axis 0) or y (axis 1) draw into z columns, ORed into level 0."""
    nx, ny, nz = counts
    blocks = -(-nz // 128)
    size = (nx // 8 * blocks, ny) if axis == 0 else (nx * blocks, ny // 8)
    parts, fbo = build.textures(size, 8)
    program = build.device.programs.get("fullscreen.vert", "voxel_transpose.frag", AXIS=axis)
    _set(program, u_counts=tuple(counts))
    build.fullscreen(program, fbo, u_draw=reduced)
    program = build.device.programs.get("fullscreen.vert", "voxel_interleave.frag",
                                        AXIS=axis)
    _set(program, u_counts=tuple(counts))
    with build.logic_or():
        build.fullscreen(program, level0_fbo, **{f"u_part{i}": t for i, t in enumerate(parts)})


def _codes(build: _Build, levels, box: GridBox):
    codes = build.ctx.texture(box.codes_size, 1, dtype="u4")
    codes.filter = (moderngl.NEAREST, moderngl.NEAREST)
    fbo = build.ctx.framebuffer([codes])
    build.made += [codes, fbo]
    program = build.device.programs.get("fullscreen.vert", "voxel_codes.frag",
                                        **box.defines())
    _set(program, u_counts=tuple(box.counts), u_levels_count=len(RADII))
    build.fullscreen(program, fbo, u_levels=levels)
    return codes


def _dilate(build: _Build, levels, stack, counts):
    """Levels 1 ... of the stack, each the one before grown (RADII), through a plane pass
    into a temporary texture and a z pass back into the stack."""
    nx, ny, nz = counts
    width = nx * -(-nz // 128)
    (temp,), temp_fbo = build.textures((width, ny))
    plane = build.device.programs.get("fullscreen.vert", "voxel_dilate.frag", PLANE=1)
    slices = build.device.programs.get("fullscreen.vert", "voxel_dilate.frag")
    for level in range(1, len(RADII)):
        radius = RADII[level] - RADII[level - 1]
        _set(plane, u_counts=tuple(counts), u_radius=radius, u_source_row=(level - 1) * ny,
             u_target_row=0)
        build.fullscreen(plane, temp_fbo, u_source=levels)
        _set(slices, u_counts=tuple(counts), u_radius=radius, u_source_row=0,
             u_target_row=level * ny)
        stack.viewport = (0, level * ny, width, ny)
        build.fullscreen(slices, stack, u_source=temp)
