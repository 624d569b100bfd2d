#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""A stand-in for the ``blender`` executable, built on the pip ``bpy`` module.

pip's bpy (Blender as a Python module) has no ``blender`` executable, so the farm templates
cannot be run with it as they are. This script takes the command-line arguments farm jobs
use, in Blender's order (left to right: a .blend loads when it is reached, ``-f``/``-a``
render when they are reached), and behaves as Blender does for them:

    python scripts/farm/bpy_blender.py -b scene.blend -E RSM_VSM -o /out/frame_#### -F OPEN_EXR -f 1
    python scripts/farm/bpy_blender.py -b scene.blend -E RSM_VSM -s 1 -e 10 -a
    python scripts/farm/bpy_blender.py --command extension install-file -r user_default -e x.zip

It prints Blender's ``Saved: '…'`` and ``Time: …`` lines (Flamenco and Deadline read them)
and exits non-zero where Blender does: a .blend that cannot be read, ``-E`` naming an engine
that is not registered, a frame the engine failed (its ``Error:`` report). Add-ons come from
the user preferences in ``BLENDER_USER_RESOURCES`` (unless ``--factory-startup``), as in
Blender. It is a test tool: a real farm runs a real Blender.

Supported: -b, -noaudio, -y, -Y, --factory-startup, --addons, --python-use-system-env,
-E, -o, -F, -x, -t, -s, -e, -j, -f (N, A..B, lists), -a, --python-expr, --python,
--python-exit-code, -v, ``--`` and ``--command extension install-file [-r R] [-e] ZIP``.
"""
from __future__ import annotations

import os
import sys
import time
import traceback

# -F names Blender accepts (BKE_imtype_from_arg) for the formats a farm writes.
FORMATS = {"EXR": "OPEN_EXR", "MULTILAYER": "OPEN_EXR_MULTILAYER", "RAWTGA": "TARGA_RAW",
           "TGA": "TARGA"}
NO_VALUE = {"-b", "--background", "-noaudio", "-y", "--enable-autoexec", "-Y",
            "--disable-autoexec", "--python-use-system-env", "--factory-startup", "-a",
            "--render-anim"}


class BlenderExit(Exception):
    """Stop here with this exit status (after printing what Blender would)."""

    def __init__(self, code: int, message: str = ""):
        super().__init__(message)
        self.code = code


def clock(seconds: float) -> str:
    """Blender's ``MM:SS.ss`` form of a duration."""
    minutes, rest = divmod(seconds, 60.0)
    return f"{int(minutes):02d}:{rest:05.2f}"


def parse_frames(spec: str) -> list:
    """``-f`` values: ``7``, ``1..5``, ``1,3,8..10`` (Blender's notation)."""
    frames = []
    for part in spec.split(","):
        a, sep, b = part.strip().partition("..")
        try:
            lo = int(a)
            hi = int(b) if sep else lo
        except ValueError:
            raise BlenderExit(1, f"Error: frame range '{spec}' is not N, A..B or a list of them")
        frames.extend(range(lo, hi + 1))
    return frames


class Session:
    """The state Blender keeps while it walks its arguments."""

    def __init__(self, bpy):
        self.bpy = bpy
        self.python_exit_code = 0
        self.times = {}
        keep = bpy.app.handlers.persistent  # loading a .blend drops other handlers
        bpy.app.handlers.render_pre.append(keep(self._mark("pre")))
        bpy.app.handlers.render_post.append(keep(self._mark("post")))
        bpy.app.handlers.render_write.append(keep(lambda *_: self._written()))

    @property
    def scene(self):
        return self.bpy.context.scene

    def _mark(self, name):
        def handler(*_):
            self.times[name] = time.perf_counter()
        return handler

    def _written(self):
        now = time.perf_counter()
        total = now - self.times.get("pre", now)
        saving = now - self.times.get("post", now)
        print(f"Time: {clock(total)} (Saving: {clock(saving)})\n", flush=True)

    def load(self, path):
        if not os.path.isfile(path):
            raise BlenderExit(1, f'Error: Cannot read file "{os.path.abspath(path)}": '
                                 f'No such file or directory')
        try:
            self.bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path))
        except RuntimeError as e:
            raise BlenderExit(1, f'Error: Cannot read file "{path}": {str(e).strip()}')

    def engine(self, name):
        try:
            self.scene.render.engine = name
        except TypeError:
            raise BlenderExit(1, f"Error: engine not found '{name}'")

    def image_format(self, name):
        name = FORMATS.get(name, name)
        settings = self.scene.render.image_settings
        if hasattr(settings, "media_type"):  # Blender 5.0: multilayer is a media type
            settings.media_type = ('MULTI_LAYER_IMAGE' if name == "OPEN_EXR_MULTILAYER"
                                   else 'IMAGE')
        try:
            settings.file_format = name
        except TypeError:
            raise BlenderExit(1, f"Error: Format '{name}' is not supported")

    def render(self, frames=None):
        """Render ``frames`` (or the scene's range, as ``-a``) and write them as Blender's
        ``-f``/``-a`` do: the engine's own ``Error:`` report fails the run."""
        scene = self.scene
        start, end, step = scene.frame_start, scene.frame_end, scene.frame_step
        runs = [(start, end, step)] if frames is None else [(f, f, 1) for f in frames]
        try:
            for a, b, s in runs:
                scene.frame_start, scene.frame_end, scene.frame_step = a, b, s
                self.bpy.ops.render.render(animation=True)
        except RuntimeError:  # the engine's Error: report is printed already
            raise BlenderExit(1)
        finally:
            scene.frame_start, scene.frame_end, scene.frame_step = start, end, step

    def python(self, source, name):
        try:
            exec(compile(source, name, "exec"), {"__name__": "__main__", "__file__": name})
        except SystemExit as e:
            if e.code not in (None, 0):
                raise BlenderExit(e.code if isinstance(e.code, int) else 1, str(e.code))
        except Exception:
            traceback.print_exc()
            if self.python_exit_code:
                raise BlenderExit(self.python_exit_code)


def install_extension(bpy, args) -> int:
    """``--command extension install-file [-r REPO] [-e] [--no-prefs] ZIP``."""
    if args[:2] != ["extension", "install-file"]:
        print(f"Error: this stand-in only runs 'extension install-file', not {args[:2]}")
        return 1
    repo, enable, prefs, files = "user_default", False, True, []
    rest = iter(args[2:])
    for arg in rest:
        if arg in ("-r", "--repo"):
            repo = next(rest, repo)
        elif arg in ("-e", "--enable"):
            enable = True
        elif arg == "--no-prefs":
            prefs = False
        else:
            files.append(os.path.abspath(arg))
    for path in files:
        if not os.path.isfile(path):
            print(f'FATAL_ERROR File "{path}" not found')
            return 1
        result = bpy.ops.extensions.package_install_files(
            filepath=path, repo=repo, enable_on_install=enable)
        if result != {'FINISHED'}:
            print(f'FATAL_ERROR Installing "{path}" failed: {sorted(result)}')
            return 1
    if prefs and enable:
        bpy.ops.wm.save_userpref()
    return 0


def run(argv) -> int:
    args = list(argv)
    user_args = args[:args.index("--")] if "--" in args else args
    import bpy
    sys.argv = [sys.argv[0], *args]
    if user_args[:1] == ["--command"]:
        return install_extension(bpy, user_args[1:])
    print(f"Blender {bpy.app.version_string} (bpy module stand-in)", flush=True)
    if "--factory-startup" not in user_args:
        # pip bpy starts with factory settings; Blender reads the user's preferences (and
        # so enables their add-ons) unless told not to.
        bpy.ops.wm.read_userpref()
    session = Session(bpy)
    rest = iter(user_args)
    for arg in rest:
        value = None
        if arg.startswith("-") and arg not in NO_VALUE and arg not in ("-v", "--version"):
            value = next(rest, None)
            if value is None:
                raise BlenderExit(1, f"Error: {arg} needs a value")
        if arg in NO_VALUE and arg not in ("-a", "--render-anim"):
            continue
        if arg in ("-v", "--version"):
            return 0
        if not arg.startswith("-"):
            session.load(arg)
        elif arg in ("-E", "--engine"):
            session.engine(value)
        elif arg in ("-o", "--render-output"):
            session.scene.render.filepath = value
        elif arg in ("-F", "--render-format"):
            session.image_format(value)
        elif arg in ("-x", "--use-extension"):
            session.scene.render.use_file_extension = value != "0"
        elif arg in ("-t", "--threads"):
            session.scene.render.threads_mode = 'AUTO' if value == "0" else 'FIXED'
            session.scene.render.threads = max(1, int(value))
        elif arg in ("-s", "--frame-start"):
            session.scene.frame_start = int(value)
        elif arg in ("-e", "--frame-end"):
            session.scene.frame_end = int(value)
        elif arg in ("-j", "--frame-jump"):
            session.scene.frame_step = int(value)
        elif arg in ("-f", "--render-frame"):
            session.render(parse_frames(value))
        elif arg in ("-a", "--render-anim"):
            session.render()
        elif arg == "--python-expr":
            session.python(value, "<string>")
        elif arg == "--python":
            with open(value, encoding="utf-8") as f:
                session.python(f.read(), value)
        elif arg == "--python-exit-code":
            session.python_exit_code = int(value)
        elif arg == "--addons":
            import addon_utils
            for module in filter(None, value.split(",")):
                addon_utils.enable(module, default_set=False)
        else:
            raise BlenderExit(1, f"Error: the bpy stand-in does not know the argument {arg}")
    return 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        code = run(argv)
    except BlenderExit as e:
        if str(e):
            print(str(e), flush=True)
        code = e.code
    print("\nBlender quit", flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
