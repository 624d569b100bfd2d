"""The installable extension zip: manifest policy, build, contents, and installing it.

Builds with scripts/build_extension.py (wheels are cached in the git-ignored ./wheels/).
Install checks run in fresh subprocesses, because BLENDER_USER_RESOURCES must be set
before bpy is imported and other tests in this process import bpy.

The last test needs a real Blender binary: BLENDER=/path/to/blender. It must see this
machine's /tmp at the same path (e.g. a chroot wrapper with /tmp bind-mounted).
"""
from __future__ import annotations

import copy
import importlib.util
import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path, PurePosixPath

import pytest

from tests.devkit import ROOT as REPO
SCRIPT = REPO / "scripts" / "build_extension.py"
MODULE = "bl_ext.user_default.rsm_vsm"

_spec = importlib.util.spec_from_file_location("build_extension", SCRIPT)
be = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(be)

BLENDER_EXT = be.find_blender_ext()
BEXT = be.load_blender_ext(BLENDER_EXT)
TAGS = be.valid_tags_file(BLENDER_EXT)


def _manifest() -> dict:
    return be.read_manifest(REPO)


def _build(out: Path, *args: str) -> None:
    """Run the build script; skip only when wheels are missing and PyPI is unreachable."""
    manifest = _manifest()
    platform = args[args.index("--platform") + 1] if "--platform" in args else None
    needed = [w for w in manifest["wheels"]
              if platform is None or platform in be.wheel_info(w, BEXT)["platforms"]]
    cached = all(be._wheel_ok(REPO / w) for w in needed)
    proc = subprocess.run([sys.executable, str(SCRIPT), "--output-dir", str(out), *args],
                          capture_output=True, text=True, cwd=REPO, timeout=600)
    if proc.returncode == be.EXIT_WHEELS_MISSING and not cached:
        pytest.skip("PyPI unreachable and no cached wheels in wheels/: " + proc.stderr.strip()[-400:])
    assert proc.returncode == 0, proc.stdout + proc.stderr


@pytest.fixture(scope="module")
def linux_zip(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ext_linux")
    _build(out, "--platform", "linux-x64")
    path = out / "rsm_vsm-0.1.0-linux_x64.zip"
    assert path.is_file(), sorted(out.iterdir())
    return path


def _zip_manifest(path: Path) -> dict:
    with zipfile.ZipFile(path) as zf:
        data = tomllib.loads(zf.read("blender_manifest.toml").decode("utf-8"))
    return data


def _effective(data: dict) -> dict:
    """What Blender reads: [build.generated] replaces platforms/wheels (blender_ext.py)."""
    data = copy.deepcopy(data)
    BEXT.pkg_manifest_dict_apply_build_generated_table(data)
    return data


# --- manifest ---------------------------------------------------------------------------

def test_manifest_fields():
    m = _manifest()
    assert m["schema_version"] == "1.0.0"
    assert (m["id"], m["name"], m["version"], m["type"]) == ("rsm_vsm", "RSM + VSM", "0.1.0", "add-on")
    assert len(m["tagline"]) <= 64 and m["tagline"][-1].isalnum()
    assert m["license"] == ["SPDX:GPL-3.0-or-later"]
    assert m["blender_version_min"] == "4.2.13"  # 4.2.0 installs the cp313 wheels (test_versions)
    assert m["platforms"] == ["linux-x64", "windows-x64", "macos-arm64", "macos-x64"]
    assert m["maintainer"]
    # Blender's own validator agrees (strict, as `build` uses it).
    assert not isinstance(BEXT.pkg_manifest_from_dict_and_validate_all_errros(
        copy.deepcopy(m), from_repo=False, strict=True), list)
    valid_tags = BEXT.pkg_manifest_tags_load_valid_map(str(TAGS))["add-on"]
    assert m["tags"] and set(m["tags"]) <= set(valid_tags)


def test_manifest_wheels_follow_policy():
    m = _manifest()
    assert be.check_policy(m, BEXT) == []
    # Cross-check with Blender's own per-platform wheel filter: each platform gets exactly
    # one moderngl and one glcontext per Python it supports, at the pinned versions.
    for platform in m["platforms"]:
        names = [Path(w).name.split("-") for w in BEXT.paths_filter_wheels_by_platform(m["wheels"], platform)]
        got = sorted((n[2], n[0], n[1]) for n in names)
        mgl, glc = ("5.12.0", "3.0.0") if platform == "macos-x64" else ("5.13.0", "3.1.0")
        pys = ["cp311"] if platform == "macos-x64" else ["cp311", "cp313"]
        assert got == sorted([(py, "glcontext", glc) for py in pys] + [(py, "moderngl", mgl) for py in pys]), platform


@pytest.mark.parametrize("mutate, expect", [
    (lambda w: [x for x in w if "cp313-cp313-win" not in x or "glcontext" not in x], "windows-x64 cp313 glcontext"),
    (lambda w: [x.replace("moderngl-5.12.0", "moderngl-5.13.0") for x in w], "macos-x64 cp311 moderngl"),
    (lambda w: w + ["./wheels/moderngl-5.12.0-cp313-cp313-macosx_10_13_x86_64.whl"], "macos-x64 cp313 moderngl"),
])
def test_policy_check_catches_drift(mutate, expect):
    m = _manifest()
    m["wheels"] = mutate(list(m["wheels"]))
    errors = be.check_policy(m, BEXT)
    assert any(e.startswith(expect) for e in errors), errors


# --- the linux zip ----------------------------------------------------------------------

def test_zip_validates(linux_zip):
    proc = subprocess.run([sys.executable, str(BLENDER_EXT), "validate", str(linux_zip), "--valid-tags", str(TAGS)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_zip_contents(linux_zip):
    with zipfile.ZipFile(linux_zip) as zf:
        names = [n for n in zf.namelist() if not n.endswith("/")]
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert any(n.startswith("rsm_engine/render/") for n in names)
    assert any(n.startswith("rsm_engine/blender/") for n in names), "bridge missing from the zip"
    assert any(PurePosixPath(n).match("shaders/*.glsl") for n in names)
    # Every shipped source file of the add-on is in the zip.
    for folder in ("rsm_engine", "shaders"):
        for f in (REPO / folder).rglob("*"):
            if f.is_file() and "__pycache__" not in f.parts and f.suffix != ".pyc":
                assert f.relative_to(REPO).as_posix() in names
    # Nothing from development.
    for n in names:
        parts = PurePosixPath(n).parts
        assert parts[0] not in {"tests", "scripts", "docs", "out", "build", ".ci", ".venv", ".git"}, n
        assert "__pycache__" not in parts and not n.endswith(".pyc") and not any(p.startswith(".") for p in parts), n
    allowed_top = {"blender_manifest.toml", "__init__.py", "rsm_engine", "shaders", "wheels", "LICENSE"}
    assert {PurePosixPath(n).parts[0] for n in names} <= allowed_top, \
        "new top-level path in the zip: ship it on purpose (allowed_top) or exclude it in [build]"
    # Exactly the linux wheels, cp311 + cp313, moderngl + glcontext.
    wheels = sorted(PurePosixPath(n).name for n in names if n.startswith("wheels/"))
    assert [(w.split("-")[0], w.split("-")[2]) for w in wheels] == [
        ("glcontext", "cp311"), ("glcontext", "cp313"), ("moderngl", "cp311"), ("moderngl", "cp313")]
    assert all("manylinux" in w and w.endswith("x86_64.whl") for w in wheels)
    # Its manifest (as Blender reads it) lists just these.
    eff = _effective(_zip_manifest(linux_zip))
    assert eff["platforms"] == ["linux-x64"]
    assert sorted(PurePosixPath(w).name for w in eff["wheels"]) == wheels
    # Everything else in the zip's manifest is the repo's manifest.
    src = _manifest()
    for key in ("platforms", "wheels", "build"):
        src.pop(key)
        eff.pop(key)
    assert eff == src


def test_full_build_splits_platforms(tmp_path):
    """The release build: four zips, each with only its own platform's wheels."""
    _build(tmp_path)
    zips = sorted(p.name for p in tmp_path.glob("*.zip"))
    assert zips == sorted(f"rsm_vsm-0.1.0-{p}.zip" for p in ("linux_x64", "windows_x64", "macos_arm64", "macos_x64"))
    markers = {"linux_x64": "manylinux", "windows_x64": "win_amd64", "macos_arm64": "arm64", "macos_x64": "x86_64"}
    for platform, marker in markers.items():
        path = tmp_path / f"rsm_vsm-0.1.0-{platform}.zip"
        with zipfile.ZipFile(path) as zf:
            wheels = sorted(n[len("wheels/"):] for n in zf.namelist() if n.startswith("wheels/"))
        assert wheels and all(marker in w for w in wheels), (platform, wheels)
        assert len(wheels) == (2 if platform == "macos_x64" else 4), (platform, wheels)
        eff = _effective(_zip_manifest(path))
        assert eff["platforms"] == [platform.replace("_", "-")]
        assert sorted(PurePosixPath(w).name for w in eff["wheels"]) == wheels


# --- installing it ----------------------------------------------------------------------

# Runs in a fresh interpreter: argv = zip, phase ("install" | "restart" | "render"), png path.
_PROBE = r'''
import json, sys
zip_path, phase, png = sys.argv[1:4]
import bpy, addon_utils
out = {}
if phase == "install":
    out["install"] = sorted(bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True))
else:
    # pip bpy does not load userprefs on import, so enable it as a new session would.
    addon_utils.enable("''' + MODULE + r'''", default_set=True)
out["module"] = getattr(sys.modules.get("''' + MODULE + r'''"), "__file__", None)
# RenderSettings.bl_rna...enum_items only lists the static item (BLENDER_EEVEE) in 5.0.1;
# assigning the engine is Blender's own check that it is registered.
render = bpy.context.scene.render
try:
    render.engine = "RSM_VSM"
    out["engine"] = render.engine
except TypeError as ex:
    out["engine"] = str(ex)
import moderngl
out["moderngl"] = moderngl.__file__
if phase == "render" and out["engine"] == "RSM_VSM":
    render.resolution_x, render.resolution_y, render.resolution_percentage = 32, 24, 100
    render.image_settings.file_format = "PNG"
    render.filepath = png
    bpy.ops.render.render(write_still=True)
    px = bpy.data.images.load(png).pixels[:]
    lum = [px[i] + px[i + 1] + px[i + 2] for i in range(0, len(px), 4)]
    out["lum_min"], out["lum_max"] = min(lum), max(lum)
print("RESULT " + json.dumps(out))
'''


def _probe(zip_path: Path, phase: str, tmp: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["BLENDER_USER_RESOURCES"] = str(tmp / "user")
    proc = subprocess.run([sys.executable, "-c", _PROBE, str(zip_path), phase, str(tmp / "probe.png")],
                          capture_output=True, text=True, cwd=tmp, env=env, timeout=600)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(lines[-1][len("RESULT "):])


@pytest.fixture(scope="module")
def installed(linux_zip, tmp_path_factory):
    """The linux zip installed into a fresh Blender user dir by bpy's own operator."""
    tmp = tmp_path_factory.mktemp("bpy_user")
    return tmp, _probe(linux_zip, "install", tmp)


def test_install_zip_into_pip_bpy(installed):
    tmp, first = installed
    user = tmp / "user"
    assert first["install"] == ["FINISHED"]
    assert first["module"] == str(user / "extensions/user_default/rsm_vsm/__init__.py")
    site = user / "extensions/.local/lib/python3.11/site-packages"
    assert (site / "moderngl").is_dir() and (site / "glcontext").is_dir()  # bundled wheels extracted
    assert first["engine"] == "RSM_VSM", first["engine"]


def test_installed_zip_uses_bundled_moderngl(linux_zip, installed):
    # A new session: the extension's moderngl (from the cp311 wheel) wins over the venv's.
    tmp, _ = installed
    again = _probe(linux_zip, "restart", tmp)
    assert again["engine"] == "RSM_VSM", again["engine"]
    site = tmp / "user/extensions/.local/lib/python3.11/site-packages"
    assert again["moderngl"].startswith(str(site)), again["moderngl"]


def test_installed_zip_renders(linux_zip, installed):
    tmp, _ = installed
    result = _probe(linux_zip, "render", tmp)
    assert result["engine"] == "RSM_VSM", result["engine"]
    assert result["lum_max"] - result["lum_min"] > 0.05, result  # not a blank frame


# --- a real Blender binary (BLENDER=/path/to/blender) -------------------------------------

@pytest.mark.skipif(not (os.environ.get("BLENDER") and os.access(os.environ["BLENDER"], os.X_OK)),
                    reason="set BLENDER to a Blender executable to run the binary install/render test")
def test_install_and_render_with_blender_binary(linux_zip, tmp_path):
    blender = os.environ["BLENDER"]
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"), HOME=str(tmp_path / "home"))
    (tmp_path / "home").mkdir()

    def run(*args):
        proc = subprocess.run([blender, *args], capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
        assert proc.returncode == 0, f"{args}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
        return proc.stdout

    blend, png = tmp_path / "f.blend", tmp_path / "frame_0001.png"
    # Built by that Blender itself: a 5.0 .blend may not open in an older Blender.
    # The cube wears Blender's colour grid through an Image Texture node (read by UV).
    run("-b", "--factory-startup", "--python-expr",
        "import bpy; r = bpy.context.scene.render; "
        "r.resolution_x, r.resolution_y, r.resolution_percentage = 64, 48, 100; "
        "img = bpy.data.images.new('Grid', 256, 256); img.generated_type = 'COLOR_GRID'; "
        "img.pack(); m = bpy.data.materials['Material']; m.use_nodes = True; "
        "t = m.node_tree.nodes.new('ShaderNodeTexImage'); t.image = img; "
        "m.node_tree.links.new(t.outputs['Color'], "
        "m.node_tree.nodes['Principled BSDF'].inputs['Base Color']); "
        f"bpy.ops.wm.save_as_mainfile(filepath={str(blend)!r})")
    run("--command", "extension", "install-file", "-r", "user_default", "-e", str(linux_zip))
    # -E fails (exit 1) if the add-on did not load, instead of falling back to EEVEE.
    out = run("-b", str(blend), "-E", "RSM_VSM", "-o", str(tmp_path / "frame_####"), "-F", "PNG", "-f", "1")
    assert "Saved:" in out and png.is_file(), out[-3000:]
    assert "does not render" not in out, out[-3000:]  # the texture was read
    stats = run("-b", "--factory-startup", "--python-expr",
                f"import bpy; px = bpy.data.images.load({str(png)!r}).pixels[:]; "
                "lum = [px[i] + px[i + 1] + px[i + 2] for i in range(0, len(px), 4)]; "
                "hue = [max(px[i:i + 3]) - min(px[i:i + 3]) for i in range(0, len(px), 4)]; "
                "print('LUM', min(lum), max(lum), max(hue))")
    lo, hi, chroma = map(float, next(ln for ln in stats.splitlines()
                                     if ln.startswith("LUM")).split()[1:])
    assert hi - lo > 0.05, (lo, hi)
    # The colour grid, not a grey cube (0.28; Cycles 0.29 on this file: the default Principled
    # BSDF's specular reflects the white light and grey world over it; a grey cube gives 0)
    assert chroma > 0.2, chroma
