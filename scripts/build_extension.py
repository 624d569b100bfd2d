#!/usr/bin/env python3
"""Build the installable Blender extension zips (one per platform) into build/.

    python scripts/build_extension.py                      # all four platforms
    python scripts/build_extension.py --platform linux-x64 # one platform, quick
    python scripts/build_extension.py --offline            # never call pip

The wheel list in blender_manifest.toml is the single source of truth: this script
checks it against the version policy below, downloads the listed files that are
missing from ./wheels/ (unmodified, from PyPI, via pip), then runs Blender's own
extension tool (bl_pkg/cli/blender_ext.py, shipped with the pip bpy module, so no
Blender binary is needed) to build and validate each zip. Prints the zip paths.

Exit status: 0 ok, 1 bad manifest / build / validation, 3 wheels missing and not
downloadable (offline, or PyPI unreachable).
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
MANIFEST = "blender_manifest.toml"
EXIT_WHEELS_MISSING = 3

# Version policy the manifest's `wheels` must follow. cp311 = Blender 4.2-5.0,
# cp313 = Blender 5.1+. Intel macs only get cp311 and older pins: moderngl 5.12.0 /
# glcontext 3.0.0 are the last releases with macosx x86_64 wheels.
PACKAGES = ("moderngl", "glcontext")
PYTHONS = {"cp311": "3.11", "cp313": "3.13"}
PLATFORM_PYTHONS = {
    "linux-x64": ("cp311", "cp313"),
    "windows-x64": ("cp311", "cp313"),
    "macos-arm64": ("cp311", "cp313"),
    "macos-x64": ("cp311",),
}
PINS = {"moderngl": "5.13.0", "glcontext": "3.1.0"}
PINS_BY_PLATFORM = {"macos-x64": {"moderngl": "5.12.0", "glcontext": "3.0.0"}}

# Top-level things never worth copying into a one-platform staging tree (the
# manifest's paths_exclude_pattern decides what enters the zip; this only saves time).
STAGE_SKIP = {".git", ".venv", "build", "out", "wheels", ".cache", ".pytest_cache", ".hypothesis"}


class BuildError(Exception):
    def __init__(self, msg: str, code: int = 1):
        super().__init__(msg)
        self.code = code


def find_blender_ext(explicit: str | None = None) -> Path:
    """Blender's extension tool, from the installed bpy module (found without importing it)."""
    if explicit := explicit or os.environ.get("BLENDER_EXT"):
        path = Path(explicit)
        if not path.is_file():
            raise BuildError(f"blender_ext.py not found at {path}")
        return path
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise BuildError("the bpy module is not installed for this Python, so Blender's extension "
                         "tool cannot be found; pass --blender-ext <bl_pkg/cli/blender_ext.py>")
    candidates = []
    for root in spec.submodule_search_locations:
        candidates += Path(root).glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py")
    if not candidates:
        raise BuildError(f"no bl_pkg/cli/blender_ext.py under {list(spec.submodule_search_locations)}")
    # Newest Blender version directory ("5.0", "4.2", ...) wins.
    return max(candidates, key=lambda p: tuple(int(x) for x in re.findall(r"\d+", p.parents[4].name)))


def load_blender_ext(path: Path):
    """Import blender_ext.py as a module, to reuse Blender's wheel -> platform mapping."""
    spec = importlib.util.spec_from_file_location("_rsm_vsm_blender_ext", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def valid_tags_file(blender_ext: Path) -> Path | None:
    # bl_pkg/cli/blender_ext.py -> scripts/modules/_bpy_internal/extensions/tags.py
    path = blender_ext.parents[3] / "modules" / "_bpy_internal" / "extensions" / "tags.py"
    return path if path.is_file() else None


def read_manifest(source: Path) -> dict:
    path = source / MANIFEST
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except (OSError, tomllib.TOMLDecodeError) as ex:
        raise BuildError(f"cannot read {path}: {ex}")


def wheel_info(wheel: str, bext) -> dict:
    """`./wheels/moderngl-5.13.0-cp311-cp311-win_amd64.whl` -> name, version, tags, Blender platforms."""
    parts = Path(wheel).name[:-len(".whl")].split("-")
    name, version, py_tag, abi_tag, plat_tag = parts[0], parts[1], parts[-3], parts[-2], parts[-1]
    platforms = set()
    for tag in plat_tag.split("."):
        platforms.update(bext.blender_platforms_from_wheel_platform(tag))
    return {"path": wheel, "file": Path(wheel).name, "name": name, "version": version,
            "python": py_tag, "abi": abi_tag, "platform_tags": plat_tag.split("."),
            "platforms": sorted(platforms)}


def check_policy(manifest: dict, bext) -> list[str]:
    """Errors where the manifest's wheels differ from the version policy (empty = agrees)."""
    errors = []
    platforms = manifest.get("platforms") or []
    if sorted(platforms) != sorted(PLATFORM_PYTHONS):
        errors.append(f"platforms is {platforms}, expected {list(PLATFORM_PYTHONS)}")
    wheels = [wheel_info(w, bext) for w in manifest.get("wheels") or []]
    for w in wheels:
        if not w["path"].startswith("./wheels/"):
            errors.append(f"{w['path']}: wheels must live in ./wheels/")
        if w["python"] not in PYTHONS or len(w["platforms"]) != 1:
            errors.append(f"{w['file']}: expected one CPython {list(PYTHONS)} wheel for one platform")
    for platform, pythons in PLATFORM_PYTHONS.items():
        pins = PINS_BY_PLATFORM.get(platform, PINS)
        for py in PYTHONS:
            for name in PACKAGES:
                found = [w for w in wheels if w["name"] == name and w["python"] == py
                         and platform in w["platforms"]]
                versions = sorted(w["version"] for w in found)
                want = [pins[name]] if py in pythons else []
                if versions != want:
                    errors.append(f"{platform} {py} {name}: manifest has {versions or 'none'}, "
                                  f"policy wants {want or 'none'}")
    return errors


def download_missing(source: Path, wheels: list[dict], offline: bool) -> None:
    """Fetch each listed wheel that ./wheels/ lacks, exactly as named in the manifest."""
    missing = [w for w in wheels if not _wheel_ok(source / w["path"])]
    if not missing:
        return
    if offline:
        names = "\n  ".join(w["file"] for w in missing)
        raise BuildError(f"--offline, but {len(missing)} wheel(s) are missing from "
                         f"{source / 'wheels'}:\n  {names}\nrun once without --offline to download them",
                         EXIT_WHEELS_MISSING)
    (source / "wheels").mkdir(exist_ok=True)
    for w in missing:
        py = w["python"]
        cmd = [sys.executable, "-m", "pip", "download", "--only-binary=:all:", "--no-deps",
               "--disable-pip-version-check", "--quiet", "--retries", "2", "--timeout", "20",
               "--python-version", PYTHONS[py], "--implementation", "cp", "--abi", w["abi"]]
        for tag in w["platform_tags"]:
            cmd += ["--platform", tag]
        with tempfile.TemporaryDirectory() as tmp:
            cmd += ["-d", tmp, f"{w['name']}=={w['version']}"]
            print(f"downloading {w['file']}", flush=True)
            proc = subprocess.run(cmd, capture_output=True, text=True)
            got = Path(tmp) / w["file"]
            if proc.returncode != 0 or not got.is_file():
                listing = sorted(p.name for p in Path(tmp).iterdir())
                raise BuildError(f"pip could not download {w['file']} (PyPI unreachable?)\n"
                                 f"pip exit {proc.returncode}, got {listing}\n{proc.stderr.strip()[-2000:]}",
                                 EXIT_WHEELS_MISSING)
            shutil.move(str(got), source / w["path"])


def _wheel_ok(path: Path) -> bool:
    return path.is_file() and zipfile.is_zipfile(path)


def _toml_list(values: list[str]) -> str:
    return "[\n" + "".join(f'  "{v}",\n' for v in values) + "]"


def stage_one_platform(source: Path, stage: Path, manifest: dict, platform: str, wheels: list[dict]) -> None:
    """Copy of the source whose manifest declares only `platform` and its wheels.

    blender_ext's --split-platforms needs every listed wheel on disk; a one-platform
    manifest lets a quick (test) build download only that platform's wheels."""
    def skip_top_level(directory, names):
        return [n for n in names if Path(directory) == source and n in STAGE_SKIP]
    shutil.copytree(source, stage, ignore=skip_top_level)
    (stage / "wheels").mkdir()
    keep = [w for w in wheels if platform in w["platforms"]]
    for w in keep:
        shutil.copy2(source / w["path"], stage / w["path"])
    text = (source / MANIFEST).read_text(encoding="utf-8")
    text, n1 = re.subn(r"^platforms\s*=\s*\[[^\]]*\]", f'platforms = ["{platform}"]', text, count=1, flags=re.M)
    text, n2 = re.subn(r"^wheels\s*=\s*\[[^\]]*\]", "wheels = " + _toml_list([w["path"] for w in keep]),
                       text, count=1, flags=re.M)
    (stage / MANIFEST).write_text(text, encoding="utf-8")
    staged = read_manifest(stage)
    if (n1, n2) != (1, 1) or staged.get("platforms") != [platform] or \
            staged.get("wheels") != [w["path"] for w in keep] or \
            {k: v for k, v in staged.items() if k not in ("platforms", "wheels")} != \
            {k: v for k, v in manifest.items() if k not in ("platforms", "wheels")}:
        raise BuildError(f"could not rewrite {MANIFEST} for {platform} alone "
                         "(keep `platforms = [...]` and `wheels = [...]` as top-level arrays)")


def run_blender_ext(blender_ext: Path, *args: str) -> None:
    proc = subprocess.run([sys.executable, str(blender_ext), *args], capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"blender_ext.py {args[0]} failed (exit {proc.returncode}):\n"
                         f"{(proc.stdout + proc.stderr).strip()}")


def build(source: Path, output_dir: Path, platform: str | None = None, offline: bool = False,
          blender_ext: Path | None = None) -> list[Path]:
    """Check the manifest, fetch wheels, build and validate. Returns the zip paths."""
    source = source.resolve()
    output_dir = output_dir.resolve()
    blender_ext = blender_ext or find_blender_ext()
    bext = load_blender_ext(blender_ext)
    manifest = read_manifest(source)
    if errors := check_policy(manifest, bext):
        raise BuildError(f"{MANIFEST} wheels disagree with the policy in {Path(__file__).name}:\n  "
                         + "\n  ".join(errors))
    platforms = manifest["platforms"]
    if platform is not None and platform not in platforms:
        raise BuildError(f"unknown platform {platform!r}, choose one of {platforms}")
    if not (source / "__init__.py").is_file():
        raise BuildError(f"{source / '__init__.py'} is missing: the add-on cannot be packaged without it")
    wheels = [wheel_info(w, bext) for w in manifest["wheels"]]
    wanted = [w for w in wheels if platform is None or platform in w["platforms"]]
    download_missing(source, wanted, offline)

    output_dir.mkdir(parents=True, exist_ok=True)
    tags = valid_tags_file(blender_ext)
    tag_args = ["--valid-tags", str(tags)] if tags else []
    with tempfile.TemporaryDirectory() as tmp:
        build_source = source
        if platform is not None:
            build_source = Path(tmp) / "src"
            stage_one_platform(source, build_source, manifest, platform, wheels)
        run_blender_ext(blender_ext, "build", "--source-dir", str(build_source),
                        "--output-dir", str(output_dir), "--split-platforms", *tag_args)
    zips = [output_dir / f"{manifest['id']}-{manifest['version']}-{p.replace('-', '_')}.zip"
            for p in ([platform] if platform else platforms)]
    for z in zips:
        if not z.is_file():
            raise BuildError(f"blender_ext.py build did not produce {z}")
        run_blender_ext(blender_ext, "validate", str(z), *tag_args)
    return zips


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--output-dir", type=Path, default=REPO / "build", help="default: <repo>/build")
    parser.add_argument("--platform", help="build only this platform (e.g. linux-x64)")
    parser.add_argument("--offline", action="store_true", help="fail instead of downloading missing wheels")
    parser.add_argument("--source-dir", type=Path, default=REPO, help="extension root (default: this repo)")
    parser.add_argument("--blender-ext", help="path to bl_pkg/cli/blender_ext.py (default: from the bpy module)")
    args = parser.parse_args(argv)
    try:
        blender_ext = find_blender_ext(args.blender_ext)
        zips = build(args.source_dir, args.output_dir, args.platform, args.offline, blender_ext)
    except BuildError as ex:
        print(f"error: {ex}", file=sys.stderr)
        return ex.code
    for z in zips:
        print(f"{z}  ({z.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
