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
