"""The bounce light against Cycles, indirect only (issue 14): per scene and variant, rRMSE
and mean of (ours at strength 1 - ours at strength 0) against (Cycles one-bounce - Cycles
direct), the mean LDR-FLIP of both at 4x the display exposure, the halo room's floor bands,
and a PNG strip per scene and variant: ours | Cycles | FLIP map, indirect only at 4x.

    .venv/bin/python scripts/study_bounce.py [--scenes cornell_spot,halo_room] [--res 128]
        [--variant "screen: occlusion_method='SCREEN'"]
        [--variant "k16: indirect.MARCH_EVERY=16, samples=800"]

A variant is a name, then comma-separated Settings fields or module constants of the core's
passes (``indirect.MARCH_EVERY=16``: study switches, set for that variant only). Scenes are
built with bpy and extracted by the bridge, then rendered by the core directly, so a variant
needs no Blender property. The point-sampled references (tests/devkit/reference.py) are
used, as our frames are point-sampled by default. Writes out/study_bounce/REPORT.md.
"""
from __future__ import annotations

import argparse
import importlib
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

OUT = ROOT / "out" / "study_bounce"


def parse_variant(text):
    """'name: a=1, indirect.B=2' -> (name, Settings fields, {(module, constant): value})."""
    name, _, body = text.partition(":")
    settings, constants = {}, {}
    for item in filter(None, (s.strip() for s in _top_level_split(body))):
        key, _, value = item.partition("=")
        key, value = key.strip(), eval(value, {})  # a literal: numbers, True, strings
        if "." in key:
            module, _, constant = key.partition(".")
            constants[module, constant] = value
        else:
            settings[key] = value
    return name.strip(), settings, constants


def _top_level_split(text):
    """Split at commas outside brackets and quotes."""
    parts, depth, quote, start = [], 0, None, 0
    for i, c in enumerate(text):
        if quote:
            quote = None if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    return parts + [text[start:]]


class Constants:
    """Module constants of rsm_engine.render set for one variant, restored afterwards."""

    def __init__(self, constants):
        self.constants, self.saved = constants, {}

    def __enter__(self):
        for (module, name), value in self.constants.items():
            mod = importlib.import_module(f"rsm_engine.render.{module}")
            self.saved[mod, name] = getattr(mod, name)
            setattr(mod, name, value)

    def __exit__(self, *exc):
        for (mod, name), value in self.saved.items():
            setattr(mod, name, value)


def core_scene(name, res):
    """The scene built with bpy and extracted by the bridge, as the engine would."""
    scenes.build(name, res)
    addon = blender.enable_addon()
    extract = importlib.import_module(addon.__name__ + ".rsm_engine.blender.extract")
    sc = bpy.context.scene
    scene, _ = extract.extract_scene(bpy.context.evaluated_depsgraph_get(), sc.camera, res, res)
    return scene


def render_indirect(renderer, scene, res, settings, constants):
    """(ours at strength 1 - ours at 0, the strength-1 frame's timings)."""
    out, timings = [], None
    with Constants(constants):
        for strength in (1.0, 0.0):
            s = Settings(resolution=(res, res), passes=("Combined",),
                         **dict(settings, indirect_strength=strength))
            result = renderer.render(scene, s)
            out.append(result.passes["Combined"][..., :3].astype(np.float64))
            timings = timings or result.timings
    return out[0] - out[1], timings


def tile(img, exposure):
    return M.to_srgb8(img, exposure)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default=",".join(scenes.SCENES))
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--variant", action="append", default=[])
    ap.add_argument("--no-defaults", action="store_true")
    a = ap.parse_args(argv)
    variants = ([] if a.no_defaults else [("defaults", {}, {})])
    variants += [parse_variant(v) for v in a.variant]
    OUT.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    lines = ["| scene | variant | indirect rRMSE | mean ours/Cycles | FLIP 4x | halos "
             "ours/Cycles | indirect ms |", "|---|---|---:|---:|---:|---|---:|"]
    for name in a.scenes.split(","):
        ref_on = R.reference(name, a.res, "onebounce", verbose=True)
        ref_ind = ref_on - R.reference(name, a.res, "direct", verbose=True)
        exposure = B.indirect_exposure(ref_on)
        bands = {}
        if name == "halo_room":
            from tests.devkit import halos
            bands = halos.bands(a.res)
        scene = core_scene(name, a.res)
        for label, settings, constants in variants:
            ind, timings = render_indirect(renderer, scene, a.res, settings, constants)
            err = M.rrmse(ind, ref_ind)
            ratio = float(ind.mean() / ref_ind.mean())
            flipped = B.indirect_flip(ind, ref_ind, exposure)
            halo = " ".join(f"{k} {v:.3f}" for k, v in B.halo_ratios(ind, ref_ind,
                                                                     bands).items())
            f = f"{flipped[0]:.4f}" if flipped else "-"
            line = (f"| {name} | {label} | {err:.4f} | {ratio:.3f} | {f} | {halo} | "
                    f"{timings.get('Indirect', 0) * 1000:.0f} |")
            print(line, flush=True)
            lines.append(line)
            flip_map = flipped[1] if flipped else np.zeros(ind.shape[:2])
            gap = np.zeros((a.res, 3, 3), np.uint8)
            strip = np.concatenate([tile(ind, exposure), gap, tile(ref_ind, exposure), gap,
                                    (np.clip(flip_map, 0, 1)[..., None].repeat(3, -1) * 255
                                     ).astype(np.uint8)], axis=1)
            write_png(OUT / f"{name}-{label}.png", strip)
    (OUT / "REPORT.md").write_text(
        "# Indirect light only, against Cycles (one-bounce minus direct)\n\n"
        f"{a.res}x{a.res}, point-sampled references; FLIP: mean LDR-FLIP at 4x the display "
        "exposure of compare.py; halos: mean bounce in the 10 cm floor band around each "
        "box, ours / Cycles.\n\n" + "\n".join(lines) + "\n")
    renderer.release()


if __name__ == "__main__":
    main()
