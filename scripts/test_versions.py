#!/usr/bin/env python3
"""Version matrix: the built extension zip, installed and rendering in each Blender line.

    python scripts/test_versions.py                  # blender_version_min, 4.2, 4.5 LTS, 5.0
    python scripts/test_versions.py --versions 4.2.23 5.0.1
    python scripts/test_versions.py --blender /usr/local/bin/blender-trixie   # + a binary

For every Blender line with a bpy wheel for Python 3.11, and for the manifest's
blender_version_min, it makes a venv under .cache/versions/ (git-ignored; about 1 GB each,
made once), builds the linux zip with scripts/build_extension.py and installs it with
Blender's own extension install (``bpy.ops.extensions.package_install_files``, in a fresh
BLENDER_USER_RESOURCES), then renders four fidelity scenes (tests/devkit/scenes: the
Cornell box, which is also the demo scene, the sun room, the shadow shapes and the textured
Suzanne under a sun: 8-bit sRGB images) at 128 px
with the default settings. Each frame is checked against
- the Cycles one-bounce reference rendered by the same Blender (tests/devkit/reference.py,
  cached per version): its rRMSE must stay within CYCLES_DELTA of 5.0's;
- the frame 5.0 renders: rRMSE within BASELINE_TOLERANCE (the same scene data and
  extraction; what is left is last bits of Blender's geometry and the GL driver).
A Blender binary (--blender) gets a row too; it must see /tmp at the same path (the files are
staged there). Prints a table (Markdown) and exits 1 if a check fails. CI tests only the
project's bpy (5.0): each wheel is ~300 MB, so the matrix runs before a release.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CACHE = ROOT / ".cache" / "versions"
# Each line's newest wheel, and the manifest's blender_version_min (read below). 4.2.0 fails:
# it installs the cp313 wheels into Python 3.11 (no per-Python wheel filter before 4.2.x).
VERSIONS = ("4.2.23", "4.5.17", "5.0.1")
BASELINE = "5.0.1"
SCENES = ("cornell_spot", "sun_room", "shadow_shapes", "textured_sun")  # cornell_spot is the
# demo scene; textured_sun has image textures (8-bit sRGB: image_levels.frag on each GL)
RES = 128
MODULE = "bl_ext.user_default.rsm_vsm"
# Measured (README, "Tested with"; 2026-12-24): the pip wheels 4.2-4.5 render 5.0's frames to
# rRMSE <= 4e-5 on the same Mesa (the textured Suzanne; 1.4e-5 the Cornell box); Debian's
# 4.3.2 binary on Mesa 25.0 (5.0 here: Mesa 22.3) differs by 0.002 on the Cornell box (0.015
# on 2026-12-22), at wall seams and one corner. Errors against each version's
# Cycles stay within 0.0014 of 5.0's. A broken light, unit or material is far beyond both.
BASELINE_TOLERANCE = 0.03  # rRMSE of a frame against 5.0's frame of the same scene
CYCLES_DELTA = 0.005  # |rRMSE vs its own Cycles - 5.0's rRMSE vs 5.0's Cycles|


# --------------------------------------------------------------------------- worker side
# Runs inside each Blender (a venv's bpy, or a binary's --python): needs only bpy + numpy.

def worker(argv) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--zip", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--root", required=True, help="folder holding tests/devkit")
    p.add_argument("--refs", required=True, help="this Blender's Cycles reference cache")
    args = p.parse_args(argv)
    out = Path(args.out)
    sys.path.insert(0, args.root)
    import bpy  # first: it puts Blender's own modules (addon_utils) on sys.path
    import addon_utils
    import numpy as np

    result = {"version": bpy.app.version_string, "python": sys.version.split()[0], "scenes": {}}
    installed = bpy.ops.extensions.package_install_files(
        filepath=args.zip, repo="user_default", enable_on_install=True)
    result["install"] = sorted(installed)
    if not addon_utils.check(MODULE)[1] and addon_utils.enable(MODULE, default_set=True) is None:
        print(f"Error: {MODULE} is not enabled after installing the zip ({result['install']})")
        return 1
    from tests.devkit import metrics, reference, scenes
    reference.CACHE = Path(args.refs)  # one per Blender: reference() drops other hashes
    for name in SCENES:
        scenes.build(name, RES)
        sc = bpy.context.scene
        reference.configure_ours(sc)
        px, seconds = reference.render_to_array(sc)
        np.save(out / f"{name}.npy", px)
        entry = {"seconds": seconds, "finite": bool(np.isfinite(px).all()),
                 "spread": float(px.max() - px.min())}
        if name in scenes.SCENES:  # all of them, as long as they are fidelity scenes
            entry["rrmse_cycles"] = metrics.rrmse(px, reference.reference(name, RES, "onebounce"))
        result["scenes"][name] = entry
    (out / "result.json").write_text(json.dumps(result, indent=1))
    return 0


# --------------------------------------------------------------------------- driver side

class RunFailed(Exception):
    """A command failed; the message is its last error line."""


def _run(cmd, **kw):
    print("+", " ".join(str(c) for c in cmd), flush=True)
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout[-4000:] + proc.stderr[-4000:])
        text = (proc.stdout + proc.stderr).splitlines()
        first = [ln for ln in text if ln.lstrip().startswith(("ERROR", "Error:"))]  # the cause
        lines = first[:1] or [ln for ln in text if "Error" in ln][-1:]
        raise RunFailed(lines[0].strip() if lines else f"exit status {proc.returncode}")
    return proc


def manifest_min_version() -> str:
    import tomllib
    with open(ROOT / "blender_manifest.toml", "rb") as f:
        return tomllib.load(f)["blender_version_min"]


def venv_python(version: str) -> Path:
    """A venv with bpy==version under .cache/versions/ (made once)."""
    venv = CACHE / f"bpy-{version}"
    python = venv / "bin" / "python"
    stamp = venv / ".bpy-installed"
    if not stamp.exists():
        base = shutil.which("python3.11") or sys.executable
        _run([base, "-m", "venv", "--clear", venv])
        _run([python, "-m", "pip", "install", "-q", f"bpy=={version}"])
        stamp.write_text(version)
    return python


def build_zip() -> Path:
    out = CACHE / "build"
    shutil.rmtree(out, ignore_errors=True)
    _run([sys.executable, ROOT / "scripts" / "build_extension.py", "--platform", "linux-x64",
          "--output-dir", out], cwd=ROOT)
    return next(out.glob("rsm_vsm-*-linux_x64.zip"))


def _clean_env(user: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "BLENDER_"))}
    env["BLENDER_USER_RESOURCES"] = str(user)
    return env


def run_module(version: str, zip_path: Path) -> dict:
    out = CACHE / "runs" / version
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    user = Path(tempfile.mkdtemp(prefix=f"rsm_vsm_user_{version}_"))
    try:
        _run([venv_python(version), Path(__file__).resolve(), "--worker", "--zip", zip_path,
              "--out", out, "--root", ROOT,
              "--refs", CACHE / "references" / version],
             env=_clean_env(user), cwd=out, timeout=3600)
    except RunFailed as e:
        return {"version": version, "error": str(e)}
    finally:
        shutil.rmtree(user, ignore_errors=True)
    return json.loads((out / "result.json").read_text())


def run_binary(blender: str, zip_path: Path) -> dict:
    """The same worker in a Blender binary; everything it reads is staged under /tmp (its
    Cycles references stay in /tmp/rsm_vsm_versions for the next run)."""
    shared = Path("/tmp/rsm_vsm_versions")
    shared.mkdir(exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix="stage_", dir=shared))
    try:
        for folder in ("tests/devkit", "rsm_engine"):  # the Cornell box reads the core's demo
            shutil.copytree(ROOT / folder, stage / folder,
                            ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copy(__file__, stage / "test_versions.py")
        shutil.copy(zip_path, stage / zip_path.name)
        out = stage / "out"
        out.mkdir()
        env = _clean_env(stage / "user")
        env["HOME"] = str(stage / "home")
        _run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python",
              stage / "test_versions.py", "--", "--worker", "--zip", stage / zip_path.name,
              "--out", out, "--root", stage,
              "--refs", shared / "references"],
             env=env, cwd=stage, timeout=3600)
        result = json.loads((out / "result.json").read_text())
        dest = CACHE / "runs" / "binary"
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(out, dest)
        return result
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def compare(rows: dict) -> tuple[list, bool]:
    """Table lines and whether every check passed."""
    import numpy as np
    base = rows[BASELINE]
    ok_all = True
    lines = ["| Blender | Python | Scene | rRMSE vs its Cycles (5.0's) | rRMSE vs 5.0 frame | "
             "Render s | OK |", "|---|---|---|---|---|---|---|"]
    for key, res in rows.items():
        if "error" in res:
            ok_all = False
            lines.append(f"| {res['version']} | - | (all) | {res['error'][:100]} | - | - | NO |")
            continue
        folder = CACHE / "runs" / ("binary" if key == "binary" else key)
        for name in SCENES:
            s = res["scenes"][name]
            px = np.load(folder / f"{name}.npy")
            ref = np.load(CACHE / "runs" / BASELINE / f"{name}.npy")
            vs_base = float(np.sqrt(np.mean((px - ref) ** 2)) / np.sqrt(np.mean(ref ** 2)))
            ok = s["finite"] and s["spread"] > 0.05 and vs_base <= BASELINE_TOLERANCE
            cyc = "-"
            if "rrmse_cycles" in s:
                b = base["scenes"][name]["rrmse_cycles"]
                ok = ok and abs(s["rrmse_cycles"] - b) <= CYCLES_DELTA
                cyc = f"{s['rrmse_cycles']:.4f} ({b:.4f})"
            ok_all &= ok
            label = res["version"] + (" (binary)" if key == "binary" else "")
            lines.append(f"| {label} | {res['python']} | {name} | {cyc} | {vs_base:.2e} | "
                         f"{s['seconds']:.1f} | {'yes' if ok else 'NO'} |")
    return lines, ok_all


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--" in argv:  # inside a Blender binary: our arguments follow "--"
        argv = argv[argv.index("--") + 1:]
    if argv[:1] == ["--worker"]:
        return worker(argv[1:])
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--versions", nargs="+", default=list(VERSIONS),
                   help=f"bpy versions (default: {' '.join(VERSIONS)}; {BASELINE} and the "
                        "manifest's blender_version_min always run)")
    p.add_argument("--blender", help="a Blender binary to add as a row")
    args = p.parse_args(argv)
    wanted = [manifest_min_version(), *args.versions]
    versions = [BASELINE] + [v for v in dict.fromkeys(wanted) if v != BASELINE]
    zip_path = build_zip()
    rows = {v: run_module(v, zip_path) for v in versions}
    if args.blender:
        try:
            rows["binary"] = run_binary(args.blender, zip_path)
        except RunFailed as e:
            rows["binary"] = {"version": f"{args.blender} (binary)", "error": str(e)}
    for key, res in rows.items():
        if res.get("install", ["FINISHED"]) != ["FINISHED"]:
            res["error"] = f"installing the zip returned {res['install']}"
    lines, ok = compare(rows)
    print("\n".join(lines))
    return 0 if ok else 1


if __name__ == "__main__":
    code = main()
    if code:
        sys.exit(code)
