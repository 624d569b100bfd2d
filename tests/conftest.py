"""Shared test setup.

- The repo root goes on sys.path (core tests ``import rsm_engine.render``).
- Blender's user resources live in a throw-away directory, set before bpy is imported.
- The ``addon`` fixture enables the add-on from this source tree as an extension, the way
  Blender loads an installed one: a local repository ``rsm_dev`` whose ``rsm_vsm`` folder
  links to the shipped paths of the repo, so the module is ``bl_ext.rsm_dev.rsm_vsm`` and
  every import inside it is relative. (Installing the built zip is tested in
  test_extension_package.py, in subprocesses.)
"""
from __future__ import annotations

import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

if "bpy" not in sys.modules:
    _USER = tempfile.mkdtemp(prefix="rsm_vsm_blender_user_")
    os.environ["BLENDER_USER_RESOURCES"] = _USER
    atexit.register(shutil.rmtree, _USER, True)

DEV_REPO = "rsm_dev"
ADDON = f"bl_ext.{DEV_REPO}.rsm_vsm"
_SHIPPED = ("blender_manifest.toml", "__init__.py", "rsm_engine", "shaders", "LICENSE")


def _dev_repo_dir() -> Path:
    import bpy
    return Path(bpy.utils.user_resource('EXTENSIONS')) / DEV_REPO


def _ensure_dev_repo():
    import bpy
    repo_dir = _dev_repo_dir()
    pkg = repo_dir / "rsm_vsm"
    if not pkg.is_dir():
        pkg.mkdir(parents=True)
        for name in _SHIPPED:
            if (ROOT / name).exists():
                (pkg / name).symlink_to(ROOT / name)
    repos = bpy.context.preferences.extensions.repos
    if not any(r.module == DEV_REPO for r in repos):
        repos.new(name="rsm_vsm source", module=DEV_REPO, custom_directory=str(repo_dir),
                  source='USER')


def enable_addon():
    """Enable the source-tree add-on (idempotent); returns its module."""
    import addon_utils
    _ensure_dev_repo()
    loaded_default, loaded_state = addon_utils.check(ADDON)
    if not loaded_state:
        errors = []
        mod = addon_utils.enable(ADDON, default_set=True, handle_error=errors.append)
        assert mod is not None and not errors, f"could not enable {ADDON}: {errors}"
    return sys.modules[ADDON]


def disable_addon():
    import addon_utils
    addon_utils.disable(ADDON, default_set=True)


@pytest.fixture(scope="module")
def renderer():
    """One renderer core (its own GL context) for a module's core tests."""
    pytest.importorskip("moderngl")
    from rsm_engine.render.renderer import Renderer
    r = Renderer()
    yield r
    r.release()


@pytest.fixture
def addon():
    """The enabled add-on module (``bl_ext.rsm_dev.rsm_vsm``)."""
    return enable_addon()


def reset_startup_scene(empty=False):
    """Blender's factory startup file (cube, light, camera), or an empty one, with the
    preferences and so the add-on kept (read_factory_settings would reset them)."""
    import bpy
    bpy.ops.wm.read_homefile(use_empty=empty, use_factory_startup=True)
    return enable_addon()


def read_exr(path):
    """Channels of an uncompressed scanline OpenEXR (single- or multi-part), as Blender
    writes it with ``exr_codec = 'NONE'``: {channel name: (H, W) float32}, rows bottom-up
    like Blender's render result. Enough to check passes without OpenImageIO."""
    import struct

    import numpy as np

    data = Path(path).read_bytes()

    def header(pos):
        attrs = {}
        while data[pos] != 0:
            end = data.index(b"\0", pos)
            name, pos = data[pos:end].decode(), end + 1
            end = data.index(b"\0", pos)
            pos = end + 1
            size = struct.unpack_from("<i", data, pos)[0]
            attrs[name] = data[pos + 4:pos + 4 + size]
            pos += 4 + size
        return attrs, pos + 1

    def channels(raw):
        out, p = [], 0
        while raw[p] != 0:
            end = raw.index(b"\0", p)
            out.append((raw[p:end].decode(), struct.unpack_from("<i", raw, end + 1)[0]))
            p = end + 17
        return out

    magic, version = struct.unpack_from("<ii", data, 0)
    assert magic == 20000630 and not version & 0x200, "not a scanline OpenEXR"
    multipart = bool(version & 0x1000)
    headers, pos = [], 8
    while True:
        attrs, pos = header(pos)
        headers.append(attrs)
        if not multipart:
            break
        if data[pos] == 0:
            pos += 1
            break
    parts = []
    for attrs in headers:
        assert attrs["compression"][0] == 0, "compressed OpenEXR: save with exr_codec='NONE'"
        x0, y0, x1, y1 = struct.unpack("<4i", attrs["dataWindow"])
        parts.append((channels(attrs["channels"]), x1 - x0 + 1, y1 - y0 + 1, y0))
    pos += sum(8 * h for _, _, h, _ in parts)  # offset tables
    out = {n: np.zeros((h, w), np.float32) for ch, w, h, _ in parts for n, _ in ch}
    for _ in range(sum(h for _, _, h, _ in parts)):
        part = 0
        if multipart:
            part = struct.unpack_from("<i", data, pos)[0]
            pos += 4
        y, size = struct.unpack_from("<ii", data, pos)
        pos += 8
        chans, w, _, y0 = parts[part]
        q = pos
        for name, ptype in chans:  # scanline data is stored channel by channel
            dt = np.dtype({0: "<u4", 1: "<f2", 2: "<f4"}[ptype])
            out[name][y - y0] = np.frombuffer(data, dt, w, q)
            q += w * dt.itemsize
        pos += size
    return {n: a[::-1] for n, a in out.items()}


def setup_render(scene, width=64, height=48, samples=64, shadow_map_size=256):
    """Small, fast RSM_VSM settings for tests, with our light passes on (tests read them)."""
    scene.render.engine = 'RSM_VSM'
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = width, height, 100
    scene.rsm_vsm.samples = samples
    scene.rsm_vsm.shadow_map_size = shadow_map_size
    for view_layer in scene.view_layers:
        ours = view_layer.rsm_vsm
        ours.use_pass_direct = ours.use_pass_indirect = ours.use_pass_shadow = True


def render_exr(scene, path, multilayer=True):
    """Render the scene's current frame to an uncompressed float EXR and read it back."""
    import bpy
    im = scene.render.image_settings
    if hasattr(im, "media_type"):  # Blender 5.0 splits multilayer out as a media type
        im.media_type = 'MULTI_LAYER_IMAGE' if multilayer else 'IMAGE'
    im.file_format = 'OPEN_EXR_MULTILAYER' if multilayer else 'OPEN_EXR'
    im.exr_codec = 'NONE'
    im.color_depth = '32'
    scene.render.filepath = str(path)
    assert bpy.ops.render.render(write_still=True) == {'FINISHED'}
    return read_exr(path)
