# SPDX-License-Identifier: GPL-3.0-or-later
"""Evaluated depsgraph -> the core's plain ``Scene``: in full (``extract_scene``, a walk of
every object instance) or patched (``update_scene``: the viewport's last walk with the
depsgraph's updates applied).

The extraction modules are the only ones that read Blender scene data: this one walks the
scene, objects.py reads an object (instances, lights, cameras), meshes.py its geometry,
materials.py its materials, images and the world. Instances of the same data share one
``Mesh``; unchanged meshes and images come from the scene cache.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import bpy

from ..render.scene import Scene
from . import materials, meshes, node_inputs, objects, scene_cache
from .errors import ExtractError

# Object types whose evaluated geometry we read through Object.to_mesh().
_TO_MESH_TYPES = {'CURVE', 'SURFACE', 'FONT', 'META'}
# Geometry this engine does not draw (no triangles to rasterize); reported as a warning.
_UNSUPPORTED = {'CURVES': "hair curves", 'POINTCLOUD': "point clouds", 'VOLUME': "volumes"}
# Bad data left out, reported the same way ("RSM + VSM does not render <kind>: <names>"). The
# core drops triangles with a non-finite vertex by itself; the report names the objects.
NON_FINITE_FACES = "faces with NaN or infinite vertex coordinates"
NON_FINITE_OBJECTS = "objects with a NaN or infinite transform"
NON_FINITE_LIGHTS = "lights with a NaN or infinite transform, colour or power"
NO_TANGENTS = ("normal maps on meshes whose tangents could not be computed (the mesh's own "
               "normals stand in)")
NARROW_SPREAD = "the Spread of area lights below 180 degrees (shaded as a plain emitter)"
# Material nodes read as plain values instead (materials.material_gaps), reported the same way.
MATERIAL_NODES = ("material nodes beyond plain colours and values (the Viewport Display "
                  "colour or the socket's own value stands in)")


@dataclass
class Stats:
    meshes: int = 0
    instances: int = 0
    triangles: int = 0  # summed over instances
    lights: int = 0
    skipped: dict = field(default_factory=dict)  # what was left out -> object names


@dataclass
class SceneIndex:
    """Where a full walk put each object and material, so update_scene can patch them."""

    meshes: dict = field(default_factory=dict)  # mesh object pointer -> Scene.instances index
    lights: dict = field(default_factory=dict)  # light object pointer -> Scene.lights index
    instanced: set = field(default_factory=set)  # instanced objects and their instancers
    materials: dict = field(default_factory=dict)  # material pointer (0: none) -> index
    # (pointers are the original, not the evaluated, datablocks': those last between syncs)


def border_pixels(render, width, height):
    """The border render window in pixels (x0, y0, x1, y1), bottom-up, as Blender
    computes it (float-to-int truncation, pipeline.cc), or None for a full frame."""
    if not render.use_border:
        return None
    x0, x1 = int(render.border_min_x * width), int(render.border_max_x * width)
    y0, y1 = int(render.border_min_y * height), int(render.border_max_y * height)
    if x1 - x0 < 1 or y1 - y0 < 1:
        raise ExtractError("Border render region is empty")
    if (x0, y0, x1, y1) == (0, 0, width, height):
        return None
    return x0, y0, x1, y1


# --------------------------------------------------------------------------- the full walk

def extract_scene(depsgraph, camera_obj, width, height, window=None, should_stop=None,
                  cache=None):
    """Build the core Scene for ``depsgraph`` seen from ``camera_obj``.

    ``width``/``height`` are the full frame in pixels (resolution % applied), ``window`` the
    border render rectangle from ``border_pixels`` or None. Returns (Scene, Stats), or
    (None, Stats) when ``should_stop()`` asked to cancel. ``camera_obj`` None leaves
    ``Scene.camera`` None (the viewport sets its own). Unchanged meshes and images come from
    ``cache`` (a scene_cache.CachePass, by default the final renders' pass of the shared
    cache), which also gets the walk's SceneIndex.
    """
    if cache is None:
        cache = scene_cache.shared().begin("final")
    walk = _Walk(cache)
    for n, inst in enumerate(depsgraph.object_instances):
        if should_stop is not None and n % 1024 == 1023 and should_stop():
            return None, walk.stats
        walk.add(inst)
    walk.flush_pending()
    walk.stats.instances = len(walk.instances)
    walk.stats.lights = len(walk.lights)
    scene_eval = depsgraph.scene_eval
    camera = None if camera_obj is None else objects.camera_from_blender(
        camera_obj, depsgraph, width, height, scene_eval.render, window)
    cache.index = walk.index
    cache.finish()
    scene = Scene(camera=camera, meshes=walk.meshes, instances=walk.instances,
                  materials=walk.materials, lights=walk.lights,
                  world=materials.world_from_blender(scene_eval.world))
    return scene, walk.stats


class _Pending(NamedTuple):
    obj: object
    matrix: object
    visibility: objects.Visibility


class _Walk:
    """One full walk: what it collected so far, and where each object went."""

    def __init__(self, cache):
        self.cache = cache  # scene_cache.CachePass: meshes kept from the last extraction
        self.index = SceneIndex()
        self.meshes, self.instances, self.materials, self.lights = [], [], [], []
        self.mesh_index = {}  # geometry key -> index into self.meshes, or None (no faces)
        self.slots = {}  # (object, data) key -> materials tuple
        self.non_finite = set()  # indices of meshes with NaN or infinite vertices
        self.stats = Stats()
        # Curves, text and metaballs evaluate to a mesh that the depsgraph yields as an
        # instance right after the object (parent = the object), as Blender 3.3+ does. Only
        # when no such mesh follows is the object read through to_mesh(): till then it
        # waits here.
        self.pending = None

    def skip(self, kind, name):
        self.stats.skipped.setdefault(kind, set()).add(name)

    def add(self, inst):
        """One entry of depsgraph.object_instances."""
        obj = inst.object
        if inst.is_instance:
            self.index.instanced.add(obj.original.as_pointer())
            if inst.parent is not None:
                self.index.instanced.add(inst.parent.original.as_pointer())
        if self.pending is not None:
            if self._is_pending_mesh(inst):
                self.pending = None  # handled below as any mesh instance
            else:
                self.flush_pending()
        # Objects hidden from render are already left out of a render depsgraph; the
        # check is for viewport depsgraphs. Instanced objects may be hidden on purpose
        # (the usual geometry-nodes setup) and still render through their instancer.
        if not inst.is_instance and obj.hide_render:
            return
        obj_type = obj.type
        if obj_type == 'LIGHT':
            self.add_light(obj, inst)
            return
        if obj_type != 'MESH' and obj_type not in _TO_MESH_TYPES:
            if obj_type in _UNSUPPORTED:
                self.skip(_UNSUPPORTED[obj_type], obj.name)
            return
        if not inst.show_self:
            return
        visibility = objects.ray_visibility(obj, inst.parent if inst.is_instance else None)
        if not (visibility.camera or visibility.shadow):
            return
        if obj_type == 'MESH':
            self.add_mesh(obj, inst.matrix_world, visibility, direct=not inst.is_instance)
        elif not inst.is_instance:  # instanced ones bring their mesh as nested instances
            self.pending = _Pending(obj, inst.matrix_world.copy(), visibility)

    def _is_pending_mesh(self, inst):
        """Whether ``inst`` is the evaluated mesh of the pending curve, text or metaball."""
        parent = inst.parent
        return (inst.is_instance and parent is not None and inst.object.type == 'MESH'
                and parent.original == self.pending.obj.original)

    def flush_pending(self):
        if self.pending is not None:
            self.add_mesh(*self.pending, direct=False)
            self.pending = None

    def add_light(self, obj, inst):
        light = objects.light_from_blender(obj, inst.matrix_world)
        if light is None:
            return
        if not objects.light_is_finite(light):
            self.skip(NON_FINITE_LIGHTS, obj.name)
            return
        if objects.narrowed_spread(obj):
            self.skip(NARROW_SPREAD, obj.name)
        if not inst.is_instance:
            self.index.lights[obj.original.as_pointer()] = len(self.lights)
        self.lights.append(light)

    def add_mesh(self, obj, matrix, visibility, direct):
        """An instance of obj's geometry; ``direct`` for the object itself (not instanced),
        which update_scene may patch."""
        mesh = self.mesh_for(obj)
        if mesh is None:
            return
        matrix = objects.finite_matrix(matrix)
        if matrix is None:
            self.skip(NON_FINITE_OBJECTS, obj.name)
            return
        if mesh in self.non_finite:
            self.skip(NON_FINITE_FACES, obj.name)
        if direct:
            self.index.meshes[obj.original.as_pointer()] = len(self.instances)
        self.instances.append(objects.mesh_instance(obj, mesh, matrix, self.slots_for(obj),
                                                    visibility))
        self.stats.triangles += len(self.meshes[mesh].indices)

    def mesh_for(self, obj):
        """Index of obj's evaluated geometry in self.meshes (None when it has no faces)."""
        data = obj.data
        if obj.type == 'MESH':
            key = data.as_pointer()
        else:  # to_mesh() depends on the object's own evaluation, not only its data
            key = (obj.original.as_pointer(), data.as_pointer() if data else 0)
        if key in self.mesh_index:
            return self.mesh_index[key]
        mesh = meshes.object_mesh(obj, self.cache)
        position = None
        if mesh is not None:
            position = len(self.meshes)
            self.meshes.append(mesh)
            self.stats.meshes += 1
            if not self.cache.faces_finite(mesh):  # faces, not loose verts
                self.non_finite.add(position)
            if mesh.uvs is not None and mesh.tangents is None and any(
                    node_inputs.normal_map(slot.material) is not None
                    for slot in obj.material_slots):
                self.skip(NO_TANGENTS, obj.name)
        self.mesh_index[key] = position
        return position

    def slots_for(self, obj):
        key = (obj.original.as_pointer(), obj.data.as_pointer() if obj.data else 0)
        slots = self.slots.get(key)
        if slots is None:
            slots = self.slots[key] = tuple(self.material(slot.material)
                                            for slot in obj.material_slots)
        return slots

    def material(self, mat):
        key = mat.original.as_pointer() if mat is not None else 0
        position = self.index.materials.get(key)
        if position is None:
            position = self.index.materials[key] = len(self.materials)
            self.materials.append(materials.material_from_blender(mat, self.cache))
            gaps = materials.material_gaps(mat)
            if gaps:
                self.skip(MATERIAL_NODES, f"{mat.name} ({', '.join(gaps)})")
        return position


# --------------------------------------------------------------------------- patches

class _Change(NamedTuple):
    kind: str  # 'MESH', 'LIGHT', 'MATERIAL' or 'WORLD'
    position: int  # its index in the Scene's instances, lights or materials
    id: object  # the updated datablock


def update_scene(scene, index, updates, depsgraph, cache):
    """``scene`` (a full walk's, with ``index``, its SceneIndex) with ``depsgraph.updates``
    applied, when they are only transforms, visibility, light, material and world parameters
    of plain objects; None when the depsgraph must be walked again. Patched entries are new
    objects, the others are shared with ``scene``. Images come from ``cache``, that walk's
    CachePass."""
    changes = _changes(updates, index)
    if changes is None:
        return None
    instances, lights, mats = list(scene.instances), list(scene.lights), list(scene.materials)
    world = scene.world
    for change in changes:
        if change.kind == 'MESH':
            instance = _patched_instance(change.id, instances[change.position].mesh, index)
            if instance is None:
                return None
            instances[change.position] = instance
        elif change.kind == 'LIGHT':
            light = objects.light_from_blender(change.id, change.id.matrix_world)
            if light is None or not objects.light_is_finite(light):
                return None
            lights[change.position] = light
        elif change.kind == 'MATERIAL':
            material = materials.material_from_blender(change.id, cache)
            old = mats[change.position]
            if (bool(material.images), material.normal_texture is None) != (
                    bool(old.images), old.normal_texture is None):
                return None  # its meshes gain or lose their UVs or tangents
            mats[change.position] = material
        else:
            world = materials.world_from_blender(depsgraph.scene_eval.world)
    return Scene(camera=None, meshes=scene.meshes, instances=instances, materials=mats,
                 lights=lights, world=world)


def _changes(updates, index):
    """The _Changes that ``updates`` ask for, or None when one of them needs a full walk."""
    changes = []
    has_shading_id = any(isinstance(u.id, (bpy.types.Material, bpy.types.World))
                         for u in updates)
    has_light_object = any(isinstance(u.id, bpy.types.Object) and u.id.type == 'LIGHT'
                           for u in updates)
    for update in updates:
        id_ = update.id
        if isinstance(id_, bpy.types.Object):
            key = id_.original.as_pointer()
            if key in index.instanced or id_.is_instancer:
                return None  # its instances move with it: walk again
            if key in index.meshes:
                if update.is_updated_geometry:
                    return None
                changes.append(_Change('MESH', index.meshes[key], id_))
            elif key in index.lights:
                changes.append(_Change('LIGHT', index.lights[key], id_))
            elif id_.type in ('CAMERA', 'EMPTY') and not update.is_updated_geometry:
                continue  # nothing of ours; the view is read at draw time
            else:
                return None  # new, newly visible or not a plain object
        elif isinstance(id_, bpy.types.Material):
            position = index.materials.get(id_.original.as_pointer())
            if position is not None:
                changes.append(_Change('MATERIAL', position, id_))
        elif isinstance(id_, bpy.types.World):
            changes.append(_Change('WORLD', 0, id_))
        elif isinstance(id_, bpy.types.Light):
            if not has_light_object:
                return None
        elif isinstance(id_, bpy.types.Camera):
            continue
        elif isinstance(id_, bpy.types.Mesh) and not update.is_updated_geometry:
            continue  # a material change tags the mesh's shading
        elif isinstance(id_, bpy.types.NodeTree) and has_shading_id:
            continue
        else:
            return None  # the scene, collections, settings, anything else
    return changes


def _patched_instance(obj, mesh, index):
    """The Instance of a moved, re-shown or re-slotted mesh object, or None when a full walk
    must decide (hidden from all rays, a non-finite transform, a material not in the scene)."""
    visibility = objects.ray_visibility(obj)
    matrix = objects.finite_matrix(obj.matrix_world)
    slots = tuple(index.materials.get(slot.material.original.as_pointer()
                                      if slot.material else 0)
                  for slot in obj.material_slots)
    if not (visibility.camera or visibility.shadow) or matrix is None or None in slots:
        return None
    return objects.mesh_instance(obj, mesh, matrix, slots, visibility)
