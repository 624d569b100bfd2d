"""Our default F12 frame against Cycles 1 and 4 spp + OpenImageDenoise, side by side in one
process, on fidelity scenes like real users' at a real frame size (by default 1920x1080:
the scanned-mesh stand-in under an area light, the textured model under a sun, the spot
light with a radius, the point-lit room):

    .venv/bin/python scripts/bench_scenes.py [--scenes area_mesh,textured_sun,soft_light,point_room]
        [--size 1920x1080] [--repeat 2] [--spp 1,4]

Each scene is built at the size, rendered through Blender (render + a small EXR write,
tests/devkit/reference.render_to_array, the same for both engines) once to warm up and then
--repeat times, the fastest kept; Cycles as compare.py runs it (CPU, 2 threads, Blender's
default Blackman-Harris 1.5 px film, OIDN), once per sample count after one throw-away
denoised render that loads its kernels. Errors are measured at 128x128 by compare.py; this
is the time side of "better than Cycles 4 spp + OIDN and faster than 1 spp + OIDN".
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

from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402

CYCLES_SEED = 4242


def build(name, size):
    scenes.build(name, 128)
    sc = bpy.context.scene
    sc.render.resolution_x, sc.render.resolution_y = size
    return sc


def ours(name, size, repeat):
    sc = build(name, size)
    R.configure_ours(sc)
    R.render_to_array(sc)  # warm-up: shaders, targets, the voxel grid
    return min(R.render_to_array(sc)[1] for _ in range(repeat))


def cycles(name, size, spp):
    sc = build(name, size)
    R.configure_cycles(sc, "onebounce", samples=spp, seed=CYCLES_SEED, denoise=True)
    sc.cycles.filter_width = R.AA_FILTER_WIDTH
    return R.render_to_array(sc)[1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default="area_mesh,textured_sun,soft_light,point_room")
    ap.add_argument("--size", default="1920x1080")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--spp", default="1,4")
    a = ap.parse_args(argv)
    size = tuple(int(v) for v in a.size.split("x"))
    spps = [int(s) for s in a.spp.split(",")]
    blender.enable_addon()
    cycles(a.scenes.split(",")[0], (16, 16), 1)  # loads Cycles' kernels and OIDN once
    head = ["scene", "ours F12 s", *[f"Cycles {s} spp + OIDN s" for s in spps],
            *[f"{s} spp / ours" for s in spps]]
    lines = [f"{size[0]}x{size[1]}, fastest of {a.repeat} for ours after a warm-up, one "
             "render each for Cycles (2 threads, CPU):", "",
             "| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for name in a.scenes.split(","):
        mine = ours(name, size, a.repeat)
        theirs = [cycles(name, size, s) for s in spps]
        cells = [f"{mine:.2f}", *[f"{t:.2f}" for t in theirs], *[f"{t / mine:.1f}x" for t in theirs]]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
        print(lines[-1], file=sys.stderr, flush=True)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
