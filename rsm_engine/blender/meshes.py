# SPDX-License-Identifier: GPL-3.0-or-later
"""Evaluated Blender meshes -> core ``Mesh``, and the keys the scene cache finds them by.

Geometry is copied with ``foreach_get`` into numpy arrays (no per-vertex Python). A mesh is
looked up in the scene cache first by identity (``mesh_identity``: pointer and session_uid,
the same pair means untouched data), then by content (``fingerprint``: a digest of
everything ``mesh_from_blender`` reads), and only extracted when both miss.
"""
from __future__ import annotations

import hashlib

import numpy as np

from ..render.scene import Mesh
from . import node_inputs


def _get(collection, attr, n, dtype, width=1):
    out = np.empty(n * width, dtype)
    if n:
        collection.foreach_get(attr, out)
    return out.reshape(-1, width) if width > 1 else out


# --------------------------------------------------------------------------- one object's mesh

def object_mesh(obj, cache):
    """The core Mesh of a mesh, curve, text or metaball object's evaluated geometry, from
    ``cache`` (a scene_cache.CachePass) when it is unchanged; None when it has no faces."""
    if obj.type == 'MESH':
        data = obj.data
        return _cached(cache, data, data.name, *render_uvs(data, obj), by_identity=True)
    try:
        me = obj.to_mesh()
    except RuntimeError:
        me = None
    try:
        if me is None:
            return None
        # to_mesh() gives a new mesh each time: only its content can be recognized.
        return _cached(cache, me, obj.name, *render_uvs(me, obj), by_identity=False)
    finally:
        obj.to_mesh_clear()


def _cached(cache, me, name, uvs, tangent_map, by_identity):
    """The tangents (calc_tangents, the slow part of a normal-mapped mesh) are computed only
    when the mesh is built, not to look it up."""
    return cache.mesh(
        identity=mesh_identity(me, uvs, tangent_map) if by_identity else None,
        content_key=lambda: content_key(me, name, uvs, tangent_map),
        build=lambda: mesh_from_blender(me, name=name, uvs=with_tangents(me, uvs,
                                                                         tangent_map)))


def mesh_identity(me, uvs, tangent_map=None):
    """(pointer, session_uid, what it carries per corner) of an evaluated mesh, or None
    without a session_uid. Blender gives an evaluated mesh a new session_uid whenever it
    evaluates it again and never reuses one within a session, while a pointer alone can be
    reused."""
    uid = getattr(me, "session_uid", None)
    corner_width = None if uvs is None else uvs.shape[1]
    return (me.as_pointer(), uid, corner_width, tangent_map) if uid is not None else None


def content_key(me, name, uvs, tangent_map=None):
    """What the Mesh built from ``me`` depends on: its name, its data, the UVs it carries (a
    material that starts reading an image changes the Mesh, not the evaluated mesh) and the
    UV map its tangents follow (with that map's UVs where it is not the render map)."""
    uv_digest = None if uvs is None else hashlib.sha1(uvs.tobytes()).digest()
    tangents = None
    if tangent_map is not None:
        layer = me.uv_layers.get(tangent_map)
        tangents = (tangent_map, None if layer is None or layer.active_render else
                    hashlib.sha1(_get(layer.uv, "vector", len(me.loops), np.float32,
                                      2).tobytes()).digest())
    return (name, fingerprint(me), uv_digest, tangents)


def render_uvs(me, obj=None):
    """((corners, 2) float32 UVs of the render UV map, the UV map whose tangents a Normal Map
    reads) when a material of ``me`` (or one linked to ``obj``'s slots) reads an image
    (node_inputs.reads_uvs), else (None, None): other meshes keep shared smooth vertices.
    The tangent map is None where no material maps normals."""
    mats = list(me.materials) + ([s.material for s in obj.material_slots] if obj else [])
    if not any(node_inputs.reads_uvs(m) for m in mats):
        return None, None
    layer = next((uv for uv in me.uv_layers if uv.active_render), None) or me.uv_layers.active
    if layer is None:
        return None, None
    uvs = _get(layer.uv, "vector", len(me.loops), np.float32, 2)
    maps = [node_inputs.normal_map(m) for m in mats]
    maps = [m for m in maps if m is not None]
    if not maps:
        return uvs, None
    named = maps[0][2]  # the Normal Map node's UV Map, if the mesh has it
    return uvs, named if me.uv_layers.get(named) else layer.name


def with_tangents(me, uvs, tangent_map):
    """The UVs with the tangent map's tangents and bitangent signs after them, (corners, 6),
    as calc_tangents (MikkTSpace) gives them; the UVs alone where it cannot."""
    if uvs is None or tangent_map is None:
        return uvs
    tangents = corner_tangents(me, tangent_map)
    return uvs if tangents is None else np.hstack([uvs, tangents])


def corner_tangents(me, uv_map):
    """(corners, 4) float32: Blender's tangents of ``uv_map`` and the bitangent signs, or
    None where it cannot compute them. calc_tangents takes triangles and quads only: a mesh
    with n-gons gets tangents built alike from its loop triangles (_triangulated_tangents).
    """
    try:
        me.calc_tangents(uvmap=uv_map)
    except RuntimeError:
        return _triangulated_tangents(me, uv_map)
    try:
        return _read_tangents(me)
    finally:
        me.free_tangents()


def _read_tangents(me):
    n = len(me.loops)
    return np.hstack([_get(me.loops, "tangent", n, np.float32, 3),
                      _get(me.loops, "bitangent_sign", n, np.float32)[:, None]])


def _triangulated_tangents(me, uv_map):
    """corner_tangents of a mesh with n-gons, from its loop triangles (the triangles Cycles
    shades), as MikkTSpace builds them: each triangle's dP/du (normalised; the bitangent's
    sign its UV orientation), projected on a corner's normal and weighted by the corner's
    angle, summed over the corners that share a vertex, UV, normal and orientation. Not
    bit-exact MikkTSpace (which also splits and merges groups by angle)."""
    layer = me.uv_layers.get(uv_map)
    if layer is None or not len(me.loop_triangles):
        return None
    n = len(me.loops)
    tris = _get(me.loop_triangles, "loops", len(me.loop_triangles), np.int32, 3)
    corner_vert = _get(me.loops, "vertex_index", n, np.int32)
    co = _get(me.vertices, "co", len(me.vertices), np.float32, 3).astype(np.float64)
    uv = _get(layer.uv, "vector", n, np.float32, 2)
    normal = _get(me.corner_normals, "vector", n, np.float32, 3)
    p, t = co[corner_vert[tris]], uv[tris].astype(np.float64)  # (T, 3, 3), (T, 3, 2)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    tangent = e1 * d2[:, 1:] - e2 * d1[:, 1:]  # dP/du x det
    length = np.linalg.norm(tangent, axis=1, keepdims=True)
    tangent = np.where(length > 0, tangent / np.where(length > 0, length, 1.0), 0.0)
    tangent *= np.where(det < 0, -1.0, 1.0)[:, None]
    sign = np.where(det < 0, -1.0, 1.0)
    sums = np.zeros((n, 3))
    for k in range(3):  # each corner of each triangle
        c = tris[:, k]
        a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cos = np.einsum("ij,ij->i", a, b) / np.maximum(
            np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-30)
        nc = normal[c].astype(np.float64)
        along = tangent - nc * np.einsum("ij,ij->i", tangent, nc)[:, None]
        np.add.at(sums, c, along * np.arccos(np.clip(cos, -1.0, 1.0))[:, None])
    signs = np.ones(n, np.float32)
    signs[tris.ravel()] = np.repeat(sign, 3)
    # corners of one vertex with the same UV, normal and orientation share their tangent
    keys = np.hstack([corner_vert[:, None], uv, normal, signs[:, None]]).astype(np.float64)
    _, group = np.unique(keys, axis=0, return_inverse=True)
    group = group.ravel()
    summed = np.stack([np.bincount(group, sums[:, i]) for i in range(3)], axis=1)[group]
    length = np.linalg.norm(summed, axis=1, keepdims=True)
    summed = np.where(length > 0, summed / np.where(length > 0, length, 1.0), 0.0)
    return np.hstack([summed, signs[:, None]]).astype(np.float32)


# --------------------------------------------------------------------------- geometry

def mesh_from_blender(me, name="", uvs=None) -> Mesh | None:
    """An evaluated bpy Mesh -> core Mesh, or None when it has no faces; ``uvs`` per face
    corner (render_uvs, with the tangents after them where it has them) come along, on a
    vertex per corner."""
    tris = me.loop_triangles
    n_tris = len(tris)
    if n_tris == 0:
        return None
    corners = _get(tris, "loops", n_tris, np.int32, 3)  # (T, 3) corner indices
    tri_materials = _get(tris, "material_index", n_tris, np.int32)
    corner_vert = _get(me.loops, "vertex_index", len(me.loops), np.int32)
    co = _get(me.vertices, "co", len(me.vertices), np.float32, 3)
    domain = getattr(me, "normals_domain", 'CORNER')
    if domain == 'POINT' and uvs is not None:
        # Smooth, but UV seams split vertices: one vertex per face corner.
        normals = vertex_normals(me, co, corner_vert)
        positions, normals, indices = co[corner_vert], normals[corner_vert], corners
    elif domain == 'POINT':
        # All smooth, no custom normals: share vertices.
        normals = vertex_normals(me, co, corner_vert)
        positions, indices = co, corner_vert[corners]
    else:
        # Flat faces, sharp edges or custom split normals: one vertex per face corner.
        normals = _get(me.corner_normals, "vector", len(me.loops), np.float32, 3)
        positions, indices = co[corner_vert], corners
    positions, normals, indices, uvs = _repair_normals(positions, normals, indices, uvs)
    tangents = uvs[:, 2:] if uvs is not None and uvs.shape[1] > 2 else None
    return Mesh(name=name or me.name, positions=positions, normals=normals,
                indices=indices.astype(np.uint32),
                material_indices=tri_materials.astype(np.uint32),
                uvs=None if uvs is None else uvs[:, :2], tangents=tangents)


def vertex_normals(me, co, corner_vert) -> np.ndarray:
    """Smooth vertex normals as Blender computes them (face normals weighted by each
    corner's angle), summed in a fixed order: Blender's own ``vertex_normals`` sum on
    several threads and differ in the last bits from one process to the next, which would
    make the same frame differ between two farm workers."""
    starts = _get(me.polygons, "loop_start", len(me.polygons), np.int64)
    totals = _get(me.polygons, "loop_total", len(me.polygons), np.int64)
    face = np.repeat(np.arange(len(starts)), totals)  # the face of each corner
    start, total = starts[face], totals[face]
    place = np.arange(len(corner_vert)) - start  # the corner's place in its face
    # A NaN or inf vertex makes its faces' normals NaN: _repair_normals replaces them.
    with np.errstate(invalid="ignore", over="ignore"):
        here = co.astype(np.float64)[corner_vert]  # each corner's position
        after = here[start + (place + 1) % total]
        before = here[start + (place - 1) % total]
        face_normals = np.stack([np.bincount(face, c, len(starts))
                                 for c in np.cross(here, after).T], axis=1)  # Newell's method
        face_normals /= np.maximum(np.linalg.norm(face_normals, axis=1, keepdims=True), 1e-30)
        to_before, to_after = before - here, after - here
        to_before /= np.maximum(np.linalg.norm(to_before, axis=1, keepdims=True), 1e-30)
        to_after /= np.maximum(np.linalg.norm(to_after, axis=1, keepdims=True), 1e-30)
        angle = np.arccos(np.clip(np.einsum("ij,ij->i", to_before, to_after), -1.0, 1.0))
        weighted = face_normals[face] * angle[:, None]
        normals = np.stack([np.bincount(corner_vert, c, len(co)) for c in weighted.T], axis=1)
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        return (normals / np.where(length > 0, length, 1.0)).astype(np.float32)


def _repair_normals(positions, normals, indices, uvs=None):
    """Triangles with a zero-length or non-finite normal at a corner get their own
    geometric normal, on corners of their own (which keep their UVs). Blender leaves a smooth
    vertex's normal at zero when its faces cancel (a double-sided sheet) and NaN next to a
    NaN vertex; either would shade as NaN."""
    length2 = np.einsum("ij,ij->i", normals, normals)
    bad = ~(length2 > 1e-12)  # also catches NaN
    if not bad.any():
        return positions, normals, indices, uvs
    fix = bad[indices].any(axis=1)
    corners = positions[indices[fix]].astype(np.float64)  # (k, 3 corners, xyz)
    with np.errstate(invalid="ignore", over="ignore"):
        normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        # Degenerate (never rasterized) and non-finite (dropped by the core) triangles only
        # need something finite.
        normal = np.where(length > 0, normal / np.where(length > 0, length, 1.0),
                          (0.0, 0.0, 1.0))
    n_fixed = int(fix.sum())
    if uvs is not None:
        uvs = np.concatenate([uvs, uvs[indices[fix]].reshape(-1, uvs.shape[1])])
    indices = indices.copy()
    indices[fix] = len(positions) + np.arange(3 * n_fixed).reshape(n_fixed, 3)
    positions = np.concatenate([positions, corners.reshape(-1, 3).astype(np.float32)])
    normals = np.concatenate([normals, np.repeat(normal, 3, axis=0).astype(np.float32)])
    return positions, normals, indices, uvs


# --------------------------------------------------------------------------- fingerprint

# What decides mesh_from_blender's output: corner positions come from the vertex positions
# and corners, triangles from the face offsets and positions, normals from the topology,
# sharp flags and custom normals, slots from the face material indices. They are read as
# attributes (a plain copy, ~1 ms per million values)...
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
    digest = hashlib.sha1()
    counts = (len(me.vertices), len(me.edges), len(me.loops), len(me.polygons))
    digest.update(f"{counts}{getattr(me, 'normals_domain', '')}".encode())
    digest.update(_read(me.polygons, "loop_start", np.int32, 1, counts[3]))
    reads = _attribute_reads(me)
    if reads is not None:
        for name, attr, spec in reads:
            digest.update(f"{name}:{attr.data_type}:{attr.domain}".encode())
            digest.update(_read(attr.data, *spec, len(attr.data)))
    else:
        digest.update(b"collections")
        for collection, prop, dtype, width in _COLLECTIONS:
            items = getattr(me, collection)
            digest.update(_read(items, prop, dtype, width, len(items)))
    if getattr(me, "has_custom_normals", False) and (reads is None or not any(
            name == "custom_normal" for name, _, _ in reads)):
        # Blender < 4.4 keeps custom normals outside the attributes: hash the result.
        digest.update(_read(me.corner_normals, "vector", np.float32, 3, counts[2]))
    return digest.digest()
