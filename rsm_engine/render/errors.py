"""Exceptions the renderer core raises; the Blender bridge turns each into one report."""


class RenderError(RuntimeError):
    """A frame could not be rendered; the message is meant for the user."""


class GLUnavailableError(RenderError):
    """No OpenGL context could be created (EGL missing, driver too old)."""


class ShaderCompileError(RenderError):
    """A GLSL stage failed to compile or link; the message names the file and line."""


class RenderCancelled(Exception):
    """The host asked to stop (Esc in Blender); not an error."""
