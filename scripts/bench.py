"""Benchmark: RSM + VSM through Blender against warm EEVEE and against Cycles at equal error.

    .venv/bin/python scripts/bench.py            # the full run (5-10 min on 2 shared cores)
    .venv/bin/python scripts/bench.py --quick    # 640x360 and 400 samples only
    .venv/bin/python scripts/bench.py --sizes 640x360 --samples 400 --eevee-sizes ""
    .venv/bin/python scripts/bench.py --film-only --sizes 1920x1080 --samples 400 \
        --error-res 0 --film-rounds 5       # the film's cost only (issue 13)

One process, one run, one scene: the fidelity suite's Cornell box
(tests/devkit/scenes/cornell.py, spot light, subdivided Suzanne), resized to each frame size
(sensor fit AUTO keeps the width of view). Markdown tables go to stdout and to
out/bench/BENCH.md, with a few PNGs to look at; the pieces are in scripts/bench_tools.py.

What is measured, and how:
- "F12": wall time of ``bpy.ops.render.render()`` (no file written) to its return, i.e. to the
  Render Result, with the scene's default passes (Combined; our Direct/Indirect/Shadow
  passes are off by default, as Cycles' are). Each size is rendered once to warm up
  (targets), then --repeat times; the fastest run is reported with its own breakdown (the
  machine is shared). One more, untimed frame with the Indirect and IndirectRecomputed
  passes feeds the error columns and the PNGs.
- The breakdown comes from wrapping the bridge's functions in this process (nothing is
  edited): ``extract.extract_scene``, ``Renderer.render`` (the core's
  ``RenderResult.timings`` per stage, each ending in ctx.finish()), final.py's
  ``write_passes`` (foreach_set into the result) and ``render`` (the whole engine
  callback). "Blender" is F12 minus the engine callback: depsgraph evaluation, render
  pipeline setup, result allocation, compositing, freeing. The engine itself only shows
  the total in its stats line.
- Peak RSS is ``resource.getrusage(RUSAGE_SELF).ru_maxrss`` (the process high-water mark,
  so it only grows); GL bytes are summed from the renderer's live targets, cube maps
  and mesh buffers (texture sizes x components x 4 bytes).
- EEVEE (``BLENDER_EEVEE``) with the fidelity suite's comparable settings
  (tests.devkit.reference.configure_eevee, --eevee-samples) or the scene's defaults
  (--eevee-defaults): rendered once at the first EEVEE size to compile its shaders, then
  each size timed once.
- Cycles at equal error: at --error-res squared, our frame's rRMSE against the converged
  Cycles one-bounce reference through Blender's default film (`onebounce_aa`,
  tests/devkit/reference.py, cached in .cache/references) is the target; Cycles is rendered
  through the same film (tests.devkit.reference.configure_cycles, CPU, 2 threads)
  at 1, 2, 4 ... spp, with and without OIDN, until it is at least as close. Both sides are
  timed the same way there (render + a small EXR write, tests.devkit.reference.render_to_array).
  Cycles 1 spp + OIDN is also timed at --cycles-sizes.
- Scaling: the same frames with indirect_downscale 1 (a full gather at every pixel), and
  the rRMSE of the interpolated frame against that full gather at the same sample count.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from bench_engines import cycles_equal_error, cycles_one_sample, eevee
from bench_tools import (STAGES, Probe, Report, f12, measured_passes, ms, ours, parse_sizes,
                         rss_mb, save_png, set_size, sz, table)

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # tests.devkit, rsm_engine
OUT = ROOT / "out" / "bench"
SCENE = "cornell_spot"


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--indirect-size", default="1920x1080",
                   help="the bounce's passes against before issue 14 (bench_indirect.py) at "
                        "this size; '' skips")
    p.add_argument("--viewport-size", default="960x540",
                   help="the viewport's frames until it converges at this size; '' skips")
    p.add_argument("--quick", action="store_true",
                   help="640x360 at 400 samples only, one timed run, EEVEE and Cycles at "
                        "640x360")
    p.add_argument("--sizes", default="640x360,1280x720,1920x1080")
    p.add_argument("--samples", default="100,400,1600")
    p.add_argument("--repeat", type=int, default=2, help="timed runs per configuration")
    p.add_argument("--eevee-sizes", default="640x360,1280x720",
                   help="'' skips EEVEE (about a minute a frame on llvmpipe)")
    p.add_argument("--eevee-samples", type=int, default=16,
                   help="EEVEE render samples, with the fidelity suite's comparable settings "
                        "(tests.devkit.reference.configure_eevee: ray tracing, fast GI, "
                        "shadows)")
    p.add_argument("--eevee-defaults", action="store_true",
                   help="use the scene's own EEVEE settings instead (64 samples, no ray "
                        "tracing)")
    p.add_argument("--cycles-sizes", default="640x360,1280x720",
                   help="sizes for the Cycles 1 spp + OIDN timing; '' skips it")
    p.add_argument("--error-res", type=int, default=128,
                   help="square frame for the equal-error comparison with Cycles, 0 skips; "
                        "128 shares the fidelity suite's cached reference (a new size "
                        "renders one: about 1.5 min at 64, many at 256)")
    p.add_argument("--max-spp", type=int, default=1024, help="Cycles search ceiling")
    p.add_argument("--film-rounds", type=int, default=3,
                   help="alternating rounds of the film's cost (1 sample against the "
                        "default) at the largest size; 0 skips it")
    p.add_argument("--film-only", action="store_true",
                   help="only the film's cost at the largest size (issue 13's target)")
    p.add_argument("--output", default=str(OUT / "BENCH.md"))
    a = p.parse_args(argv)
    if a.quick:
        a.sizes, a.samples, a.repeat = "640x360", "400", 1
        a.eevee_sizes = a.cycles_sizes = "640x360"
    a.sizes, a.eevee_sizes, a.cycles_sizes = (parse_sizes(s) for s in
                                              (a.sizes, a.eevee_sizes, a.cycles_sizes))
    a.samples = [int(s) for s in a.samples.split(",") if s.strip()]
    if a.film_only and a.film_rounds < 1:
        p.error("--film-only needs --film-rounds >= 1")
    if not a.sizes or not a.samples or a.repeat < 1:
        p.error("need at least one size, one sample count and --repeat >= 1")
    return a


@dataclass
class Bench:
    """What the sections of one run share: the options, the scene, the probe, the report,
    and the runs that later sections compare with."""
    a: argparse.Namespace
    sc: object
    probe: Probe
    pkg: str
    ref: object = None  # the Cycles one-bounce reference at --error-res, or None
    rep: Report = field(default_factory=Report)
    main_runs: dict = field(default_factory=dict)  # (size, samples) -> our run at 1/4
    full: dict = field(default_factory=dict)  # (size, samples) -> our full gather
    eevee: dict = field(default_factory=dict)  # size -> seconds
    cycles_1: dict = field(default_factory=dict)  # size -> seconds at 1 spp + OIDN
    film_ratio: float | None = None  # the default frame / one sample a pixel

    @property
    def mid(self):
        """The sample count the comparisons use: 400 if measured, else the middle one."""
        a = self.a
        return 400 if 400 in a.samples else a.samples[len(a.samples) // 2]


def start(a) -> Bench:
    """Blender with a private user directory, the reference, the scene and the add-on."""
    from tests.devkit import blender
    blender.use_private_user_resources("rsm_vsm_bench_")
    import bpy
    from tests.devkit import reference as R
    from tests.devkit import scenes
    # The reference first: building a scene reads factory settings, which drops the add-on.
    ref = None
    if a.error_res:
        print(f"# Cycles one-bounce reference {a.error_res}^2, Blender's default film (cached)")
        ref = R.reference(SCENE, a.error_res, "onebounce_aa", verbose=True)
    scenes.build(SCENE, a.error_res or 256)
    blender.enable_addon()
    return Bench(a, bpy.context.scene, Probe(blender.ADDON), blender.ADDON, ref)


def header(b: Bench):
    """The cold first frame, and what the run is: GL, Blender, the scene, the settings."""
    import bpy
    from tests.devkit import reference as R
    a, sc, probe = b.a, b.sc, b.probe
    rss_base = rss_mb()
    R.configure_ours(sc)
    measured_passes(sc, False)
    set_size(sc, a.sizes[0])
    probe.last.clear()
    cold = f12()
    stats = probe.last.get("stats")
    info = probe.gl_thread.gl_info()
    b.rep.add("# RSM + VSM benchmark\n\n"
              f"GL: {info['renderer']} | {info['version']}; {os.cpu_count()} CPU cores; "
              f"Blender {bpy.app.version_string}.\n"
              f"Scene: tests/devkit/scenes `{SCENE}` ({stats.instances} objects, "
              f"{stats.triangles:,} triangles, {stats.lights} light); shadow map "
              f"{sc.rsm_vsm.shadow_map_size}, local_fraction {sc.rsm_vsm.local_fraction:g}, "
              f"sample_radius {sc.rsm_vsm.sample_radius:g}, indirect 1/"
              f"{sc.rsm_vsm.indirect_downscale} unless said. F12 = "
              "`bpy.ops.render.render()` to its return with the default passes (Combined), "
              f"best of {a.repeat} after a warm-up. First (cold) frame at {sz(a.sizes[0])}, "
              f"with context creation and shader compiles: {ms(cold)} ms. RSS after loading "
              f"Blender + scene: {rss_base:.0f} MB.")


def our_engine(b: Bench):
    """Sizes x samples at the default interpolation: F12 and its parts, the core's stages."""
    a = b.a
    for size in a.sizes:
        for i, samples in enumerate(a.samples):
            r = ours(b.sc, b.probe, size, samples, 4, a.repeat, warm=i == 0)
            b.main_runs[size, samples] = r
            print(f"  ours {sz(size)} {samples} spp: {ms(r['total'])} ms", flush=True)
            if samples == a.samples[len(a.samples) // 2]:
                save_png(OUT / f"ours_{sz(size)}.png", r["passes"]["Combined"])
                save_png(OUT / f"recomputed_{sz(size)}.png",
                         r["passes"]["IndirectRecomputed"].repeat(3, -1))
    stages = list(STAGES) + sorted({k for r in b.main_runs.values() for k in r["timings"]}
                                   - set(STAGES))
    rows, stage_rows = [], []
    for (size, samples), r in b.main_runs.items():
        core = r["core"]
        rows.append([sz(size), samples, ms(r["total"]), ms(r["total"] - r["engine"]),
                     ms(r["extract"]), ms(core), ms(r["write"]),
                     ms(r["engine"] - r["extract"] - core - r["write"]),
                     f"{100 * r['recomputed']:.1f}", f"{r['rss']:.0f}", f"{r['gl']:.0f}"])
        stage_rows.append([sz(size), samples] + [ms(r["timings"].get(s)) for s in stages]
                          + [ms(sum(r["timings"].values()))])
    b.rep.add("## Our engine, F12 through Blender (indirect 1/4)\n\n"
              "Blender = F12 minus the engine callback (depsgraph, pipeline, result, "
              "compositor); Write = foreach_set of the passes; Other = the rest of the "
              "callback (settings, begin/end_result, stats).\n\n"
              + table(["size", "samples", "F12 ms", "Blender ms", "Extract ms", "Core ms",
                       "Write ms", "Other ms", "recomputed %", "peak RSS MB", "GL MB"], rows))
    b.rep.add("## Core stages of the same frames (ms, each ends with ctx.finish())\n\n"
              + table(["size", "samples"] + stages + ["sum"], stage_rows))


def film_cost(b: Bench):
    """The default anti-aliased frame against one sample a pixel (film_samples 1, the
    frame before the film), against the default with every film sample off its centre's
    surface gathering its own bounce (sample_gather.NEIGHBOUR_ROWS out of reach: the rule
    until 2026-12-24 day 5, whose samples a neighbouring centre serves gather too) and
    against its samples' bounce taken from the neighbouring centre without their own
    gathers (composite.frag's NEIGHBOUR_BOUNCE, sample_gather off: the rule before
    2026-12-24 day 4), round-robin at the largest size, with their stages."""
    import importlib
    from rsm_engine.render.scene import Settings
    composite = importlib.import_module(b.pkg + ".rsm_engine.render.composite")
    gather = importlib.import_module(b.pkg + ".rsm_engine.render.sample_gather")
    a, mid, size = b.a, b.mid, b.a.sizes[-1]
    n = Settings().film_samples
    every, before = f"{n}, every off-surface sample its own gather", f"{n}, neighbour's bounce"
    variants = {"1": (1, {}, {}), f"{n}": (n, {}, {}),
                every: (n, {}, dict(NEIGHBOUR_ROWS=1 << 30)),
                before: (n, dict(NEIGHBOUR_BOUNCE=1), dict(ENABLED=False))}
    runs = {name: [] for name in variants}
    for _ in range(a.film_rounds):
        for name, (samples, defines, switches) in variants.items():
            saved = {k: getattr(gather, k) for k in switches}
            composite.STUDY_DEFINES.clear()
            composite.STUDY_DEFINES.update(defines)
            for k, v in switches.items():
                setattr(gather, k, v)
            try:
                runs[name].append(ours(b.sc, b.probe, size, mid, 4, 1, warm=not runs[name],
                                       film_samples=samples))
            finally:
                composite.STUDY_DEFINES.clear()
                for k, v in saved.items():
                    setattr(gather, k, v)
    best = {name: min(got, key=lambda r: r["total"]) for name, got in runs.items()}
    one, film = best["1"], best[f"{n}"]
    stages = [s for s in STAGES if any(s in r["timings"] for r in best.values())]
    rows = [[name, ms(r["total"]), ms(r["core"]), f"{r['total'] / one['total']:.2f}x"]
            + [ms(r["timings"].get(s)) for s in stages] for name, r in best.items()]
    b.film_ratio = film["total"] / one["total"]
    b.rep.add(f"## The film's cost ({sz(size)}, {mid} samples, best of {a.film_rounds}, "
              "round-robin)\n\nfilm samples 1: one sample at each pixel centre, unfiltered "
              f"(the frame before the film); {n}: the default. F12 "
              f"{b.film_ratio:.2f}x, core {film['core'] / one['core']:.2f}x; with every "
              f"off-surface sample's own gather {best[every]['total'] / one['total']:.2f}x; "
              f"with the neighbour's bounce {best[before]['total'] / one['total']:.2f}x.\n\n"
              + table(["film samples", "F12 ms", "Core ms", "F12 / 1"] + stages, rows))


def scaling(b: Bench):
    """The full gather (indirect_downscale 1) against the interpolation, by pixels and
    by samples."""
    from tests.devkit import metrics as M
    a, mid = b.a, b.mid
    configs = [(s, mid) for s in a.sizes] + [(a.sizes[0], n) for n in a.samples if n != mid]
    for size, samples in configs:
        b.full[size, samples] = ours(b.sc, b.probe, size, samples, 1, 1, warm=False)
        print(f"  full gather {sz(size)} {samples} spp: "
              f"{ms(b.full[size, samples]['total'])} ms", flush=True)

    def scaling_row(key, first):
        r4, r1 = b.main_runs[key], b.full[key]
        i4, i1 = r4["timings"]["Indirect"], r1["timings"]["Indirect"]
        p4, p1 = r4["passes"], r1["passes"]
        return [first, ms(r4["total"]), ms(i4), ms(r1["total"]), ms(i1), f"{i1 / i4:.1f}",
                f"{100 * r4['recomputed']:.1f}",
                f"{M.rrmse(p4['Indirect'], p1['Indirect']):.4f}",
                f"{M.rrmse(p4['Combined'][..., :3], p1['Combined'][..., :3]):.4f}"]

    head = ["F12 1/4 ms", "Indirect 1/4 ms", "F12 full ms", "Indirect full ms",
            "indirect speed-up", "recomputed %", "rRMSE indirect", "rRMSE combined"]
    pixel_rows = [scaling_row((s, mid), f"{sz(s)} ({s[0] * s[1] / 1e6:.2f} Mpx)")
                  for s in a.sizes]
    sample_rows = [scaling_row((a.sizes[0], n), n) for n in a.samples]
    b.rep.add(f"## Scaling with pixels ({mid} samples): interpolation 1/4 against the full "
              "gather\n\nrRMSE: the interpolated frame against the full gather at the same "
              "samples (Indirect pass, and Combined).\n\n" + table(["size"] + head, pixel_rows))
    b.rep.add(f"## Scaling with samples ({sz(a.sizes[0])})\n\n"
              + table(["samples"] + head, sample_rows))


def targets(b: Bench):
    """The targets of issue 5, where this run measured them."""
    from tests.devkit import metrics as M
    rows = []
    for size in ((640, 360), (1280, 720)):
        r = b.main_runs.get((size, 400))
        if r and size in b.eevee:
            rows.append([f"{sz(size)} 400 spp: >= 20x faster than warm EEVEE",
                         f"{b.eevee[size] / r['total']:.0f}x",
                         "yes" if b.eevee[size] / r["total"] >= 20 else "NO"])
        if r and size in b.cycles_1:
            rows.append([f"{sz(size)} 400 spp: faster than Cycles 1 spp + OIDN",
                         f"{b.cycles_1[size] / r['total']:.2f}x",
                         "yes" if b.cycles_1[size] > r["total"] else "NO"])
    r = b.main_runs.get(((1920, 1080), 400))
    if r:
        rows.append(["1920x1080 400 spp in < 1.5 s", f"{r['total']:.2f} s",
                     "yes" if r["total"] < 1.5 else "NO"])
        if (1920, 1080) in b.cycles_1:
            rows.append(["1920x1080 400 spp: faster than Cycles 1 spp + OIDN (issue 13)",
                         f"{b.cycles_1[1920, 1080] / r['total']:.2f}x",
                         "yes" if b.cycles_1[1920, 1080] > r["total"] else "NO"])
    if b.film_ratio is not None and b.a.sizes[-1] == (1920, 1080):
        rows.append(["1920x1080: anti-aliased frame <= 1.3x one sample a pixel (issue 13)",
                     f"{b.film_ratio:.2f}x", "yes" if b.film_ratio <= 1.3 else "NO"])
    if ((1920, 1080), 400) in b.full:
        r4, r1 = b.main_runs[(1920, 1080), 400], b.full[(1920, 1080), 400]
        up = r1["timings"]["Indirect"] / r4["timings"]["Indirect"]
        err = M.rrmse(r4["passes"]["Indirect"], r1["passes"]["Indirect"])
        rows.append(["1080p: interpolation >= 8x indirect speed-up", f"{up:.1f}x",
                     "yes" if up >= 8 else "NO"])
        rows.append(["1080p: rRMSE (indirect) vs the full gather < 0.02", f"{err:.4f}",
                     "yes" if err < 0.02 else "NO"])
        # For reading that number: the full gather at 400 spp is noisy itself.
        ref = ours(b.sc, b.probe, (1920, 1080), 1600, 1, 1, warm=False)["passes"]["Indirect"]
        rows.append(["(the 400-spp full gather against a 1600-spp one)",
                     f"{M.rrmse(r1['passes']['Indirect'], ref):.4f}", "-"])
        rows.append(["(the interpolated frame against the 1600-spp full gather)",
                     f"{M.rrmse(r4['passes']['Indirect'], ref):.4f}", "-"])
    if rows:
        b.rep.add("## Targets of issues 5 and 13\n\n"
                  + table(["target", "measured", "met"], rows))


def viewport(b: Bench):
    """Last: it loads the demo scene over the benchmark's file."""
    from bench_viewport import bench_viewport
    w, h = (int(v) for v in b.a.viewport_size.split("x"))
    lines = []
    bench_viewport(w, h, frame=None, pkg=b.pkg, out=lines.append)  # a free view's region
    b.rep.add(f"## Rendered viewport ({b.a.viewport_size}, demo Cornell box)\n\n"
              + "\n".join(line if line[:1] in "|#" else f"- {line}" for line in lines))


def indirect_cost(b, a):
    """The bounce's passes against before issue 14, side by side (bench_indirect.py)."""
    from bench_indirect import bench_indirect
    lines = []
    bench_indirect(tuple(int(v) for v in a.indirect_size.split("x")), a.repeat,
                   out=lines.append)
    b.rep.add("## The bounce's passes against before issue 14 (core, scripts/"
              "bench_indirect.py)\n\n" + "\n".join(lines))


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    OUT.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    b = start(a)
    header(b)
    if a.film_only:
        film_cost(b)
        targets(b)
    else:
        our_engine(b)
        if a.film_rounds:
            film_cost(b)
        scaling(b)
        if a.eevee_sizes:
            eevee(b)
        if b.ref is not None:
            cycles_equal_error(b)
        if a.cycles_sizes:
            cycles_one_sample(b)
        targets(b)
        if a.indirect_size:
            indirect_cost(b, a)
        if a.viewport_size:
            viewport(b)
    b.rep.add(f"Peak RSS of the whole run: {rss_mb():.0f} MB. Wall time of the run: "
              f"{time.perf_counter() - t_start:.0f} s. Images in out/bench/.")
    b.rep.write(a.output)
    print(f"wrote {a.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
