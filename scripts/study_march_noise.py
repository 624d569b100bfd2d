"""The noise the voxel occlusion's marched samples leave in the bounce (issue 14): the
indirect-only frame minus the mean of K frames that differ only in the marches' random
choices (MARCH_SEED), so the gather's own error cancels and what is left is the visible
share's noise, the smoke-like blotches seen at 4x exposure.

    .venv/bin/python scripts/study_march_noise.py [--scene point_room] [--size 320x240]
        [--k 12] [--variant "name: DEFINE=1,OTHER=2"]...

Prints, per variant, the noise's RMS over the mean indirect light (all pixels lit by the
bounce) and its structure at two scales (the residual's std after a Gaussian of 2 px and
of 8 px: fine grain vs blotches), and writes out/study_march_noise/<scene>-<variant>.png:
the indirect light at 4x | the noise x 8 around mid-grey.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.devkit import blender  # noqa: E402

blender.use_private_user_resources()  # before bpy is imported
import bpy  # noqa: E402
import numpy as np  # noqa: E402

from rsm_engine.render import Settings, indirect  # noqa: E402
from rsm_engine.render.png import write_png  # noqa: E402
from rsm_engine.render.renderer import Renderer  # noqa: E402
from tests.devkit import bounce as B  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import scenes  # noqa: E402

OUT = ROOT / "out" / "study_march_noise"


def extract(name, size):
    import importlib
    scenes.build(name, 128)
    sc = bpy.context.scene
    sc.render.resolution_x, sc.render.resolution_y = size
    addon = blender.enable_addon()
    ex = importlib.import_module(addon.__name__ + ".rsm_engine.blender.extract")
    return ex.extract_scene(bpy.context.evaluated_depsgraph_get(), sc.camera, *size)[0]


def indirect_only(renderer, scene, size, defines, settings):
    indirect.STUDY_DEFINES.clear()
    indirect.STUDY_DEFINES.update(defines)
    out = []
    for strength in (1.0, 0.0):
        s = Settings(resolution=size, passes=("Combined",), indirect_strength=strength,
                     **settings)
        out.append(renderer.render(scene, s).passes["Combined"][..., :3].astype(np.float64))
    indirect.STUDY_DEFINES.clear()
    return out[0] - out[1]


def blur(y, sigma):
    return B.masked_gaussian(y, np.ones_like(y, bool), sigma)


def parse_variant(text):
    name, _, rest = text.partition(":")
    defines, settings = {}, {}
    for item in filter(None, (p.strip() for p in rest.split(","))):
        key, _, value = item.partition("=")
        if key.startswith("s."):
            settings[key[2:]] = eval(value)
        else:
            defines[key] = value or 1
    return name.strip(), defines, settings


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default="point_room")
    ap.add_argument("--size", default="320x240")
    ap.add_argument("--k", type=int, default=12)
    ap.add_argument("--variant", action="append", default=None)
    a = ap.parse_args(argv)
    size = tuple(int(v) for v in a.size.split("x"))
    OUT.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    scene = extract(a.scene, size)
    for text in a.variant or ["default:"]:
        name, defines, settings = parse_variant(text)
        frames = [indirect_only(renderer, scene, size, dict(defines, MARCH_SEED=k), settings)
                  for k in range(a.k)]
        mean = np.mean(frames, axis=0)
        noise = B.luminance(frames[0]) - B.luminance(mean)
        lit = B.luminance(mean) > 1e-4 * B.luminance(mean).max()
        m = B.luminance(mean)[lit].mean()
        rms = np.sqrt((noise[lit] ** 2).mean()) * np.sqrt(a.k / (a.k - 1)) / m
        coarse = blur(noise, 8.0)
        fine = noise - blur(noise, 2.0)
        print(f"{a.scene} {a.size} {name}: march noise {rms:.4f} of the mean; "
              f"blotches (8 px) {np.sqrt((coarse[lit] ** 2).mean()) / m:.4f}, "
              f"grain (<2 px) {np.sqrt((fine[lit] ** 2).mean()) / m:.4f}", flush=True)
        exposure = M.display_exposure(mean)
        tile = M.to_srgb8(frames[0], exposure)
        gain = 0.5 / m
        grey = np.clip(0.5 + 8.0 * gain * noise, 0, 1)
        nt = (np.repeat(grey[..., None], 3, 2) * 255).astype(np.uint8)
        gap = np.zeros((size[1], 4, 3), np.uint8)
        write_png(OUT / f"{a.scene}-{name}.png", np.concatenate([tile, gap, nt], axis=1))
    renderer.release()


if __name__ == "__main__":
    main()
