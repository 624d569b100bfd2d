"""Structure of the bounce (issue 14) on the core scenes lit only by the bounce
(tests/devkit/bounce_scenes.py): the residual after the smooth trend over the mean, as
tests/core/test_bounce_structure.py checks at 320x240 and on 1080p's grid, here at any size
(1920x1080 itself takes a minute or two on llvmpipe), per variant of the settings.

    .venv/bin/python scripts/study_structure.py [--sizes 320x240,1920x1080]
        [--variant "screen: occlusion_method='SCREEN'"]

Writes out/study_structure/<scene>-<size>-<variant>.png: the indirect light scaled so the
surface's mean is 0.45, sRGB.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


from rsm_engine.render import Settings  # noqa: E402
from rsm_engine.render.png import write_png  # noqa: E402
from rsm_engine.render.renderer import Renderer  # noqa: E402
from tests.devkit import bounce as B  # noqa: E402
from tests.devkit import bounce_scenes as BS  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402

OUT = ROOT / "out" / "study_structure"


def measure(renderer, name, size, settings):
    scene, mask_fn = BS.SCENES[name](size)
    result = renderer.render(scene, Settings(resolution=size, passes=(
        "Indirect", "Depth", "Normal"), **settings))
    ind = result.passes["Indirect"]
    p = BS.world_positions(scene, result.passes["Depth"][..., 0], size)
    mask = mask_fn(p, result.passes["Normal"])
    return B.structure(ind, mask), ind, B.luminance(ind)[mask].mean(), result.timings


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="320x240,1920x1080")
    ap.add_argument("--scenes", default=",".join(BS.SCENES))
    ap.add_argument("--variant", action="append", default=[])
    a = ap.parse_args(argv)
    variants = [("defaults", {})]
    for text in a.variant:
        label, _, body = text.partition(":")
        variants.append((label.strip(), eval(f"dict({body})", {})))
    OUT.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    print("| scene | size | variant | structure | mean | Indirect ms |")
    print("|---|---|---|---:|---:|---:|")
    for size in (tuple(int(v) for v in s.split("x")) for s in a.sizes.split(",")):
        for name in a.scenes.split(","):
            for label, settings in variants:
                s, ind, mean, timings = measure(renderer, name, size, settings)
                print(f"| {name} | {size[0]}x{size[1]} | {label} | {s:.4f} | {mean:.4f} | "
                      f"{timings.get('Indirect', 0) * 1000:.0f} |", flush=True)
                write_png(OUT / f"{name}-{size[0]}x{size[1]}-{label}.png",
                          M.to_srgb8(ind * (0.45 / max(mean, 1e-9))))
    renderer.release()


if __name__ == "__main__":
    main()
