# SPDX-License-Identifier: GPL-3.0-or-later
"""Core Meshes kept from one extraction to the next (viewport updates, animation frames).

The renderer core keeps a mesh's GPU buffers for as long as it is handed the same ``Mesh``
object, so handing back the previous frame's object is what saves both the extraction and
the upload. A mesh is looked up in two steps:

1. Identity: the evaluated mesh's pointer and ``session_uid``. Blender gives an evaluated
   mesh a new session_uid whenever it evaluates it again (a moved vertex, an animated
   modifier or shape key, a new frame), and never reuses one within a session, while a
   pointer alone can be reused by the allocator. The same pair means untouched data: it
   is what an interactive viewport hits when only transforms, lights or materials change.
2. Content: a SHA-1 over everything ``extract.mesh_from_blender`` reads (positions,
   topology, face materials, sharp flags, custom normals). A final render builds a new
   depsgraph for every frame, so step 1 misses there; a mesh whose content is the same as
   last frame's is still not extracted or uploaded again, and any change (a modifier or
   shape key that animates) gives another digest.

Each user (final renders, each viewport) keeps what its last extraction used; the rest is
dropped, so the cache holds at most the meshes of the frames on screen. Meshes are
immutable once built, which lets the GL thread render one while the next is extracted.
"""
from __future__ import annotations

import hashlib
import threading

import numpy as np

# What decides extract.mesh_from_blender's output: corner positions come from the vertex
# positions and corners, triangles from the face offsets and positions, normals from the
# topology, sharp flags and custom normals, slots from the face material indices. They are
# read as attributes (a plain copy, ~1 ms per million values)...
_ATTRIBUTES = ("position", ".edge_verts", ".corner_vert", ".corner_edge", "material_index",
               "sharp_face", "sharp_edge", "custom_normal")
# attribute data_type -> (foreach_get property, numpy dtype, values per element)
_RAW = {
    'FLOAT': ("value", np.float32, 1), 'INT': ("value", np.int32, 1),
    'BOOLEAN': ("value", np.bool_, 1), 'INT8': ("value", np.int32, 1),
    'FLOAT_VECTOR': ("vector", np.float32, 3), 'FLOAT2': ("vector", np.float32, 2),
    'INT32_2D': ("value", np.int32, 2), 'INT16_2D': ("value", np.int32, 2),
}
# ... or, where they are not all there (an edit-mode mesh evaluates to a wrapper whose
# ``attributes`` lack positions and topology), through the mesh collections that
# mesh_from_blender reads itself, which are always filled but 10-100x slower.
_COLLECTIONS = (
    ("vertices", "co", np.float32, 3),
    ("edges", "vertices", np.int32, 2),
    ("edges", "use_edge_sharp", np.bool_, 1),
    ("loops", "vertex_index", np.int32, 1),
    ("loops", "edge_index", np.int32, 1),
    ("polygons", "material_index", np.int32, 1),
    ("polygons", "use_smooth", np.bool_, 1),
)


def _read(items, prop, dtype, width, n):
    out = np.empty(n * width, dtype)
    if n:
        items.foreach_get(prop, out)
    return out.tobytes()


def _attribute_reads(me):
    """(name, attribute, spec) to hash, or None when the attributes cannot be trusted."""
    if me.is_editmode:
        return None
    attrs = me.attributes
    sizes = {'POINT': len(me.vertices), 'EDGE': len(me.edges), 'CORNER': len(me.loops),
             'FACE': len(me.polygons)}
    reads = []
    for name in _ATTRIBUTES:
        attr = attrs.get(name)
        if attr is None:
            if name in ("position", ".corner_vert") and sizes['POINT']:
                return None
            continue
        spec = _RAW.get(attr.data_type)
        if spec is None or len(attr.data) != sizes.get(attr.domain, -1):
            return None
        reads.append((name, attr, spec))
    return reads


def fingerprint(me) -> bytes:
    """SHA-1 digest of everything an evaluated mesh's extraction depends on."""
    h = hashlib.sha1()
    counts = (len(me.vertices), len(me.edges), len(me.loops), len(me.polygons))
    h.update(f"{counts}{getattr(me, 'normals_domain', '')}".encode())
    h.update(_read(me.polygons, "loop_start", np.int32, 1, counts[3]))
    reads = _attribute_reads(me)
    if reads is not None:
        for name, attr, spec in reads:
            h.update(f"{name}:{attr.data_type}:{attr.domain}".encode())
            h.update(_read(attr.data, *spec, len(attr.data)))
    else:
        h.update(b"collections")
        for collection, prop, dtype, width in _COLLECTIONS:
            items = getattr(me, collection)
            h.update(_read(items, prop, dtype, width, len(items)))
    if getattr(me, "has_custom_normals", False) and (reads is None or not any(
            name == "custom_normal" for name, _, _ in reads)):
        # Blender < 4.4 keeps custom normals outside the attributes: hash the result.
        h.update(_read(me.corner_normals, "vector", np.float32, 3, counts[2]))
    return h.digest()


class SceneCache:
    """Meshes shared by the users of one process (final renders and viewports)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._meshes = {}  # content key -> Mesh, or None for a mesh without faces
        self._finite = {}  # id(Mesh) -> (Mesh, whether all its faces have finite vertices)
        self._users = {}  # user -> (content keys, {identity: content key}) of its last pass
        self.extractions = 0  # mesh_from_blender calls, over the cache's life
        self.fingerprints = 0

    def lookup(self, key):
        """(found, mesh) for a cache key; a None key is never found."""
        with self._lock:
            return key is not None and key in self._meshes, self._meshes.get(key)

    def begin(self, user) -> "CachePass":
        """Start one extraction for ``user``; call the pass's finish() when it completed."""
        with self._lock:
            previous = self._users.get(user, (set(), {}))[1]
        return CachePass(self, user, previous)

    def forget(self, user):
        with self._lock:
            self._users.pop(user, None)
            self._evict()

    def clear(self):
        with self._lock:
            self._users.clear()
            self._evict()

    def __len__(self):
        return len(self._meshes)

    def _evict(self):
        live = set().union(*(keys for keys, _ in self._users.values()))
        for key in [k for k in self._meshes if k not in live]:
            del self._meshes[key]
        kept = {id(m) for m in self._meshes.values()}
        self._finite = {k: v for k, v in self._finite.items() if k in kept}


class CachePass:
    """One extraction's lookups. Counters say what it did (tests and benchmarks read them)."""

    def __init__(self, cache, user, previous_identities):
        self.cache = cache
        self.user = user
        self._previous = previous_identities
        self._identities = {}
        self._used = set()
        self.extracted = self.identity_hits = self.content_hits = 0
        self.index = None  # set by extract_scene: what the viewport's incremental sync needs

    def mesh(self, me, name, build, identity=True, uvs=None):
        """The core Mesh for evaluated mesh ``me``: cached, or ``build()`` once. ``uvs``, the
        UVs it will carry (extract.render_uvs), are part of the key: a material that starts
        reading an image changes the Mesh, not the evaluated mesh."""
        cache = self.cache
        ident = None
        if identity:
            uid = getattr(me, "session_uid", None)
            ident = (me.as_pointer(), uid, uvs is not None) if uid is not None else None
        key = self._previous.get(ident) if ident is not None else None
        found, mesh = cache.lookup(key)
        if found:
            self.identity_hits += 1
        else:
            uv_key = None if uvs is None else hashlib.sha1(uvs.tobytes()).digest()
            key = (name, fingerprint(me), uv_key)
            cache.fingerprints += 1
            found, mesh = cache.lookup(key)
            if found:
                self.content_hits += 1
            else:
                mesh = build()
                self.extracted += 1
                cache.extractions += 1
                with cache._lock:
                    cache._meshes[key] = mesh
        self._used.add(key)
        if ident is not None:
            self._identities[ident] = key
        return mesh

    def faces_finite(self, mesh) -> bool:
        """Whether every face of ``mesh`` has finite vertices, computed once per Mesh."""
        cache = self.cache
        entry = cache._finite.get(id(mesh))
        if entry is not None and entry[0] is mesh:
            return entry[1]
        ok = bool(np.isfinite(mesh.positions[mesh.indices]).all())
        with cache._lock:
            cache._finite[id(mesh)] = (mesh, ok)
        return ok

    def finish(self):
        """The extraction completed: keep what it used (and what other users use)."""
        cache = self.cache
        with cache._lock:
            cache._users[self.user] = (self._used, self._identities)
            cache._evict()


_shared = SceneCache()


def shared() -> SceneCache:
    """The process-wide cache, shared by final renders and viewports."""
    return _shared
