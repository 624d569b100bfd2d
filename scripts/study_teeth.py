"""The teeth along a wall's foot on a lit floor (issue 14; docs/design.md "The teeth along a
block's base"): tests/devkit/bounce_scenes.turned_foot, a wall on a floor turned by --angle
so the foot runs obliquely across the light map's lattice. Per height band (in bounce map
texels) the mean of the bounce over the floor's light there (exact for the sun straight
down) and its spread along the foot after a smooth trend: the teeth, with the sample noise
(at 0 degrees the lattice's phase along the foot is constant: the noise alone).

    .venv/bin/python scripts/study_teeth.py [--bounce-map 128] [--angle 20] [--light sun|spot]
        [--spot-x 0.13] [--layers one|both|block] [--block 4] [--no-patches]
        [--define NAME=VALUE ...] [--set field=value ...]

--spot-x: the spot's distance in front of the wall (0: the wall edge-on to it, unseen).
--layers: light_maps.BOTH_LAYERS off (one), on with each layer its own flux everywhere
(both), or on with the other layer's difference summed over a block of texels about the
receiver's projection (block, --block texels a side; 0: none). --no-patches: indirect.NEAR_PATCHES off.
--define: indirect.frag study defines."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsm_engine.render import Settings, indirect, light_maps  # noqa: E402
from rsm_engine.render.renderer import Renderer  # noqa: E402
from tests.devkit.bounce_scenes import FOOT_SIZE, foot_teeth, turned_foot  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bounce-map", type=int, default=128)
    ap.add_argument("--angle", type=float, default=20.0)
    ap.add_argument("--light", choices=("sun", "spot"), default="sun")
    ap.add_argument("--spot-x", type=float, default=0.13)
    ap.add_argument("--layers", choices=("one", "both", "block"))
    ap.add_argument("--block", type=int, default=indirect.NEAR_BLOCK)
    ap.add_argument("--no-patches", action="store_true")
    ap.add_argument("--define", action="append", default=[])
    ap.add_argument("--set", action="append", default=[], help="an int Settings field=value")
    args = ap.parse_args()
    if args.layers:
        light_maps.BOTH_LAYERS = () if args.layers == "one" else ("rsm_local",)
        light_maps.OTHER_EACH_SAMPLE = args.layers == "both"
    indirect.NEAR_BLOCK, indirect.NEAR_PATCHES = args.block, not args.no_patches
    for d in args.define:
        k, v = d.split("=")
        indirect.STUDY_DEFINES[k] = v
    fields = dict(resolution=FOOT_SIZE, bounce_map_size=args.bounce_map)
    fields.update((k, int(v)) for k, v in (item.split("=") for item in args.set))
    scene, turn = turned_foot(args.angle, args.light, args.spot_x)
    renderer = Renderer()
    result = renderer.render(scene, Settings(**fields))
    renderer.release()
    bands = (0, 0.5, 1, 2, 4, 8)
    for (lo, hi), (n, mean, teeth) in zip(zip(bands[:-1], bands[1:]),
                                          foot_teeth(scene, turn, result, args.bounce_map,
                                                     args.light, bands)):
        print(f"{lo:3.1f}-{hi:3.1f} texels up: {n:5d} px, mean {mean:.3f}, teeth {teeth:.4f}")


if __name__ == "__main__":
    main()
