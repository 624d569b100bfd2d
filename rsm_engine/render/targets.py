"""Render targets and the calls every pass makes on a program.

The pool keeps each target under a name from frame to frame and makes it anew only when
its size or layout changes, so an animation or the viewport allocates nothing per frame.
A pass names its own targets; two passes never share a name.
"""
from __future__ import annotations

from contextlib import contextmanager

import moderngl
import numpy as np


class Target:
    """A framebuffer of nearest-filtered float (or 8-bit) textures, optionally with depth."""

    def __init__(self, ctx, key, size, formats, depth, samples=0):
        self.key = key
        self.size = tuple(size)
        self.textures = []
        for components, dtype in formats:
            tex = ctx.texture(self.size, components, dtype=dtype, samples=samples)
            if not samples:  # a multisample texture is read per sample (texelFetch) only
                tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
                tex.repeat_x = tex.repeat_y = False
            self.textures.append(tex)
        self.depth = ctx.depth_texture(self.size, samples=samples) if depth else None
        self.fbo = ctx.framebuffer(self.textures, self.depth)

    def read(self, attachment, components, dtype="f4"):
        # Straight into a numpy array: no bytes object and no copy, and numpy's large
        # allocations take huge pages, whose first touch is far cheaper.
        w, h = self.size
        out = np.empty((h, w, components), np.float32 if dtype == "f4" else np.uint8)
        self.fbo.read_into(out, components=components, attachment=attachment, dtype=dtype)
        return out

    def release(self):
        self.fbo.release()
        for tex in self.textures:
            tex.release()
        if self.depth is not None:
            self.depth.release()


class Cube:
    """A float cube map, filled face by face from a 2D target's attachment."""

    def __init__(self, ctx, key, size, components, linear):
        self.key = key
        self.texture = ctx.texture_cube((size, size), components, dtype="f4")
        mode = moderngl.LINEAR if linear else moderngl.NEAREST
        self.texture.filter = (mode, mode)
        self.staging = ctx.buffer(reserve=size * size * components * 4)

    def copy_face(self, face, target: Target, attachment, components):
        """GPU-side copy of a 2D attachment into one face, through a pixel buffer."""
        target.fbo.read_into(self.staging, components=components, attachment=attachment,
                             dtype="f4")
        self.texture.write(face, self.staging)

    def release(self):
        self.texture.release()
        self.staging.release()


class TargetPool:
    """The targets of one context, by name, and the vertex arrays of full-screen draws."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.resources: dict = {}  # name -> Target | Cube
        self._fullscreen: dict = {}  # id(program) -> empty vertex array

    def _reuse(self, name, key, make):
        """The resource stored under ``name``, made anew only when ``key`` changed."""
        resource = self.resources.get(name)
        if resource is None or resource.key != key:
            if resource is not None:
                resource.release()
            resource = self.resources[name] = make()
        return resource

    def target(self, name, size, formats, depth=False, samples=0) -> Target:
        """A framebuffer of float textures (``samples`` per texel: multisample ones),
        reused while its size and layout hold."""
        key = (tuple(size), tuple(formats), depth) + ((samples,) if samples else ())
        return self._reuse(name, key,
                           lambda: Target(self.ctx, key, size, formats, depth, samples))

    def keep(self, name, key, make):
        """Any resource with a ``key`` and ``release()`` (such as lookup tables), kept under
        ``name`` and made by ``make()`` when missing or when ``key`` changed."""
        return self._reuse(name, key, make)

    def cube(self, name, size, components, linear) -> Cube:
        key = ("cube", size, components, linear)
        return self._reuse(name, key, lambda: Cube(self.ctx, key, size, components, linear))

    def draw_fullscreen(self, program, target: Target, **textures):
        """One full-screen triangle of ``program`` (fullscreen.vert) into ``target``, with
        ``textures`` bound as bind_textures does; uniforms are set beforehand."""
        target.fbo.use()
        bind_textures(program, **textures)
        vao = self._fullscreen.get(id(program))
        if vao is None:
            vao = self._fullscreen[id(program)] = self.ctx.vertex_array(program, [])
        vao.render(moderngl.TRIANGLES, vertices=3)

    def release_where(self, predicate):
        """Release the targets whose names ``predicate`` is true for."""
        for name in [n for n in self.resources if predicate(n)]:
            self.resources.pop(name).release()

    def release(self):
        for resource in self.resources.values():
            resource.release()
        self.resources.clear()
        for vao in self._fullscreen.values():
            vao.release()
        self._fullscreen.clear()


def set_uniforms(program, **uniforms):
    """Set the uniforms a program uses; the GLSL compiler drops unused ones."""
    for name, value in uniforms.items():
        if value is None or program.get(name, None) is None:
            continue
        if isinstance(value, bytes):  # an array, packed
            program[name].write(value)
        elif isinstance(value, np.ndarray) and value.shape == (4, 4):
            program[name].write(np.ascontiguousarray(value.T, dtype=np.float32).tobytes())
        elif isinstance(value, np.ndarray):
            program[name].value = tuple(float(v) for v in value)
        else:
            program[name].value = value


def bind_textures(program, **textures):
    """Bind textures to consecutive units and point the samplers at them (None: none)."""
    textures = {name: t for name, t in textures.items() if t is not None}
    for unit, (name, texture) in enumerate(textures.items()):
        texture.use(location=unit)
        if program.get(name, None) is not None:
            program[name].value = unit


@contextmanager
def additive(ctx):
    """Draws inside add onto the target: passes that sum over lights."""
    ctx.enable(moderngl.BLEND)
    ctx.blend_func = moderngl.ONE, moderngl.ONE
    try:
        yield
    finally:
        ctx.disable(moderngl.BLEND)
