"""Render the fidelity scenes through F12 with every pass and compare them bit for bit with
frames saved earlier: proof that a refactor changed no pixel.

    .venv/bin/python scripts/check_identical.py save /tmp/frames      # before the change
    .venv/bin/python scripts/check_identical.py compare /tmp/frames   # after it

Each scene renders in a few variants (defaults; anti-aliasing 2 with every pass and both
debug passes; a full-resolution gather; sharp unblurred shadows). Frames are only comparable
on the same machine and driver: a GPU or another Mesa may round differently.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.devkit import blender  # noqa: E402

blender.use_private_user_resources()  # before bpy is imported
import bpy  # noqa: E402

from tests.devkit import scenes  # noqa: E402

RES = 128

VARIANTS = {
    "default": {},
    "aa2_all_passes": dict(antialiasing=2, debug_rsm=True, debug_interpolation=True),
    "full_gather": dict(indirect_downscale=1),
    "sharp": dict(soft_shadows=False, blur_radius=0.0),
}


def render_variant(scene_name, variant, tmp):
    scenes.build(scene_name, RES)
    sc = bpy.context.scene
    sc.render.engine = "RSM_VSM"
    s = sc.rsm_vsm
    s.initialized = True
    for key, value in VARIANTS[variant].items():
        setattr(s, key, value)
    if variant == "aa2_all_passes":
        for layer in sc.view_layers:
            layer.use_pass_z = layer.use_pass_normal = True
            ours = layer.rsm_vsm
            ours.use_pass_direct = ours.use_pass_indirect = ours.use_pass_shadow = True
    return blender.render_exr(sc, Path(tmp) / f"{scene_name}-{variant}.exr")


def frames(wanted=lambda name: True):
    blender.enable_addon()
    with tempfile.TemporaryDirectory() as tmp:
        for scene_name in scenes.SCENES:
            for variant in VARIANTS:
                name = f"{scene_name}-{variant}"
                if wanted(name):
                    yield name, render_variant(scene_name, variant, tmp)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("mode", choices=("save", "compare"))
    p.add_argument("folder", type=Path)
    args = p.parse_args(argv)
    args.folder.mkdir(parents=True, exist_ok=True)
    different = 0
    # compare: only the frames saved (scenes added since are not rendered)
    saved_frame = lambda name: args.mode == "save" or (args.folder / f"{name}.npz").exists()  # noqa: E731
    for name, channels in frames(saved_frame):
        path = args.folder / f"{name}.npz"
        if args.mode == "save":
            np.savez_compressed(path, **channels)
            print(f"saved {name}: {', '.join(sorted(channels))}")
            continue
        if not path.exists():  # a scene added to the suite since the frames were saved
            print(f"NEW {name}: no saved frame to compare with")
            continue
        saved = dict(np.load(path))
        if sorted(saved) != sorted(channels):
            print(f"DIFFERENT {name}: channels {sorted(saved)} -> {sorted(channels)}")
            different += 1
            continue
        changed = [c for c in saved if not np.array_equal(saved[c], channels[c], equal_nan=True)]
        for c in changed:
            print(f"DIFFERENT {name} {c}: max |diff| "
                  f"{np.nanmax(np.abs(saved[c] - channels[c])):.3g}")
        different += bool(changed)
        if not changed:
            print(f"identical {name}")
    if args.mode == "compare":
        print(f"{different} frame(s) differ" if different else "all frames identical")
    return 1 if different else 0


if __name__ == "__main__":
    sys.exit(main())
