#!/usr/bin/env python3
"""What the Principled lobes cost per pass on a real frame: the demo Cornell box at 1080p with
its Lambertian materials (SPECULAR compiled out), with Blender's default Principled values
(Specular IOR Level 0.5, roughness 0.5: SPECULAR), and with a metal and a coat among them
(METAL_TINT, COAT), under a spot and under a 0.5 m square area light. The variants alternate
in one process; the table is the median per stage in ms and the frame's ratio to the
Lambertian frame under the same light (for textured_emission, textured_bump: to the
textured frame).

    .venv/bin/python scripts/bench_specular.py [--size 1920x1080] [--repeat 5]
        [--root TREE] [--variants lambert,principled,metal_coat] [--lights SPOT,AREA]
        (variants also: textured, textured_emission, textured_bump)

--root imports rsm_engine from another checkout (for instance `git archive main` unpacked):
run it with --variants lambert to time the same Lambertian frame on that tree, alternating
processes with this one, since timings on a shared machine drift.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

STAGE_GROUPS = ("Geometry", "G-buffer", "Interpolation", "Light maps", "Blur", "Direct",
                "Indirect", "Denoise", "Composite", "Readback")


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1])
    ap.add_argument("--variants", default="lambert,principled,metal_coat")
    ap.add_argument("--lights", default="SPOT,AREA")
    return ap.parse_args(argv)


def textured(scene, bump, emission):
    """The demo scene with planar UVs (1 m a tile) and a numpy 256^2 base colour image on
    every material; with ``bump`` a height image through a Bump node on every material
    (BUMP), with ``emission`` an emission image (strength 2) on the second (EMISSION_MAP)."""
    from rsm_engine.render.scene import ImageTexture
    j, i = np.mgrid[0:256, 0:256] / 256.0
    wave = 0.5 + 0.5 * np.sin(2 * np.pi * 4 * i) * np.sin(2 * np.pi * 4 * j)
    base = ImageTexture("Base", (np.stack([wave, 1 - wave, 0.5 * wave], 2) * 255).astype(
        np.uint8), srgb=True)
    height = ImageTexture("Height", (np.repeat(wave[..., None], 3, 2) * 255).astype(np.uint8))
    meshes = [replace(m, uvs=m.positions[:, [0, 2]] + m.positions[:, 1:2]) for m in scene.meshes]
    materials = []
    for k, m in enumerate(scene.materials):
        extra = dict(bump_texture=height, bump_distance=0.02) if bump else {}
        if emission and k == 1:
            extra.update(emission_texture=base, emission_color=(0.5, 0.5, 0.5),
                         emission_strength=2.0)
        materials.append(replace(m, base_color_texture=base, **extra))
    return replace(scene, meshes=meshes, materials=materials)


def with_variant(scene, variant):
    """The demo scene's materials as Lambert, default Principled, or with a metal and a coat;
    or textured (textured()), with bump and emission images too."""
    if variant == "lambert":
        return scene
    if variant.startswith("textured"):
        return textured(scene, "bump" in variant, "emission" in variant)
    materials = []
    for i, m in enumerate(scene.materials):
        m = replace(m, specular_ior_level=0.5, roughness=0.5)
        if variant == "metal_coat" and i % 3 == 1:
            m = replace(m, metallic=1.0, roughness=0.3, specular_tint=(1.0, 0.9, 0.8))
        if variant == "metal_coat" and i % 3 == 2:
            m = replace(m, coat_weight=1.0, coat_roughness=0.1)
        materials.append(m)
    return replace(scene, materials=materials)


def with_light(scene, kind, Light):
    if kind == "SPOT":
        return scene
    spot = scene.lights[0]
    try:  # this tree's Light knows the area light's shape and size
        light = Light("AREA", spot.matrix, power=40.0, area=0.25, shape="SQUARE",
                      size=(0.5, 0.5), name="Area")
    except TypeError:  # an older tree's: a cosine emitter at its centre
        light = Light("AREA", spot.matrix, power=40.0, area=0.25, name="Area")
    return replace(scene, lights=[light])


def grouped(timings):
    out = dict.fromkeys(STAGE_GROUPS, 0.0)
    for name, seconds in timings.items():
        group = name.split(":")[0]
        out[group] = out.get(group, 0.0) + seconds
    return out


def main(argv=None):
    args = parse_args(argv)
    sys.path.insert(0, str(args.root))
    from rsm_engine.render import Settings
    from rsm_engine.render.demo_scene import cornell_box
    from rsm_engine.render.renderer import Renderer
    from rsm_engine.render.scene import Light

    w, h = (int(v) for v in args.size.split("x"))
    renderer = Renderer()
    info = renderer.gl_info()
    print(f"# {args.root}: GL {info['renderer']}, {w}x{h}, median of {args.repeat}")
    settings = Settings(resolution=(w, h))
    cases = {}
    for kind in args.lights.split(","):
        for variant in args.variants.split(","):
            scene = with_light(with_variant(cornell_box((w, h), "SPOT"), variant), kind, Light)
            renderer.render(scene, settings)  # compiles, allocates
            cases[(kind, variant)] = (scene, [], [])
    for _ in range(args.repeat):  # round robin, so drift hits every case alike
        for scene, runs, totals in cases.values():
            start = time.perf_counter()
            runs.append(grouped(renderer.render(scene, settings).timings))
            totals.append(time.perf_counter() - start)
    names = list(STAGE_GROUPS) + sorted({k for _, runs, _ in cases.values() for r in runs
                                         for k in r} - set(STAGE_GROUPS))  # the film's
    stages = [s for s in names if any(r.get(s) for _, runs, _ in cases.values() for r in runs)]
    print("| light | materials | " + " | ".join(stages) + " | frame ms | ratio |")
    print("|---|---|" + "---:|" * (len(stages) + 2))
    for (kind, variant), (_, runs, totals) in cases.items():
        frame = statistics.median(totals)
        base = cases.get((kind, "textured" if variant.startswith("textured_") else "lambert"))
        ratio = frame / statistics.median(base[2]) if base else float("nan")
        cells = [f"{statistics.median(r.get(s, 0.0) for r in runs) * 1000:.0f}"
                 for s in stages]
        print(f"| {kind} | {variant} | " + " | ".join(cells)
              + f" | {frame * 1000:.0f} | {ratio:.3f} |", flush=True)
    renderer.release()


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
