"""Fidelity report: our engine, EEVEE and low-sample Cycles against the Cycles reference.

    .venv/bin/python scripts/compare.py                 # all scenes at 256x256
    .venv/bin/python scripts/compare.py --res 128 --scenes cornell_spot --no-eevee
    .venv/bin/python scripts/compare.py --res 128 --no-eevee --spp 1,4 --oidn-only

Every image is compared with the cached Cycles one-bounce reference (direct + one diffuse
bounce, tests/devkit/reference.py) by rRMSE in linear light and, when the `flip-evaluator`
package is importable, by mean LDR-FLIP on the sRGB picture (one exposure per scene, from
the reference), and the indirect-only picture (one-bounce minus direct-only) by mean LDR-FLIP
at 4x that exposure, as the bounce's stripes and blotches are judged (issue 14), against
Cycles' indirect light passes (the `indirect_aa` reference, lower-noise than the difference
of two renders). By default
(`--film aa`) the references and the low-sample Cycles renders use Blender's default pixel
filter (Blackman-Harris 1.5 px): what a user sees; `--film point` uses the point-sampled
references instead. Direct-only and indirect-only rRMSE are given for our engine and (with
`--decompose-cycles`) for low-sample Cycles.
Writes out/compare/REPORT.md and one PNG strip per scene: ours | EEVEE | Cycles reference |
ours - Cycles in false colour. Times are wall-clock seconds of bpy.ops.render.render (sync,
render, writing the EXR) in this process, every engine rendered once before the timed
render (shader compilation, GL context, Cycles kernels; the first render of ours and EEVEE
is reported separately). First run: the references take minutes.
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
import numpy as np  # noqa: E402

from rsm_engine.render.png import write_png  # noqa: E402  (rows bottom-up, as Blender's)
from tests.devkit import bounce as B  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402

OUT = ROOT / "out" / "compare"
CYCLES_SEED = 4242  # not the reference's seed: low-spp noise must be independent of it
# --film: (one-bounce kind, direct kind, Cycles pixel filter width for low-sample renders)
FILMS = {"aa": ("onebounce_aa", "direct_aa", R.AA_FILTER_WIDTH),
         "point": ("onebounce", "direct", None)}


def cycles_setup(kind, spp, denoise, width):
    """Low-sample Cycles as a user would run it, through the chosen film's pixel filter."""
    def setup(sc):
        R.configure_cycles(sc, kind, samples=spp, seed=CYCLES_SEED, denoise=denoise)
        if width is not None:
            sc.cycles.filter_width = width
    return setup


def render(name, res, setup):
    scenes.build(name, res)
    sc = bpy.context.scene
    setup(sc)
    return R.render_to_array(sc)


def run_warm(name, res, setup):
    """(pixels, first-render seconds, warm seconds): the same scene rendered twice (like
    pressing F12 again); the second render is the timed one."""
    _, first = render(name, res, setup)
    px, warm = R.render_to_array(bpy.context.scene)
    return px, first, warm


def ours_available():
    try:
        blender.enable_addon()
    except Exception as e:  # noqa: BLE001  (report, don't die: the rest is still useful)
        print(f"our engine is not available: {e}", file=sys.stderr)
        return False
    return R.OURS in {getattr(c, "bl_idname", "") for c in bpy.types.RenderEngine.__subclasses__()}


def error_breakdown(name, res, ref_on, ref_off, ref_ind, on, off, extra):
    """Shares of our squared error (vs onebounce) by component and by pixel class."""
    e = on - ref_on
    tot = float((e ** 2).sum())
    e_dir = off - ref_off
    e_ind = (on - off) - ref_ind
    scenes.build(name, res)
    ids, _ = R.object_ids()
    p = np.pad(ids, 1, mode="edge")
    silhouette = ((p[1:-1, 1:-1] != p[:-2, 1:-1]) | (p[1:-1, 1:-1] != p[2:, 1:-1])
                  | (p[1:-1, 1:-1] != p[1:-1, :-2]) | (p[1:-1, 1:-1] != p[1:-1, 2:]))
    shadow_edge = M.gradient_mask(ref_off, rel=0.25, dilate=1) & ~silhouette
    edges = silhouette | shadow_edge
    ratio = float((on - off).mean() / ref_ind.mean())
    sq = lambda x, m=None: float(((x if m is None else x[m]) ** 2).sum()) / tot  # noqa: E731
    rows = {
        "direct part (ours off - Cycles direct)": sq(e_dir),
        "indirect part (ours on-off vs Cycles' indirect passes)": sq(e_ind),
        "  indirect where ours is too bright (leaks: no indirect occlusion)":
            sq(np.clip(e_ind, 0, None)),
        "  indirect where ours is too dark (near-field, missed texels)":
            sq(np.clip(e_ind, None, 0)),
        "all error on object silhouettes / creases (1 px, geometry aliasing)": sq(e, silhouette),
        "all error on shadow edges (Cycles direct gradient, not silhouettes)": sq(e, shadow_edge),
        "direct error on shadow edges": sq(e_dir, shadow_edge),
        "all error on edge pixels (silhouettes + shadow edges)": sq(e, edges),
        "all error on flat pixels (the rest)": sq(e, ~edges),
        "direct error on flat pixels": sq(e_dir, ~edges),
        "(not a share) mean indirect radiance, ours / Cycles": ratio,
    }
    if "converged" in extra:  # sampling + interpolation: what a converged gather removes
        conv = extra["converged"]
        rows["sampling + interpolation (default minus converged gather)"] = (
            sq(e) - float(((conv - ref_on) ** 2).sum()) / tot)
    if "blur0" in extra:
        b0 = extra["blur0"]
        rows["VSM softening (default minus blur 0, direct)"] = (
            sq(e_dir) - float(((b0 - ref_off) ** 2).sum()) / tot)
    return rows


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--scenes", default=",".join(scenes.SCENES))
    ap.add_argument("--spp", default="1,4,16", help="Cycles sample counts")
    ap.add_argument("--eevee-samples", default="4,16",
                    help="EEVEE render samples (its GI brightens with more samples here)")
    ap.add_argument("--no-eevee", action="store_true")
    ap.add_argument("--no-ours", action="store_true")
    ap.add_argument("--no-breakdown", action="store_true",
                    help="skip the extra renders that attribute our error")
    ap.add_argument("--film", choices=sorted(FILMS), default="aa",
                    help="aa: Blackman-Harris 1.5 px references (Blender's default film); "
                         "point: point-sampled references")
    ap.add_argument("--oidn-only", action="store_true",
                    help="low-sample Cycles with OpenImageDenoise only")
    ap.add_argument("--decompose-cycles", action="store_true",
                    help="also render low-sample Cycles direct-only: its direct and indirect "
                         "rRMSE")
    a = ap.parse_args(argv)
    if not 16 <= a.res <= 256:
        ap.error("--res must be between 16 and 256 (Cycles references on 2 cores)")
    a.names = a.scenes.split(",")
    for n in a.names:
        if n not in scenes.SCENES:
            ap.error(f"unknown scene '{n}', choose from {', '.join(scenes.SCENES)}")
    a.spps = [int(s) for s in a.spp.split(",")]
    return a


def main(argv=None):
    a = parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    have_ours = not a.no_ours and ours_available()
    a.have_flip = M.flip_available()
    if not a.have_flip:
        print("LDR-FLIP skipped: 'pip install flip-evaluator' to report it", file=sys.stderr)

    # one throw-away Cycles render with the denoiser: loads kernels and OIDN once
    render(a.names[0], 16, lambda sc: R.configure_cycles(sc, samples=1, denoise=True))

    results, breakdowns, md_imgs = {}, {}, []
    for name in a.names:
        print(f"== {name}", flush=True)
        rows, imgs, breakdown, exposure = compare_scene(a, name, have_ours)
        results[name] = rows
        if breakdown is not None:
            breakdowns[name] = breakdown
        md_imgs.append(write_strip(name, a.res, imgs, exposure))

    write_report(a, a.names, results, breakdowns, md_imgs, have_ours, a.have_flip)
    print(f"wrote {OUT / 'REPORT.md'}")


def compare_scene(a, name, have_ours):
    """Every configuration of one scene against its reference: (rows, images for the strip
    with the reference as "ref", our error breakdown or None, the display exposure)."""
    kind_on, kind_off, filter_width = FILMS[a.film]
    ref_on = R.reference(name, a.res, kind_on, verbose=True)
    ref_off = R.reference(name, a.res, kind_off, verbose=True)
    ref_ind = R.reference(name, a.res, R.INDIRECT_OF[kind_on], verbose=True)
    exposure = M.display_exposure(ref_on)
    rows, imgs, breakdown = [], {"ref": ref_on}, None

    def add(label, px, secs, first=None, ind=None, off=None):
        err = M.rrmse(px, ref_on)
        flip = M.ldr_flip(px, ref_on, exposure) if a.have_flip else None
        direct = M.rrmse(off, ref_off) if off is not None else None
        ind_flip = None
        if off is not None and ind is None:
            ind = M.rrmse(px - off, ref_ind)
        if off is not None and a.have_flip:
            ind_flip = B.indirect_flip(px - off, ref_ind, B.indirect_exposure(ref_on))[0]
        rows.append(dict(label=label, time=secs, first=first, err=err, ind=ind, flip=flip,
                         direct=direct, ind_flip=ind_flip))
        more = f"  FLIP {flip:.4f}" if flip is not None else ""
        more += f"  direct {direct:.4f}  indirect {ind:.4f}" if off is not None else ""
        more += f"  indirect FLIP 4x {ind_flip:.4f}" if ind_flip is not None else ""
        print(f"  {label:28s} {secs:7.2f} s  rRMSE {err:.4f}{more}", flush=True)

    if have_ours:
        on, first, warm = run_warm(name, a.res, lambda sc: R.configure_ours(sc))
        off, _ = render(name, a.res, lambda sc: R.configure_ours(sc, indirect_strength=0.0))
        add("ours (defaults)", on, warm, first, off=off)
        imgs["ours"] = on
        if not a.no_breakdown:
            breakdown = ours_breakdown(name, a.res, ref_on, ref_off, ref_ind, on, off, add)
    if not a.no_eevee:
        best = None
        for es in [int(x) for x in a.eevee_samples.split(",")]:
            px, first, warm = run_warm(name, a.res, lambda sc: R.configure_eevee(sc, es))
            add(f"EEVEE ({es} samples, ray tracing)", px, warm, first)
            if best is None or rows[-1]["err"] < best:
                best, imgs["eevee"] = rows[-1]["err"], px  # strip shows EEVEE's best
    for spp in a.spps:
        for dn in ((True,) if a.oidn_only else (False, True)):
            px, _, t = run_warm(name, a.res, cycles_setup("onebounce", spp, dn, filter_width))
            off = None
            if a.decompose_cycles:
                off, _ = render(name, a.res, cycles_setup("direct", spp, dn, filter_width))
            add(f"Cycles {spp} spp, 1 bounce" + (" + OIDN" if dn else ""), px, t, off=off)
    return rows, imgs, breakdown, exposure


def ours_breakdown(name, res, ref_on, ref_off, ref_ind, on, off, add):
    """The extra renders that attribute our error (a converged gather, no VSM blur), and
    the shares of our error they give."""
    extra = {}
    extra["converged"], t = render(name, res, lambda sc: R.configure_ours(
        sc, samples=2048, indirect_downscale=1))
    add("ours, 2048 samples, full-res gather", extra["converged"], t, ind=None)
    extra["blur0"], _ = render(name, res, lambda sc: R.configure_ours(
        sc, indirect_strength=0.0, blur_radius=0.0))
    return error_breakdown(name, res, ref_on, ref_off, ref_ind, on, off, extra)


def write_strip(name, res, imgs, exposure):
    """ours | EEVEE | Cycles | ours - Cycles, one exposure for all from the reference;
    returns (scene, PNG file name, exposure) for the report."""
    ref_on = imgs["ref"]
    y = ref_on @ np.array([0.2126, 0.7152, 0.0722])
    blank = np.full_like(ref_on, 0.02)
    tiles = [M.to_srgb8(imgs.get("ours", blank), exposure),
             M.to_srgb8(imgs.get("eevee", blank), exposure),
             M.to_srgb8(ref_on, exposure),
             M.false_colour(imgs.get("ours", ref_on) - ref_on, 0.5 * float(y.mean()))]
    gap = np.zeros((res, 4, 3), np.uint8)
    strip = np.concatenate([t for tile in tiles for t in (tile, gap)][:-1], axis=1)
    png = OUT / f"{name}.png"
    write_png(png, strip)
    return name, png.name, exposure


def write_report(a, names, results, breakdowns, md_imgs, have_ours, have_flip):
    kind_on, kind_off, _ = FILMS[a.film]
    L = [f"# Fidelity report ({a.res}x{a.res}, {a.film} film)", "",
         f"Blender {bpy.app.version_string}, CPU: 2 shared cores, GL: Mesa llvmpipe. "
         "Error: rRMSE = sqrt(mean((img - ref)^2)) / sqrt(mean(ref^2)) over linear RGB against "
         f"the Cycles `{kind_on}` reference (direct + one diffuse bounce; "
         + ", ".join(f"{n}: {R.reference_settings(n, a.res)['samples']} spp cap"
                     for n in names)
         + f", adaptive threshold {R.REFERENCE['threshold']}; "
         + ("Blender's default pixel filter, Blackman-Harris 1.5 px, for it and for the "
            "low-sample Cycles renders" if a.film == "aa" else
            "every sample through the pixel centre")
         + "; two seeds differ by rRMSE < 0.01 at 128x128, about twice that at 256x256 "
         "where the cap is a quarter). *Direct*: direct-only rRMSE against "
         f"`{kind_off}`; *indirect*: (one-bounce - direct-only) against Cycles' indirect "
         f"light passes (`{R.INDIRECT_OF[kind_on]}`: Diffuse, Glossy and Transmission Indirect "
         "times their Color, "
         + ", ".join(f"{n}: {R.reference_settings(n, a.res, R.INDIRECT_OF[kind_on])['samples']}"
                     for n in names)
         + " samples in every pixel: the same quantity as the two renders' difference, without "
         "their direct light's noise and adaptive stop). "
         + ("*FLIP*: mean LDR-FLIP of the sRGB pictures at the strip's exposure; *indirect "
            "FLIP 4x*: of the indirect-only pictures at 4x that exposure. "
            if have_flip else "FLIP not measured (flip-evaluator is not installed). ")
         + "Time: seconds of one render call in this process; *first* is the first render of "
         "that engine (EEVEE shader compilation, our GL context and shaders; Mesa's on-disk "
         "shader cache may shorten it on later runs).", ""]
    if not have_ours:
        L += ["**Our engine was not available in this run**: its rows are missing.", ""]
    L += ["| scene | configuration | time s | first s | rRMSE | FLIP | direct rRMSE | "
          "indirect rRMSE | indirect FLIP 4x |", "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    cell = lambda v, f="{:.4f}": "" if v is None else f.format(v)  # noqa: E731
    for n in names:
        for r in results[n]:
            L.append(f"| {n} | {r['label']} | {r['time']:.2f} | {cell(r['first'], '{:.2f}')} | "
                     f"{r['err']:.4f} | {cell(r['flip'])} | {cell(r['direct'])} | "
                     f"{cell(r['ind'])} | {cell(r['ind_flip'])} |")
    L += ["", "## (time, error) points", "",
          "Each configuration as (seconds, rRMSE), scene by scene, sorted by time:", ""]
    for n in names:
        pts = sorted(results[n], key=lambda r: r["time"])
        L.append(f"- **{n}**: " + "; ".join(f"{r['label']} ({r['time']:.2f}, {r['err']:.3f})"
                                             for r in pts))
    if breakdowns:
        L += ["", "## What our error is made of", "",
              f"Share of our total squared error (vs `{kind_on}`) per component or pixel class. "
              "Overlapping rows; the direct and indirect parts add up to 1 minus their cross "
              "term. *Sampling + interpolation* and *VSM softening* are measured by switching "
              "the effect off (2048 samples on a full-resolution gather; blur radius 0) and "
              "can be negative when switching it off makes the image worse.", "",
              "| component | " + " | ".join(breakdowns) + " |",
              "|---|" + "---:|" * len(breakdowns)]
        keys = list(next(iter(breakdowns.values())))
        for k in keys:
            L.append(f"| {k} | " + " | ".join(f"{breakdowns[n].get(k, float('nan')):.3f}"
                                              for n in breakdowns) + " |")
    L += ["", "## Images", "",
          f"Each strip: ours | EEVEE | Cycles `{kind_on}` | ours - Cycles (red: ours brighter, "
          "blue: darker, full at half the reference's mean luminance). Exposure 2^e with e "
          "chosen from the reference's 90th-percentile luminance, same for all tiles, then "
          "the sRGB curve.", ""]
    for n, f, ex in md_imgs:
        L += [f"**{n}** (e = {ex:+.2f})", "", f"![{n}]({f})", ""]
    (OUT / "REPORT.md").write_text("\n".join(L) + "\n")


if __name__ == "__main__":
    main()
