"""Renderer core: plain scene description in, float32 passes out. Never imports bpy."""
from .errors import GLUnavailableError, RenderCancelled, RenderError, ShaderCompileError
from .scene import (Camera, ImageTexture, Instance, Light, Material, Mesh, Scene, Settings,
                    World)

__all__ = [
    "Camera", "ImageTexture", "Instance", "Light", "Material", "Mesh", "Scene", "Settings",
    "World",
    "RenderError", "GLUnavailableError", "ShaderCompileError", "RenderCancelled",
]
