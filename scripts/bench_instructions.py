"""Instructions of the bounce's stages per scripts/bench_indirect.py variant, counted by
callgrind with llvmpipe shading in the calling thread: a measure of the work that does not
depend on the shared host's load (a time ratio needs a quiet host; this one does not):

    .venv/bin/python scripts/bench_instructions.py [--size 480x270] [--scenes cornell]
        [--variants 'now (voxels)|now, as on day 2']

Needs valgrind with its headers (callgrind.h) and a C compiler. The script runs itself
under `valgrind --tool=callgrind --instr-atstart=no`: each variant renders once uninstrumented
(shader compiles, the voxel grid), then once more with the instrumentation on only inside
the Interpolation, Indirect and Denoise stages, and the counts are dumped per variant.
Without the small-frame boost (so a pixel gathers its 400 samples in 13 groups, as at
1920x1080) a small frame is a proxy of 1080p's work per pixel; about 1 minute per variant at
480x270. Instructions are not time (gathers and cache misses weigh more in time): use it
for the direction and rough size of a change, bench_indirect.py for the time.
"""
from __future__ import annotations

import argparse
import ctypes
import os
import re
import subprocess
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

TOGGLE_C = """#include <valgrind/callgrind.h>
void cg_on(void) { CALLGRIND_START_INSTRUMENTATION; }
void cg_off(void) { CALLGRIND_STOP_INSTRUMENTATION; }
void cg_zero(void) { CALLGRIND_ZERO_STATS; }
void cg_dump(const char *name) { CALLGRIND_DUMP_STATS_AT(name); }
"""


def counted(names, size, variants, library):
    """Inside valgrind: render, and dump the bounce stages' counts per scene and variant."""
    import bench_indirect as B
    from rsm_engine.render import renderer as R

    lib = ctypes.CDLL(library)
    counting = [False]
    stage = R._FrameRun.stage

    @contextmanager
    def counted_stage(self, name, fraction):
        on = counting[0] and name.split(":")[0] in B.BOUNCE_STAGES
        if on:
            self.device.ctx.finish()
            lib.cg_on()
        with stage(self, name, fraction):
            yield
        if on:
            lib.cg_off()

    R._FrameRun.stage = counted_stage
    renderer = R.Renderer()
    for name in names:
        scene = B.SCENES[name](size)

        def render(variant):
            settings, defines = B.VARIANTS[variant]
            B.render(renderer, scene, size, dict(settings, small_frame_boost=False), defines)

        for variant in variants:
            render(variant)
        for variant in variants:
            lib.cg_zero()
            counting[0] = True
            render(variant)
            counting[0] = False
            lib.cg_dump(f"{name}|{variant}".encode())
    renderer.release()


def run(argv, size, names, variants):
    """Outside: build the toggles, run this script under callgrind, print the counts."""
    with tempfile.TemporaryDirectory() as tmp:
        library = os.path.join(tmp, "libtoggle.so")
        source = os.path.join(tmp, "toggle.c")
        Path(source).write_text(TOGGLE_C)
        subprocess.run(["cc", "-O1", "-shared", "-fPIC", "-o", library, source], check=True)
        out = os.path.join(tmp, "callgrind.out")
        env = dict(os.environ, LP_NUM_THREADS="0", RSM_BENCH_TOGGLE=library)
        subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no",
                        "--smc-check=all-non-file", f"--callgrind-out-file={out}",
                        sys.executable, __file__, *argv], check=True, env=env,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        counts = {}
        for path in sorted(Path(tmp).glob("callgrind.out.*"), key=lambda p: int(p.suffix[1:])):
            text = path.read_text()
            trigger = re.search(r"^desc: Trigger: Client Request: (.*)$", text, re.M)
            total = re.search(r"^totals: (\d+)", text, re.M)
            if trigger and total:
                counts[trigger.group(1)] = int(total.group(1))
    print(f"Instructions of the bounce's stages at {size[0]}x{size[1]} (no small-frame boost),"
          " llvmpipe in the calling thread:")
    for name in names:
        base = counts.get(f"{name}|before")
        print(f"\n**{name}**\n\n| variant | instructions | / before |\n|---|---:|---:|")
        for variant in variants:
            n = counts.get(f"{name}|{variant}")
            ratio = f"{n / base:.3f}" if n and base else "-"
            print(f"| {variant} | {n / 1e9:.3f}e9 | {ratio} |" if n else f"| {variant} | - | - |")


def main(argv=None):
    import bench_indirect as B

    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="480x270")
    ap.add_argument("--scenes", default="cornell,sun_room")
    ap.add_argument("--variants", default="now (voxels)",
                    help="the variants, separated by '|' (before always runs)")
    a = ap.parse_args(argv)
    size = tuple(int(v) for v in a.size.split("x"))
    variants = ["before"] + [v for v in a.variants.split("|") if v != "before"]
    unknown = set(variants) - set(B.VARIANTS)
    if unknown:
        ap.error(f"unknown variants {sorted(unknown)}; choose from {list(B.VARIANTS)}")
    library = os.environ.get("RSM_BENCH_TOGGLE")
    if library:
        counted(a.scenes.split(","), size, variants, library)
    else:
        run(argv, size, a.scenes.split(","), variants)


if __name__ == "__main__":
    main()
