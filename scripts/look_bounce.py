"""Pictures of the bounce, indirect only at 4x exposure, ours next to Cycles', at several
frame sizes (issue 14: look for stripes, blotches, staircases and halos):

    .venv/bin/python scripts/look_bounce.py [--scenes cornell_spot,sun_room,point_room]
        [--sizes 320x240,960x540,1920x1080] [--spp 256] [--crop 320] [--out DIR]

Ours: the fidelity scene built with bpy, extracted by the bridge and rendered by the core
with default settings, strength 1 minus strength 0. Cycles: one-bounce minus direct-only at
--spp samples a pixel with OpenImageDenoise on both (a converged reference at 1080p would
take hours on 2 cores; the denoiser leaves its own smooth blotches, so judge fine structure
on our side only where Cycles' is flat), cached in --out (out/look_bounce/). Writes, per
scene and size, <scene>-<size>.png (ours | Cycles, side by side) and, for frames wider than
--crop, <scene>-<size>-crop.png: a --crop wide piece of the middle at 2x.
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

from rsm_engine.render import Settings  # noqa: E402
from rsm_engine.render.png import write_png  # noqa: E402
from rsm_engine.render.renderer import Renderer  # noqa: E402
from tests.devkit import bounce as B  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402

OUT = ROOT / "out" / "look_bounce"


def build(name, size):
    scenes.build(name, 128)
    sc = bpy.context.scene
    sc.render.resolution_x, sc.render.resolution_y = size
    return sc


def cycles(out, name, size, kind, spp):
    """Cycles at spp with OIDN, cached as EXR under out."""
    path = out / f"cycles-{name}-{size[0]}x{size[1]}-{kind}-{spp}.exr"
    if path.exists():
        return R.read_exr(path)
    sc = build(name, size)
    R.configure_cycles(sc, kind, samples=spp, seed=1, denoise=True)
    px, seconds = R.render_to_array(sc, keep=path)
    print(f"  Cycles {kind} {size[0]}x{size[1]} {spp} spp: {seconds:.0f} s", flush=True)
    return px


def ours(renderer, name, size):
    import importlib
    sc = build(name, size)
    addon = blender.enable_addon()
    extract = importlib.import_module(addon.__name__ + ".rsm_engine.blender.extract")
    scene, _ = extract.extract_scene(bpy.context.evaluated_depsgraph_get(), sc.camera, *size)
    out = []
    for strength in (1.0, 0.0):
        result = renderer.render(scene, Settings(resolution=size, passes=("Combined",),
                                                 indirect_strength=strength))
        out.append(result.passes["Combined"][..., :3].astype(np.float64))
    return out[0] - out[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default="cornell_spot,sun_room,point_room")
    ap.add_argument("--sizes", default="320x240,960x540,1920x1080")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--crop", type=int, default=320)
    ap.add_argument("--out", type=Path, default=OUT, help="folder of the pictures and cache")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    for name in a.scenes.split(","):
        for size in (tuple(int(v) for v in s.split("x")) for s in a.sizes.split(",")):
            on = cycles(a.out, name, size, "onebounce", a.spp)
            ref = on - cycles(a.out, name, size, "direct", a.spp)
            ind = ours(renderer, name, size)
            exposure = B.indirect_exposure(on)
            tiles = [M.to_srgb8(ind, exposure), M.to_srgb8(ref, exposure)]
            gap = np.zeros((size[1], 4, 3), np.uint8)
            stem = f"{name}-{size[0]}x{size[1]}"
            write_png(a.out / f"{stem}.png", np.concatenate([tiles[0], gap, tiles[1]], axis=1))
            if size[0] > a.crop:
                x0, y0 = (size[0] - a.crop) // 2, (size[1] - a.crop * 3 // 4) // 2
                crop = [t[y0:y0 + a.crop * 3 // 4, x0:x0 + a.crop].repeat(2, 0).repeat(2, 1)
                        for t in tiles]
                gap = np.zeros((crop[0].shape[0], 4, 3), np.uint8)
                write_png(a.out / f"{stem}-crop.png", np.concatenate([crop[0], gap, crop[1]], 1))
            print(f"{stem}: indirect rRMSE {M.rrmse(ind, ref):.4f} against Cycles "
                  f"{a.spp} spp + OIDN, mean {ind.mean() / ref.mean():.3f}", flush=True)
    renderer.release()


if __name__ == "__main__":
    main()
