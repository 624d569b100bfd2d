#!/usr/bin/env python3
"""Issue 15's sphere rows (tests/devkit/scenes/spheres.py) through our engine next to Cycles,
direct light only: prints the frame's and each sphere's rRMSE and highlight peak, writes PNG
strips Cycles | ours | |ours - Cycles| x 4, at 3x, at the scene's exposure and 2 stops
darker (the highlights).

    .venv/bin/python scripts/spheres_picture.py [--film point|box] [--out out/spheres]

--film point: both point-sampled (the `direct` reference, our Anti-Aliasing 1); box: Cycles'
1 px box filter against our Anti-Aliasing 4.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.devkit import blender  # noqa: E402

blender.use_private_user_resources()  # before bpy is imported
import bpy  # noqa: E402

from rsm_engine.render.png import write_png  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402
from tests.devkit.scenes import spheres  # noqa: E402

FILMS = {"point": ("direct", 1), "box": ("direct_box", 4)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--film", choices=FILMS, default="point")
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--out", type=Path, default=ROOT / "out" / "spheres")
    args = ap.parse_args(argv)
    kind, aa = FILMS[args.film]
    blender.enable_addon()
    args.out.mkdir(parents=True, exist_ok=True)
    for name in ("spheres_spot", "spheres_area"):
        ref = R.reference(name, args.res, kind)
        scenes.build(name, args.res)
        sc = bpy.context.scene
        R.configure_ours(sc, indirect_strength=0.0, antialiasing=aa)
        ours, seconds = R.render_to_array(sc)
        print(f"{name} ({args.film}): frame rRMSE {M.rrmse(ours, ref):.4f}, ours {seconds:.2f} s")
        for (row, r), mask in spheres.sphere_masks(sc).items():
            (pc, vc), (po, vo) = M.highlight_peak(ref, mask), M.highlight_peak(ours, mask)
            print(f"  {row:<10} {r:.1f}: rRMSE {M.rrmse(ours, ref, mask):.4f}, peak ours/Cycles "
                  f"{vo:8.3f} / {vc:8.3f} = {vo / vc:.3f}, moved "
                  f"{max(abs(pc[0] - po[0]), abs(pc[1] - po[1]))} px")
        exposure = M.display_exposure(ref)
        for label, ev in (("", exposure), ("_dark", exposure - 2.0)):
            strip = np.concatenate([M.to_srgb8(ref, ev), M.to_srgb8(ours, ev),
                                    M.to_srgb8(np.abs(ours - ref) * 4.0, ev)], axis=1)
            path = args.out / f"{name}_{args.film}{label}.png"
            write_png(path, np.repeat(np.repeat(strip, 3, 0), 3, 1))
            print(f"  wrote {path}")


if __name__ == "__main__":
    main()
