"""Issue 15's sphere rows, shared by spheres_spot and spheres_area (not a scene itself): two
staggered rows of five spheres of roughness 0.1 to 0.9 on a grey floor, a red dielectric
(Principled, default Specular IOR Level 0.5) in front and gold metal behind, each back
sphere between two front ones so that none is hidden."""
import math

import bpy

from . import _common as C

ROUGHNESS = (0.1, 0.3, 0.5, 0.7, 0.9)
RADIUS = 0.3
SPACING = 0.8
ROWS = {"dielectric": dict(y=0.0, dx=0.0, color=(0.8, 0.1, 0.05), metallic=0.0),
        "metal": dict(y=0.75, dx=0.4, color=(0.95, 0.7, 0.35), metallic=1.0)}


def sphere_name(kind, roughness):
    return f"{kind}_{roughness:.1f}"


def principled(name, color, roughness, metallic):
    m = bpy.data.materials.new(name)
    m.diffuse_color = (*color, 1.0)
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Metallic"].default_value = metallic
    bsdf.inputs["Specular IOR Level"].default_value = 0.5
    if "Diffuse Roughness" in bsdf.inputs:
        bsdf.inputs["Diffuse Roughness"].default_value = 0.0
    return m


def build(resolution, light):
    """The rows under ``light``: 'SPOT' (radius 0.1 m) or 'AREA' (a 1 m square)."""
    C.reset(resolution)
    C.box("Floor", (-4.0, -3.0, -0.1), (4.0, 4.0, 0.0), C.material("Grey", (0.5, 0.5, 0.5)))
    for kind, row in ROWS.items():
        for i, r in enumerate(ROUGHNESS):
            x = (i - 2) * SPACING + row["dx"] - 0.2
            bpy.ops.mesh.primitive_uv_sphere_add(radius=RADIUS, segments=64, ring_count=32,
                                                 location=(x, row["y"], RADIUS))
            ob = bpy.context.object
            ob.name = sphere_name(kind, r)
            ob.data.shade_smooth()
            ob.data.materials.append(principled(ob.name, row["color"], r, row["metallic"]))
    if light == "SPOT":
        C.light("SPOT", (-1.0, -3.0, 2.6), 500.0, target=(0.0, 0.4, 0.0),
                spot_size=math.radians(90), spot_blend=0.15, shadow_soft_size=0.1)
    else:
        C.light("AREA", (0.9, -2.6, 2.4), 250.0, target=(0.0, 0.4, 0.0), shape="SQUARE",
                size=1.0)
    C.camera((0.0, -3.0, 2.9), (0.1, 0.4, 0.25), lens=30.0)


def sphere_masks(sc=None) -> dict:
    """{(kind, roughness): the pixels whose centre sees that sphere, less a 1 px rim}."""
    from .. import metrics, reference  # reference imports the scenes: import it late
    ids, names = reference.object_ids(sc)
    return {(kind, r): metrics.erode(ids == names.index(sphere_name(kind, r)), 1)
            for kind in ROWS for r in ROUGHNESS if sphere_name(kind, r) in names}
