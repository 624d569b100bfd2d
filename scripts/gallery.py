"""README gallery: renders the fidelity scenes and writes docs/images/ (one command).

    .venv/bin/python scripts/gallery.py                  # renders and plots, ~10 min
    BLENDER_GUI_EXEC="scripts/chroot_exec /opt/trixie" BLENDER=blender \\
        .venv/bin/python scripts/gallery.py              # ... and the GUI screenshots
    .venv/bin/python scripts/gallery.py --only compare,plot --scenes cornell_spot

Writes into docs/images/ (each at most a few hundred KB; gallery.json has every number):
- ``compare.png``: per scene ours | Cycles 1 spp + OIDN | Cycles converged | EEVEE, each
  with its time and its error against the converged one (the Cycles reference of
  tests/devkit/reference.py, kind ``onebounce_aa``: direct light and one diffuse bounce
  through Blender's default pixel filter): rRMSE in linear light and mean LDR-FLIP of the
  sRGB pictures (tests/devkit/metrics.py). Times are warm wall-clock seconds of
  bpy.ops.render.render with a small EXR write, as scripts/compare.py measures them.
- ``rsm_maps.png``: the spot light's reflective shadow map, as in the RSM paper's Figure 1
  (depth, world position, normal, reflected flux, the last is the RSM debug pass).
- ``sampling.png``: the gather's samples for one pixel, as in the paper's Figure 2: the
  local polar set around its projection into the map and the global set over the whole map.
- ``error_vs_time.png``: rRMSE against time on the first scene, ours at 50 to 1600 samples,
  Cycles at 1 to 64 spp with and without OpenImageDenoise.
- ``gui_viewport.png``, ``gui_render_properties.png``: the real Blender window (the GUI
  tests' drivers, tests/gui/): the Rendered viewport converged on the camera view, and our
  Render Properties panels. Only where the GUI tests run (BLENDER, and BLENDER_GUI_EXEC
  for a chroot: docs/gui_tests.md); otherwise the images already there are kept.

The first run renders the Cycles references that .cache/references does not hold with their
render time yet (a few minutes each at 256x256 on 2 cores), and records the time beside them.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.devkit import blender  # noqa: E402

blender.use_private_user_resources()  # before bpy is imported
import bpy  # noqa: E402
import numpy as np  # noqa: E402

import compare  # noqa: E402  (scripts/: render, run_warm, cycles_setup)
import gallery_draw as D  # noqa: E402
import gallery_maps  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

OUT = ROOT / "docs" / "images"
KIND = "onebounce_aa"
PARTS = ("compare", "plot", "maps", "gui")
OURS_SAMPLES = (50, 100, 200, 400, 800, 1600)
TILE = 192  # px of each picture in compare.png (rendered at --res, box-filtered)
CYCLES_SPP = (1, 2, 4, 8, 16, 32, 64)


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenes", default="cornell_spot,sun_room,point_room")
    ap.add_argument("--res", type=int, default=256)
    ap.add_argument("--only", default=",".join(PARTS), help="a subset of " + ",".join(PARTS))
    ap.add_argument("--out", default=str(OUT))
    a = ap.parse_args(argv)
    a.names, a.parts = a.scenes.split(","), set(a.only.split(","))
    a.out = Path(a.out)
    return a


class Measure:
    """One scene's reference, display exposure and the error of an image against it."""

    def __init__(self, name, res):
        self.name, self.res = name, res
        self.ref, self.seconds = R.timed_reference(name, res, KIND, verbose=True)
        self.exposure = M.display_exposure(self.ref)

    def error(self, px) -> dict:
        flip = M.ldr_flip(px, self.ref, self.exposure) if M.flip_available() else None
        return {"rrmse": M.rrmse(px, self.ref), "flip": flip}

    def tile(self, px) -> np.ndarray:
        """The README's picture: the scene's exposure, sRGB, TILE px, rows top first."""
        return D.resample(M.to_srgb8(px, self.exposure)[::-1] / 255.0, TILE)


def _label(error, seconds):
    flip = f" · FLIP {error['flip']:.3f}" if error.get("flip") is not None else ""
    return f"{seconds:.2f} s · rRMSE {error['rrmse']:.3f}{flip}"


def compare_row(name, res, numbers) -> np.ndarray:
    m = Measure(name, res)
    cells = []
    ours, _, t = compare.run_warm(name, res, lambda sc: R.configure_ours(sc))
    cells.append(("RSM + VSM (defaults)", ours, t))
    one, _, t = compare.run_warm(name, res, compare.cycles_setup("onebounce", 1, True,
                                                                 R.AA_FILTER_WIDTH))
    cells.append(("Cycles 1 spp + OIDN", one, t))
    cells.append(("Cycles converged", m.ref, m.seconds))
    eevee, _, t = compare.run_warm(name, res, lambda sc: R.configure_eevee(sc, 16))
    cells.append(("EEVEE (16 samples, ray tracing)", eevee, t))
    row, numbers[name] = [], {}
    cap = R.reference_settings(name, res)["samples"]
    for label, px, seconds in cells:
        error = m.error(px)
        numbers[name][label] = dict(error, seconds=seconds)
        text = (f"{seconds:.0f} s · the reference, ≤ {cap} spp"
                if px is m.ref else _label(error, seconds))
        print(f"  {name:14s} {label:34s} {text}", flush=True)
        row.append(D.captioned(m.tile(px), [label, text], TILE + 40, 11))
    return D.titled(D.row(row), f"{name}, rendered at {res}x{res}", 13)


def error_vs_time(name, res, numbers) -> np.ndarray:
    """rRMSE against seconds: ours at OURS_SAMPLES, Cycles at CYCLES_SPP with and without
    the denoiser. Each engine renders once untimed first (kernels, shaders, GL context)."""
    m = Measure(name, res)
    series = {"RSM + VSM": [], "Cycles + OIDN": [], "Cycles": []}
    compare.render(name, res, lambda sc: R.configure_ours(sc))
    for n in OURS_SAMPLES:
        px, t = _best_of(3, name, res, lambda sc: R.configure_ours(sc, samples=n))
        series["RSM + VSM"].append((t, m.error(px)["rrmse"], str(n)))
    compare.render(name, res, compare.cycles_setup("onebounce", 1, True, R.AA_FILTER_WIDTH))
    for spp in CYCLES_SPP:
        for denoise, key in ((True, "Cycles + OIDN"), (False, "Cycles")):
            px, t = _best_of(3, name, res, compare.cycles_setup(
                "onebounce", spp, denoise, R.AA_FILTER_WIDTH))
            series[key].append((t, m.error(px)["rrmse"], str(spp)))
    numbers["error_vs_time"] = {k: [p[:2] for p in v] for k, v in series.items()}
    for key, pts in series.items():
        print(f"  {key:14s} " + "  ".join(f"({t:.2f} s, {e:.3f})" for t, e, _ in pts))
    colours = {"RSM + VSM": (0.85, 0.37, 0.0), "Cycles + OIDN": (0.0, 0.45, 0.7),
               "Cycles": (0.35, 0.7, 0.9)}
    offsets = {"RSM + VSM": [(-6, 4), (-6, -20)], "Cycles + OIDN": [(6, -8)],
               "Cycles": [(6, -16)]}
    return D.log_plot([(k, colours[k], v, offsets[k]) for k, v in series.items()],
                      x_label="seconds per frame (warm, best of 3, 2 shared CPU cores, llvmpipe)",
                      y_label="rRMSE against converged Cycles",
                      title=f"{name} {res}x{res}: error against time (labels: samples)")


def _best_of(n, name, res, setup):
    """(pixels, seconds) of the fastest of n renders (the host is shared: the minimum is
    the least disturbed)."""
    runs = [compare.render(name, res, setup) for _ in range(n)]
    return min(runs, key=lambda r: r[1])


def gui_shots(out, numbers):
    """The GUI tests' viewport and panels sessions, cropped to what the README shows."""
    from tests.gui import support
    why = support.available()
    if why:
        print(f"GUI screenshots skipped: {why}", flush=True)
        return
    import tempfile
    gui = support.Gui(support.build_zip(Path(tempfile.mkdtemp(prefix="gallery_zip_"))))
    try:
        viewport = gui.run("gallery_viewport", "drive_viewport.py", timeout=600)
        panels = gui.run("gallery_panels", "drive_panels.py", timeout=300)
    finally:
        gui.cleanup()
    # The whole window at half size: the viewport converged ("Sample 400/400" at its top
    # left, the surround around the camera frame in), with the Outliner and the Properties
    # editor.
    shot = _read_png(viewport.dir / "converged.png")
    D.write_png(out / "gui_viewport.png", D.downscale(shot, 2) / 255.0, bits=7)
    # Render Properties at full width, down to the last of our panels.
    shot = _read_png(panels.dir / "render_tab_large.png")
    left, top, width, height = panels.result["big_properties"]
    D.write_png(out / "gui_render_properties.png",
                shot[top:top + min(height, 690), left:left + width], bits=7)
    numbers["gui"] = {"converged_wall_s": viewport.result["converged_wall_s"],
                      "status": viewport.result["converged_draw"]["status"]}


def _read_png(path) -> np.ndarray:
    image = bpy.data.images.load(str(path))
    w, h = image.size
    px = np.empty(w * h * 4, np.float32)
    image.pixels.foreach_get(px)
    bpy.data.images.remove(image)
    return (px.reshape(h, w, 4)[::-1, :, :3] * 255 + 0.5).astype(np.uint8)


def main(argv=None):
    a = parse_args(sys.argv[1:] if argv is None else argv)
    start = time.perf_counter()
    a.out.mkdir(parents=True, exist_ok=True)
    if not compare.ours_available():
        raise SystemExit("our engine could not be enabled")
    numbers_path = a.out / "gallery.json"
    numbers = json.loads(numbers_path.read_text()) if numbers_path.exists() else {}
    numbers["blender"] = bpy.app.version_string
    if "compare" in a.parts:
        compare.render(a.names[0], 16, lambda sc: R.configure_cycles(sc, samples=1,
                                                                     denoise=True))
        rows = [compare_row(name, a.res, numbers) for name in a.names]
        D.write_png(a.out / "compare.png", D.column(rows, 10), bits=7)
    if "plot" in a.parts:
        D.write_png(a.out / "error_vs_time.png", error_vs_time(a.names[0], a.res, numbers))
    if "maps" in a.parts:
        maps, pattern = gallery_maps.figures(numbers)
        D.write_png(a.out / "rsm_maps.png", maps)
        D.write_png(a.out / "sampling.png", pattern)
    if "gui" in a.parts:
        gui_shots(a.out, numbers)
    numbers["seconds"] = time.perf_counter() - start
    numbers_path.write_text(json.dumps(numbers, indent=1))
    sizes = {p.name: p.stat().st_size // 1024 for p in sorted(a.out.glob("*.png"))}
    print(f"wrote {a.out}: " + ", ".join(f"{k} {v} KB" for k, v in sizes.items())
          + f" ({sum(sizes.values())} KB) in {numbers['seconds'] / 60:.1f} min")


if __name__ == "__main__":
    main()
