"""Cost of Soft Shadow Samples (the shadow views over the emitter) through Blender: one
fidelity scene with a large light at 1920x1080, the default F12 frame at 1 and at 16
samples, alternated, best of --repeat, with the core's stages side by side.

    .venv/bin/python scripts/bench_shadows.py --scenes area_mesh,soft_light --repeat 2
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.devkit import blender  # noqa: E402

blender.use_private_user_resources()
import bpy  # noqa: E402,F401

from scripts.bench_tools import Probe  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402

STAGES = ("Light maps", "Blur", "Emitter views", "Direct", "Film direct", "Indirect")


def frame(sc, probe, samples):
    sc.rsm_vsm.soft_shadow_samples = samples
    probe.last.clear()
    start = time.perf_counter()
    R.render_to_array(sc)
    return time.perf_counter() - start, dict(probe.last.get("timings", {}))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default="area_mesh,soft_light")
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--samples", default="1,16", help="Soft Shadow Samples compared")
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    w, h = (int(v) for v in a.size.split("x"))
    counts = [int(v) for v in a.samples.split(",")]
    for name in a.scenes.split(","):
        scenes.build(name, 128)
        blender.enable_addon()
        probe = Probe(blender.ADDON)
        sc = bpy.context.scene
        R.configure_ours(sc)
        sc.render.resolution_x, sc.render.resolution_y = w, h
        sc.render.resolution_percentage = 100
        frame(sc, probe, counts[0])  # warm: programs compiled, meshes uploaded
        best = {}
        for _ in range(a.repeat):
            for n in counts:
                t, stages = frame(sc, probe, n)
                if n not in best or t < best[n][0]:
                    best[n] = (t, stages)
        base = best[counts[0]][0]
        print(f"{name} {w}x{h}: " + ", ".join(
            f"{n} samples {best[n][0]:.2f} s ({best[n][0] / base:.2f}x)" for n in counts))
        for stage in STAGES:
            cells = [f"{1000 * best[n][1].get(stage, 0.0):7.0f}" for n in counts]
            print(f"  {stage:14s} " + " ".join(cells) + " ms")
        probe = None


if __name__ == "__main__":
    main()
