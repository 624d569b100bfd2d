"""The bounce's passes side by side with the passes as they were before issue 14, in one run
(scripts/bench.py calls it; also standalone, no Blender needed):

    .venv/bin/python scripts/bench_indirect.py [--size 1920x1080] [--repeat 3]

Scenes (numpy, rendered by the core): the demo Cornell box (spot), the halo room (a point
light's cube map, boxes on the floor: tests/devkit/bounce_scenes.py), the sun room. "before"
is the core with issue 14's changes switched back: screen-space occlusion, the shift from
one linear form, 3 of 4 grid samples enough to interpolate, sin and cos per local sample
(indirect.STUDY_DEFINES; rendering the demo box so was bit-identical to the commit before
them; the interpolation's knots on the samples, the bounce's albedo and the bounce map's
split layers of 2026-12-24 are not switched back: they change the frame, not these stages'
work), no raised counts for small frames, and the clamped cosine of a cluster's mean
normal (CLAMPED_COSINE, with light_maps.NORMAL_SPREAD off: no normal spread), the near
field's on-axis disc form and the listed pixels' box window (ON_AXIS_DISC, BOX_LIST: "now,
on-axis disc, box list" is today's core with only those two back; "now, one-sided disc"
today's near field without its gain side and plane cap, ONE_SIDED_DISC), and the denoise blind
to normals (NORMAL_BLIND: "now, denoise blind to normals" today's core without its taps'
normal weights), and without the contact test on screen (NO_CONTACT: indirect.SCREEN_CONTACT
off, "now, no contact test"; indirect.CONTACT_ON_GRID off, "now, contact test at the
listed pixels only", as until 2026-12-24 day 4), the march letting grazes of the grid's
rounding through (the study switch VOXEL_GRAZES: "now, grazes pass"), the voxels' reach
before it was centred on the surfaces (voxels.INWARD 0, indirect.VOXEL_PUSH 1: "now, voxels'
reach as before");
"now, majority layer on the 512 level" takes the layer of most flux in every several-layer
cluster of the bounce map (light_maps.LAYER_CHANCE without "rsm_local": the reduce's cost of
the chance; "Light maps" is that stage, all lights); "now, spread where two surfaces apart"
keeps the normals' spread of a cluster whose mean lies in front of one member and behind
another as any other's (light_maps.SPREAD_BEHIND 1, as before 2026-12-24 day 5); "now,
texels without their coverage" the light's map without its multisample draw and resolve
(light_maps.RSM_COVERAGE 0, as before 2026-12-24 day 6: the "Light maps" column). "now, list's 3x3 on every frame" runs
the listed pixels' 3x3 fit (indirect.LIST_NARROW, on small frames only) on every frame, an
upper bound of its cost. "now, light tree" is the
study switch light_tree.ENABLED on, "now, uniform global samples" off_plane.ENABLED off (the
global samples off the dominant plane, which the bench's rooms do not use: their plane holds
under off_plane.MIN_SHARE of the lit cells),
"now, off the plane in rooms too" MIN_SHARE 0 ("global level": their reads from the global
level, off_plane.FINE off; "marches / 4": their march groups 4 times as long,
off_plane.MARCH_STRIDE 4). "now, old mask
and taps": the interpolation's same-surface cosine 0.9 and the denoise's taps' 0.995 / 0.95
(before the small curved receivers' change: more pixels listed on curved objects). "before"
also skips the off-plane classing pass (off_plane.ENABLED off: it came with issue 14; until
2026-12-24 day 3 "before" ran it, 5-10 ms a light). The voxel gather's bookkeeping as it
was until day 3 (the frames bit for bit the same): "now, group test per sample" the group's
close tested in every sample's body (MARCH_PER_SAMPLE), "now, lockstep marches" every group
marched, with or without light (MARCH_LOCKSTEP), "now, per sample, lockstep" both, "now,
screen test kept" the screen-space test compiled into the voxel gather, never taken
(SCREEN_TEST_KEPT), "now, as on day 2" all three back. Variants are rendered round-robin,
each once
to warm up (shader compiles, the voxel grid), so a change of the shared host's load hits
all alike; a timed frame that made some target anew (after a variant of other target sizes
or formats: "before" and the variant after it) is rendered again and that one counts; the
table shows each stage's fastest run in ms (the voxel grid is built in the warm-up frame
and kept: its build is shown separately) and the bounce's stages (Interpolation + Indirect
+ Denoise) against before's.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rsm_engine.render import Settings  # noqa: E402
from rsm_engine.render import (indirect, light_maps, light_tree, off_plane,  # noqa: E402
                              sample_gather, voxels)
from rsm_engine.render.demo_scene import cornell_box  # noqa: E402
from rsm_engine.render.renderer import Renderer  # noqa: E402
from tests.devkit import bounce_scenes  # noqa: E402

BEFORE = dict(THREE_VALID=1, ONE_FORM_SHIFT=1, LEGACY_TRIG=1, CLAMPED_COSINE=1, ON_AXIS_DISC=1,
              BOX_LIST=1, NORMAL_BLIND=1, OFF_PLANE_OFF=1, NO_SAMPLE_GATHER=1, ONE_LAYER=1,
              NEAR_BLOCK_OFF=1)
BOUNCE_STAGES = ("Interpolation", "Indirect", "Denoise")
SCENES = {"cornell": cornell_box, "halo_room": lambda size: bounce_scenes.halo_room(size)[0],
          "sun_room": lambda size: bounce_scenes.sun_room(size)[0]}
VARIANTS = {  # name: (Settings fields, indirect.frag / interpolation_mask.frag defines)
    "before": (dict(occlusion_method="SCREEN", small_frame_boost=False), BEFORE),
    "now (voxels)": ({}, {}),
    "now, light tree": ({}, dict(TREE_ON=1)),
    "now, uniform global samples": ({}, dict(OFF_PLANE_OFF=1)),
    "now, off the plane in rooms too": ({}, dict(OFF_PLANE_ANY=1)),
    "now, off the plane in rooms too, global level": ({}, dict(OFF_PLANE_ANY=1,
                                                               OFF_PLANE_COARSE=1)),
    "now, off the plane in rooms too, marches / 4": ({}, dict(OFF_PLANE_ANY=1,
                                                              OFF_PLANE_MARCH_STRIDE=4)),
    "now, old mask and taps": ({}, dict(INTERPOLATION_COS=0.9, TAP_COS_FULL=0.995,
                                        TAP_COS_NONE=0.95)),
    "now, denoise blind to normals": ({}, dict(NORMAL_BLIND=1)),
    "now, no contact test": ({}, dict(NO_CONTACT=1)),
    "now, film samples without their own gather": ({}, dict(NO_SAMPLE_GATHER=1)),
    "now, contact test at the listed pixels only": ({}, dict(CONTACT_LISTED_ONLY=1)),
    "now, no normal spread": ({}, dict(CLAMPED_COSINE=1)),
    "now, on-axis disc, box list": ({}, dict(ON_AXIS_DISC=1, BOX_LIST=1)),
    "now, one-sided disc": ({}, dict(ONE_SIDED_DISC=1)),
    "now, one layer a cluster, no near block": ({}, dict(ONE_LAYER=1, NEAR_BLOCK_OFF=1)),
    "now, both layers read by every sample": ({}, dict(OTHER_EVERYWHERE=1)),
    "now, grazes pass": ({}, dict(VOXEL_GRAZES=1)),
    "now, lockstep marches": ({}, dict(MARCH_LOCKSTEP=1)),
    "now, group test per sample": ({}, dict(MARCH_PER_SAMPLE=1)),
    "now, per sample, lockstep": ({}, dict(MARCH_PER_SAMPLE=1, MARCH_LOCKSTEP=1)),
    "now, screen test kept": ({}, dict(SCREEN_TEST_KEPT=1)),
    "now, as on day 2": ({}, dict(MARCH_PER_SAMPLE=1, MARCH_LOCKSTEP=1, SCREEN_TEST_KEPT=1)),
    "now, list's 3x3 on every frame": ({}, dict(LIST_NARROW_ANY=1)),
    "now, voxels' reach as before": ({}, dict(OLD_REACH=1)),
    "now, majority layer on the 512 level": ({}, dict(MAJORITY_LOCAL=1)),
    "now, spread where two surfaces apart": ({}, dict(SPREAD_BEHIND_OFF=1)),
    "now, texels without their coverage": ({}, dict(COVERAGE_OFF=1)),
    "now, screen space": (dict(occlusion_method="SCREEN"), {}),
    "now, no occlusion": (dict(indirect_occlusion=False), {}),
}


def render(renderer, scene, size, settings, defines):
    indirect.STUDY_DEFINES.clear()
    indirect.STUDY_DEFINES.update(defines)
    spread = light_maps.NORMAL_SPREAD
    if "CLAMPED_COSINE" in defines:
        light_maps.NORMAL_SPREAD = ()
    tree = light_tree.ENABLED
    light_tree.ENABLED = "TREE_ON" in defines or tree
    contact = indirect.SCREEN_CONTACT
    indirect.SCREEN_CONTACT = contact and "NO_CONTACT" not in defines
    on_grid = indirect.CONTACT_ON_GRID
    indirect.CONTACT_ON_GRID = on_grid and "CONTACT_LISTED_ONLY" not in defines
    reach = voxels.INWARD, indirect.VOXEL_PUSH
    if "OLD_REACH" in defines:
        voxels.INWARD, indirect.VOXEL_PUSH = 0.0, 1.0
    plane, share = off_plane.ENABLED, off_plane.MIN_SHARE
    off_plane.ENABLED = plane and "OFF_PLANE_OFF" not in defines
    off_plane.MIN_SHARE = 0.0 if "OFF_PLANE_ANY" in defines else share
    rows = indirect.LIST_NARROW_ROWS, indirect.LIST_NARROW_PIXEL_ROWS
    if "LIST_NARROW_ANY" in defines:
        indirect.LIST_NARROW_ROWS = indirect.LIST_NARROW_PIXEL_ROWS = 1 << 30
    own = sample_gather.ENABLED
    sample_gather.ENABLED = own and "NO_SAMPLE_GATHER" not in defines
    chance = light_maps.LAYER_CHANCE
    if "MAJORITY_LOCAL" in defines:
        light_maps.LAYER_CHANCE = tuple(v for v in chance if v != "rsm_local")
    behind = light_maps.SPREAD_BEHIND
    if "SPREAD_BEHIND_OFF" in defines:
        light_maps.SPREAD_BEHIND = 1.0
    coverage = light_maps.RSM_COVERAGE
    if "COVERAGE_OFF" in defines:
        light_maps.RSM_COVERAGE = 0
    both, each = light_maps.BOTH_LAYERS, light_maps.OTHER_EACH_SAMPLE
    block = indirect.NEAR_BLOCK
    if "ONE_LAYER" in defines:
        light_maps.BOTH_LAYERS = ()
    if "NEAR_BLOCK_OFF" in defines:
        indirect.NEAR_BLOCK = 0
    if "OTHER_EVERYWHERE" in defines:
        light_maps.OTHER_EACH_SAMPLE = True
    try:
        return renderer.render(scene, Settings(resolution=size, passes=("Combined",),
                                               **settings))
    finally:
        indirect.STUDY_DEFINES.clear()
        light_maps.NORMAL_SPREAD = spread
        light_tree.ENABLED = tree
        indirect.SCREEN_CONTACT = contact
        indirect.CONTACT_ON_GRID = on_grid
        off_plane.ENABLED, off_plane.MIN_SHARE = plane, share
        indirect.LIST_NARROW_ROWS, indirect.LIST_NARROW_PIXEL_ROWS = rows
        voxels.INWARD, indirect.VOXEL_PUSH = reach
        sample_gather.ENABLED = own
        light_maps.LAYER_CHANCE = chance
        light_maps.SPREAD_BEHIND = behind
        light_maps.RSM_COVERAGE = coverage
        light_maps.BOTH_LAYERS, light_maps.OTHER_EACH_SAMPLE = both, each
        indirect.NEAR_BLOCK = block


def settled(renderer, scene, size, settings, defines):
    """A frame's timings from a frame that made none of the renderer's targets anew: one
    after a variant whose targets differ in size or format ("before": the screen-space
    occlusion's one-attachment accumulators, its list of another length) makes them again
    and writes them first, which read 30-50 ms high in the next variant's Interpolation and
    Denoise at 1080p (the "now" row, always after "before"), so it is rendered again."""
    for _ in range(3):
        held = {name: id(target) for name, target in renderer.held_targets.items()}
        timings = render(renderer, scene, size, settings, defines).timings
        if all(held.get(name) == id(target) for name, target in renderer.held_targets.items()):
            break
    return timings


def bench_scene(renderer, name, size, repeat, variants=VARIANTS):
    """Fastest time per stage and variant, and the voxel grid's build (in the warm-up
    frame: a new scene's casters)."""
    scene = SCENES[name](size)
    best, build = {v: {} for v in variants}, 0.0
    for rep in range(repeat + 1):
        for variant, (settings, defines) in variants.items():
            if rep == 0:
                timings = render(renderer, scene, size, settings, defines).timings
            else:
                timings = settled(renderer, scene, size, settings, defines)
            if rep == 0:
                build = max(build, timings.get("Voxels", 0.0))
                continue
            for stage, seconds in timings.items():
                best[variant][stage] = min(best[variant].get(stage, 1e9), seconds)
    return best, build


def table(name, size, best, build, memory):
    head = ["variant", *BOUNCE_STAGES, "Voxels (kept)", "Light maps", "bounce ms",
            "bounce / before", "frame ms"]
    lines = [f"**{name}**, {size[0]}x{size[1]}: the voxel grid built in {build * 1000:.0f} ms "
             f"in the first frame ({memory / 2**20:.1f} MB), kept in later ones", "",
             "| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    base = sum(best["before"].get(s, 0.0) for s in BOUNCE_STAGES)
    for variant, stages in best.items():
        bounce = sum(stages.get(s, 0.0) for s in BOUNCE_STAGES)
        cells = [f"{stages.get(s, 0.0) * 1000:.0f}" for s in BOUNCE_STAGES]
        maps = sum(t for s, t in stages.items() if s.startswith("Light maps"))
        cells += [f"{stages.get('Voxels', 0.0) * 1000:.0f}", f"{maps * 1000:.0f}",
                  f"{bounce * 1000:.0f}",
                  f"{bounce / base:.2f}", f"{sum(stages.values()) * 1000:.0f}"]
        lines.append(f"| {variant} | " + " | ".join(cells) + " |")
    return lines


def bench_indirect(size=(1920, 1080), repeat=3, names=tuple(SCENES), out=print,
                   variants=tuple(VARIANTS)):
    renderer = Renderer()
    info = renderer.gl_info()
    out(f"GL: {info['renderer']}; fastest of {repeat} runs after a warm-up, round-robin.")
    out("")
    for name in names:
        start = time.perf_counter()
        picked = {v: VARIANTS[v] for v in VARIANTS if v in variants or v == "before"}
        best, build = bench_scene(renderer, name, size, repeat, picked)
        memory = renderer.voxels.grid.nbytes if renderer.voxels.grid is not None else 0
        for line in table(name, size, best, build, memory):
            out(line)
        out("")
        print(f"  {name}: {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    renderer.release()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenes", default=",".join(SCENES))
    ap.add_argument("--variants", default="|".join(VARIANTS),
                    help="the variants to run, separated by '|' (before always runs)")
    a = ap.parse_args(argv)
    size = tuple(int(v) for v in a.size.split("x"))
    unknown = set(a.variants.split("|")) - set(VARIANTS)
    if unknown:
        ap.error(f"unknown variants {sorted(unknown)}; choose from {list(VARIANTS)}")
    bench_indirect(size, a.repeat, a.scenes.split(","), variants=a.variants.split("|"))


if __name__ == "__main__":
    main()
