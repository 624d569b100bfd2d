"""The headless OpenGL context and the shader program cache.

One standalone context per Renderer, created on first use. On Linux it is EGL, so it works
under ``blender -b`` with no display; elsewhere the platform default. Shaders come from the
``shaders/`` folder at the extension root, one file a stage, with ``#include "x.glsl"``.
"""
from __future__ import annotations

import os
import re
import sys
from pathlib import Path

from .errors import GLUnavailableError, ShaderCompileError

SHADER_DIR = Path(__file__).resolve().parents[2] / "shaders"
GLSL_VERSION = "#version 410 core"  # OpenGL 4.1 core: macOS's ceiling
MIN_GL_VERSION = 410

# Tests force a failure through this variable to check the error path end to end.
BACKEND_ENV = "RSM_VSM_GL_BACKEND"

_EGL_HELP = (
    "Install the EGL and Mesa packages (Debian/Ubuntu: apt install libegl1 libegl-mesa0 "
    "libgl1-mesa-dri; Fedora: dnf install mesa-libEGL mesa-dri-drivers) or a GPU driver "
    "that provides EGL (NVIDIA: libnvidia-egl)."
)


def default_backend() -> str | None:
    forced = os.environ.get(BACKEND_ENV)
    if forced:
        return forced
    return "egl" if sys.platform.startswith("linux") else None


def create_context():
    """A standalone GL >= 4.1 context, or one GLUnavailableError saying what to install."""
    try:
        import moderngl
    except ImportError as exc:  # the extension bundles the wheel; a dev checkout may not
        raise GLUnavailableError(
            f"The Python module 'moderngl' is missing ({exc}). Install the RSM + VSM "
            "extension zip for your platform, which bundles it, or 'pip install moderngl'."
        ) from exc
    backend = default_backend()
    forced = os.environ.get(BACKEND_ENV)
    kwargs = {"standalone": True, "require": MIN_GL_VERSION}
    if backend:
        kwargs["backend"] = backend
    try:
        ctx = moderngl.create_context(**kwargs)
    except Exception as exc:  # glcontext raises plain Exceptions with terse texts
        where = f"the '{backend}' backend" if backend else "the platform's default backend"
        if forced:
            fix = f"Unset the environment variable {BACKEND_ENV} (it forces '{forced}')."
        elif backend == "egl":
            fix = _EGL_HELP
        else:
            fix = "Update the graphics driver to one with OpenGL 4.1 or later."
        raise GLUnavailableError(
            f"Could not create an OpenGL {MIN_GL_VERSION // 100}.{MIN_GL_VERSION % 100 // 10} "
            f"context with {where}: {exc}. {fix}"
        ) from exc
    return ctx


_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
# A #line marker inside a group the preprocessor skips is skipped too, so the one that
# follows an include in a false #ifdef is lost: the marker is repeated after each line that
# closes or switches a group, where the preprocessor reads it again.
_GROUP_END = re.compile(r'^\s*#\s*(endif|else|elif)\b')


def load_source(name: str, defines: dict | None = None) -> tuple[str, list[str]]:
    """GLSL text of one stage with includes expanded and ``#line`` markers, plus the list
    of file names indexed by the ``#line`` source numbers, for readable compile errors."""
    files: list[str] = []

    def expand(fname: str, depth: int = 0) -> list[str]:
        if depth > 8:
            raise ShaderCompileError(f"{fname}: #include nested too deep")
        path = SHADER_DIR / fname
        try:
            text = path.read_text()
        except OSError as exc:
            raise ShaderCompileError(f"Shader file {path} cannot be read: {exc}") from exc
        files.append(fname)
        index = len(files) - 1
        out = [f"#line 1 {index}"]
        for lineno, line in enumerate(text.splitlines(), 1):
            match = _INCLUDE.match(line)
            if match:
                out += expand(match.group(1), depth + 1)
                out.append(f"#line {lineno + 1} {index}")
            else:
                out.append(line)
                if _GROUP_END.match(line):
                    out.append(f"#line {lineno + 1} {index}")
        return out

    head = [GLSL_VERSION] + [f"#define {k} {v}" for k, v in sorted((defines or {}).items())]
    body = expand(name)
    return "\n".join(head + body) + "\n", files


_ERROR_LOCATION = re.compile(r"(\d+):(\d+)\(\d+\)|(\d+)\((\d+)\)")


def _readable(message: str, files_by_stage: dict) -> str:
    """Replace GLSL 'source:line' locations with 'file.glsl:line'."""
    for stage, files in files_by_stage.items():
        def repl(m):
            src, line = (m.group(1), m.group(2)) if m.group(1) else (m.group(3), m.group(4))
            idx = int(src)
            return f"{files[idx]}:{line}" if idx < len(files) else m.group(0)
        if stage in message or len(files_by_stage) == 1:
            message = _ERROR_LOCATION.sub(repl, message)
    return message


class Programs:
    """Compiles each (vertex, fragment, defines) combination once per context."""

    def __init__(self, ctx):
        self.ctx = ctx
        self._cache: dict = {}

    def get(self, vertex: str, fragment: str, **defines):
        key = (vertex, fragment, tuple(sorted(defines.items())))
        program = self._cache.get(key)
        if program is None:
            vs, vs_files = load_source(vertex, defines)
            fs, fs_files = load_source(fragment, defines)
            try:
                program = self.ctx.program(vertex_shader=vs, fragment_shader=fs)
            except Exception as exc:
                text = str(exc)
                stage_files = {"vertex_shader": vs_files, "fragment_shader": fs_files}
                for stage, files in stage_files.items():
                    if stage in text:
                        text = _readable(text, {stage: files})
                raise ShaderCompileError(
                    f"GLSL program {vertex} + {fragment} failed to build:\n{text.strip()}"
                ) from exc
            self._cache[key] = program
        return program

    def release(self):
        for program in self._cache.values():
            program.release()
        self._cache.clear()
