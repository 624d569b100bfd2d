# SPDX-License-Identifier: GPL-3.0-or-later
"""Core Meshes and ImageTextures kept from one extraction to the next (viewport updates,
animation frames). Plain bookkeeping: the keys are made where Blender data is read
(meshes.py, materials.py).

The renderer core keeps a mesh's GPU buffers, and an image's texture, for as long as it is
handed the same ``Mesh`` or ``ImageTexture`` object, so handing back the previous frame's
object is what saves both the extraction and the upload. A mesh is looked up in two steps:

1. Identity (meshes.mesh_identity): the evaluated mesh's pointer and ``session_uid``. The
   same pair means untouched data: it is what an interactive viewport hits when only
   transforms, lights or materials change.
2. Content (meshes.content_key, a digest of everything mesh_from_blender reads). A final
   render builds a new depsgraph for every frame, so step 1 misses there; a mesh whose
   content is the same as last frame's is still not extracted or uploaded again, and any
   change (a modifier or shape key that animates) gives another digest.

An image is kept by its pointer with a key of what its pixels depend on
(images._image_key).

Each user (final renders, previews, each viewport) keeps what its last extraction used; the
rest is dropped, so the cache holds at most the meshes and images of the frames on screen.
Meshes and textures are immutable once built, which lets the GL thread render one while the
next is extracted.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass, field

import numpy as np


@dataclass
class _Used:
    """What one user's last extraction used."""

    meshes: set = field(default_factory=set)  # content keys
    identities: dict = field(default_factory=dict)  # mesh identity -> content key
    images: set = field(default_factory=set)  # image pointers


class SceneCache:
    """Meshes and images shared by the users of one process (final renders and viewports)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._meshes = {}  # content key -> Mesh, or None for a mesh without faces
        self._finite = {}  # id(Mesh) -> (Mesh, whether all its faces have finite vertices)
        self._images = {}  # image pointer -> (key, ImageTexture)
        self._users = {}  # user -> _Used of its last finished pass
        self.extractions = 0  # mesh builds, over the cache's life
        self.fingerprints = 0  # content keys computed

    def lookup(self, key):
        """(found, mesh) for a cache key; a None key is never found."""
        with self._lock:
            return key is not None and key in self._meshes, self._meshes.get(key)

    def begin(self, user) -> "CachePass":
        """Start one extraction for ``user``; call the pass's finish() when it completed."""
        with self._lock:
            previous = self._users.get(user, _Used()).identities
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
        live = set().union(*(used.meshes for used in self._users.values()))
        for key in [k for k in self._meshes if k not in live]:
            del self._meshes[key]
        kept = {id(m) for m in self._meshes.values()}
        self._finite = {k: v for k, v in self._finite.items() if k in kept}
        images = set().union(*(used.images for used in self._users.values()))
        for pointer in [p for p in self._images if p not in images]:
            del self._images[pointer]


class CachePass:
    """One extraction's lookups. Counters say what it did (tests and benchmarks read them)."""

    def __init__(self, cache, user, previous_identities):
        self.cache = cache
        self.user = user
        self._previous = previous_identities
        self._used = _Used()
        self.extracted = self.identity_hits = self.content_hits = 0
        self.index = None  # extract.SceneIndex, set by extract_scene for update_scene

    def mesh(self, identity, content_key, build):
        """The core Mesh with this ``identity`` (None: none to go by) or, failing that, whose
        ``content_key()`` matches one cached; else ``build()`` once and keep it."""
        cache = self.cache
        key = self._previous.get(identity) if identity is not None else None
        found, mesh = cache.lookup(key)
        if found:
            self.identity_hits += 1
        else:
            key = content_key()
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
        self._used.meshes.add(key)
        if identity is not None:
            self._used.identities[identity] = key
        return mesh

    def image(self, pointer, key, build):
        """The ImageTexture cached for image ``pointer`` while its ``key`` is the same (a None
        key never matches), else ``build()`` (None: no pixels, not kept). It may be called
        after finish() (the viewport's patches between two full walks): what it reads is
        then kept with this pass's user as well."""
        cache = self.cache
        with cache._lock:
            cached = cache._images.get(pointer)
        if key is not None and cached is not None and cached[0] == key:
            texture = cached[1]
        else:
            texture = build()
            if texture is None:
                return None
        with cache._lock:
            cache._images[pointer] = (key, texture)
            self._used.images.add(pointer)  # the user's record itself once finished
        return texture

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
            cache._users[self.user] = self._used
            cache._evict()


_shared = SceneCache()


def shared() -> SceneCache:
    """The process-wide cache, shared by final renders and viewports."""
    return _shared
