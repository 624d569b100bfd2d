"""bench.py's sections for the other engines: warm EEVEE, and Cycles at equal error and at
1 spp + OIDN, timed the same way as our frames (see bench.py's docstring)."""
from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from bench_tools import f12, ms, rss_mb, save_png, set_size, sz, table

if TYPE_CHECKING:
    from bench import Bench

OUT = Path(__file__).resolve().parents[1] / "out" / "bench"


def cycles_as_users_see(sc, **settings):
    """Cycles one-bounce through Blender's default pixel filter (Blackman-Harris 1.5 px), as
    the `onebounce_aa` reference and our default frame are."""
    from tests.devkit import reference as R
    R.configure_cycles(sc, "onebounce", **settings)
    sc.cycles.filter_width = R.AA_FILTER_WIDTH


def eevee(b: Bench):
    """Warm EEVEE at --eevee-sizes against ours at the middle sample count."""
    from tests.devkit import reference as R
    a, sc, mid = b.a, b.sc, b.mid
    if a.eevee_defaults:
        sc.render.engine = "BLENDER_EEVEE"
        how = "the scene's defaults"
    else:
        R.configure_eevee(sc, a.eevee_samples)
        how = "tests.devkit.reference.configure_eevee: ray tracing, fast GI"
    set_size(sc, a.eevee_sizes[0])
    warm = f12()
    print(f"  EEVEE warm-up {sz(a.eevee_sizes[0])}: {warm:.1f} s", flush=True)
    for size in a.eevee_sizes:
        set_size(sc, size)
        b.eevee[size] = f12()
        print(f"  EEVEE {sz(size)}: {b.eevee[size]:.1f} s", flush=True)
    rows = []
    for size, t in b.eevee.items():
        r = b.main_runs.get((size, mid))
        rows.append([sz(size), ms(t), ms(r["total"]) if r else "-",
                     f"{r['total'] / t:.4f}" if r else "-",
                     f"{t / r['total']:.0f}x" if r else "-"])
    b.rep.add(f"## Warm EEVEE ({sc.eevee.taa_render_samples} render samples, {how}; "
              f"warm-up frame {ms(warm)} ms) against ours at {mid} samples\n\n"
              + table(["size", "EEVEE F12 ms", "ours F12 ms", "ours / EEVEE",
                       "EEVEE is slower by"], rows) + f"\n\nPeak RSS after EEVEE: "
              f"{rss_mb():.0f} MB.")


def cycles_equal_error(b: Bench):
    """Our frame's rRMSE against the reference, then Cycles at 1, 2, 4 ... spp (with and
    without OIDN) until it is as close."""
    from tests.devkit import metrics as M
    from tests.devkit import reference as R
    a, sc, n, mid = b.a, b.sc, b.a.error_res, b.mid
    set_size(sc, (n, n))
    R.configure_ours(sc, samples=mid, indirect_downscale=4)
    R.render_to_array(sc)  # warm-up at this size
    our_runs = [R.render_to_array(sc) for _ in range(a.repeat + 1)]
    ours_px, ours_t = our_runs[0][0], min(t for _, t in our_runs)
    ours_err = M.rrmse(ours_px, b.ref)
    save_png(OUT / f"ours_{n}.png", ours_px)
    save_png(OUT / f"cycles_reference_{n}.png", b.ref)
    cycles_as_users_see(sc, samples=1, denoise=True)
    R.render_to_array(sc)  # warm-up: kernels, OIDN
    search, found = cycles_search(b, ours_err)
    rows = []
    for denoise in (False, True):
        label = "OIDN" if denoise else "none"
        if denoise not in found:
            rows.append([label, f"> {a.max_spp}", "-", "-", "-", "-"])
            continue
        spp, err, t, before = found[denoise]
        est = "-"
        if before is not None and float(before[2]) > err > 0:  # log-log crossing
            e0, s0 = float(before[2]), before[1]
            est = f"{s0 * (spp / s0) ** (math.log(e0 / ours_err) / math.log(e0 / err)):.1f}"
        rows.append([label, spp, f"{err:.4f}", ms(t), est, f"{t / ours_t:.2f}x"])
    b.rep.add(f"## Cycles at equal error ({n}x{n}, rRMSE against the converged Cycles "
              f"one-bounce reference)\n\nOurs ({mid} samples, 1/4): rRMSE {ours_err:.4f} "
              f"in {ms(ours_t)} ms (render + EXR write, best of {len(our_runs)}). Cycles: "
              "the first spp of 1, 2, 4 ... at least as close (one run each), and the "
              "log-log interpolated crossing.\n\n"
              + table(["denoiser", "spp", "rRMSE", "ms", "crossing spp",
                       "Cycles-at-equal-error / ours"], rows)
              + "\n\n<details><summary>search</summary>\n\n"
              + table(["denoiser", "spp", "rRMSE", "ms"], search) + "\n\n</details>")


def cycles_search(b: Bench, ours_err):
    """Rows of every Cycles render tried, and per denoiser the first (spp, rRMSE, seconds,
    the row before) at least as close as ours."""
    from tests.devkit import metrics as M
    from tests.devkit import reference as R
    search, found = [], {}
    for denoise in (False, True):
        spp = 1
        while spp <= b.a.max_spp:
            cycles_as_users_see(b.sc, samples=spp, denoise=denoise)
            px, t = R.render_to_array(b.sc)
            err = M.rrmse(px, b.ref)
            search.append([f"{'OIDN' if denoise else 'none'}", spp, f"{err:.4f}", ms(t)])
            print(f"  Cycles {spp} spp {'OIDN' if denoise else ''}: rRMSE {err:.4f}, "
                  f"{t:.2f} s", flush=True)
            if err <= ours_err:
                save_png(OUT / f"cycles_{'oidn' if denoise else 'raw'}_{spp}spp_{b.a.error_res}"
                         ".png", px)
                found[denoise] = (spp, err, t, search[-2] if len(search) > 1
                                  and search[-2][0] == search[-1][0] else None)
                break
            spp *= 2
    return search, found


def cycles_one_sample(b: Bench):
    """Cycles 1 spp + OIDN at --cycles-sizes against ours."""
    cycles_as_users_see(b.sc, samples=1, denoise=True)
    for size in b.a.cycles_sizes:
        set_size(b.sc, size)
        b.cycles_1[size] = f12()
        print(f"  Cycles 1 spp + OIDN {sz(size)}: {b.cycles_1[size]:.2f} s", flush=True)
    rows = []
    for size, t in b.cycles_1.items():
        r = b.main_runs.get((size, b.mid))
        rows.append([sz(size), ms(t), ms(r["total"]) if r else "-",
                     f"{t / r['total']:.2f}" if r else "-"])
    b.rep.add("## Cycles 1 spp + OIDN (one bounce, CPU, 2 threads) against ours at "
              f"{b.mid} samples\n\n"
              + table(["size", "Cycles F12 ms", "ours F12 ms", "Cycles / ours"], rows))
