"""Light maps read back to numpy: Renderer.capture_light_maps' arrays and the debug passes'
(composite.py)."""
import numpy as np

from .light_maps import RSM_ATTACHMENTS, LightMaps


def light_map_arrays(maps: LightMaps) -> dict:
    """The maps as numpy arrays (cube maps stack 6 faces in GL order), under the names
    Renderer.capture_light_maps returns: 'position', 'normal', 'flux' (the local samples'
    map), 'far_position', 'far_normal', 'far_flux' (the global samples'), 'moments', and
    where the local map keeps both layers (light_maps.BOTH_LAYERS) 'other_position',
    'other_normal', 'other_flux' (its clusters' other layer; zero where they have one)."""
    textures = {**{name: getattr(maps.local_rsm, name) for name in RSM_ATTACHMENTS},
                **{"far_" + name: getattr(maps.global_rsm, name) for name in RSM_ATTACHMENTS},
                **{"other_" + name: texture
                   for name, texture in zip(RSM_ATTACHMENTS, maps.local_rsm.other_layer)},
                "moments": maps.moments}
    return {name: read_texture(texture, maps.view.cube, 2 if name == "moments" else 4)
            for name, texture in textures.items()}


def read_texture(texture, cube: bool, components: int) -> np.ndarray:
    """A square float texture as (edge, edge, components), or a cube map as (6, ...)."""
    edge = texture.size[0]
    faces = [texture.read(f) for f in range(6)] if cube else [texture.read()]
    arrays = [np.frombuffer(b, np.float32).reshape(edge, edge, components) for b in faces]
    return np.stack(arrays) if cube else arrays[0].copy()
