"""Plain scene description handed to the renderer core.

Everything here is numpy and dataclasses: no ``bpy``. The Blender bridge fills it from an
evaluated depsgraph; tests build it by hand. Units are Blender's: metres, Watts for point,
spot and area lights, W/m^2 for the sun, linear scene-referred colour.

Conventions
- Matrices are 4x4 float, row-major numpy, column vectors (``world = M @ local``), exactly
  as ``mathutils.Matrix`` prints them (``np.array(obj.matrix_world)``).
- Lights shine down their local -Z axis, as in Blender.
- Image rows are bottom-up (row 0 is the bottom of the frame), as in Blender's render
  result ``rect``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LIGHT_TYPES = ("POINT", "SUN", "SPOT", "AREA")
OCCLUSION_METHODS = ("VOXELS", "SCREEN")  # Settings.occlusion_method
AREA_SHAPES = ("SQUARE", "RECTANGLE", "DISK", "ELLIPSE")


@dataclass
class Mesh:
    """Triangle mesh in object space. Vertices are corners: split where normals differ."""

    name: str
    positions: np.ndarray  # (V, 3) float32
    normals: np.ndarray  # (V, 3) float32
    indices: np.ndarray  # (T, 3) uint32
    material_indices: np.ndarray  # (T,) uint32, slot index into Instance.materials
    uvs: np.ndarray | None = None  # (V, 2) float32 texture coordinates, for ImageTextures
    # (V, 4) float32: the UV map's tangent (xyz, object space) and the bitangent's sign, as
    # Blender's calc_tangents (MikkTSpace) gives them, for normal maps
    tangents: np.ndarray | None = None

    def __post_init__(self):
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float32).reshape(-1, 3)
        self.normals = np.ascontiguousarray(self.normals, dtype=np.float32).reshape(-1, 3)
        self.indices = np.ascontiguousarray(self.indices, dtype=np.uint32).reshape(-1, 3)
        mat = np.asarray(self.material_indices, dtype=np.uint32).reshape(-1)
        if mat.size == 0 and len(self.indices):
            mat = np.zeros(len(self.indices), np.uint32)
        self.material_indices = np.ascontiguousarray(mat)
        if len(self.positions) != len(self.normals):
            raise ValueError(f"Mesh '{self.name}': {len(self.positions)} positions but "
                             f"{len(self.normals)} normals")
        if self.uvs is not None:
            self.uvs = np.ascontiguousarray(self.uvs, dtype=np.float32).reshape(-1, 2)
            if len(self.uvs) != len(self.positions):
                raise ValueError(f"Mesh '{self.name}': {len(self.positions)} positions but "
                                 f"{len(self.uvs)} UVs")
        if self.tangents is not None:
            self.tangents = np.ascontiguousarray(self.tangents, dtype=np.float32).reshape(-1, 4)
            if len(self.tangents) != len(self.positions):
                raise ValueError(f"Mesh '{self.name}': {len(self.positions)} positions but "
                                 f"{len(self.tangents)} tangents")
        if len(self.material_indices) != len(self.indices):
            raise ValueError(f"Mesh '{self.name}': {len(self.indices)} triangles but "
                             f"{len(self.material_indices)} material indices")
        if len(self.indices) and int(self.indices.max()) >= len(self.positions):
            raise ValueError(f"Mesh '{self.name}': triangle index out of range")


@dataclass
class ImageTexture:
    """An image a material's base colour is read from at the mesh's UVs: (H, W, 3 or 4),
    row 0 at the bottom (the order of Blender's Image.pixels). float32 pixels are linear;
    uint8 pixels are 8-bit values, sRGB-encoded when ``srgb`` (the GPU decodes them when
    sampling, and builds the mipmaps in linear light). Alpha, where there is one, is linear
    (straight, not premultiplied): a material's cut-out may read it (Material.alpha_texture)."""

    name: str
    pixels: np.ndarray
    interpolation: str = "Linear"  # Blender's names: "Linear" or "Closest"
    extension: str = "REPEAT"  # "REPEAT", or "EXTEND" (the edge texels continue)
    srgb: bool = False

    def __post_init__(self):
        px = np.asarray(self.pixels)
        if px.ndim != 3 or px.shape[2] not in (3, 4) or not px.size:
            raise ValueError(f"Image '{self.name}': pixels must be (H, W, 3 or 4), "
                             f"not {px.shape}")
        if px.dtype != np.uint8:
            px = np.nan_to_num(px.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
            self.srgb = False
        self.pixels = np.ascontiguousarray(px)

    def linear(self, step=1) -> np.ndarray:
        """Linear float RGB of every ``step``-th texel in each direction."""
        px = self.pixels[::step, ::step, :3]
        if px.dtype != np.uint8:
            return px
        c = np.arange(256) / 255.0
        table = (np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
                 if self.srgb else c).astype(np.float32)
        return table[px]

    def mean_gray(self) -> float:
        """The mean of gray(), from a few thousand texels: a material's plain value where an
        image drives a float input."""
        step = max(1, int(np.sqrt(self.pixels.shape[0] * self.pixels.shape[1] / 4096)))
        return float(np.mean(self.linear(step) @ GRAY_WEIGHTS))


ALPHA_CLIP = 0.5  # alpha under which a surface is cut out (surface.glsl's)
# Blender's Color -> Float conversion (Cycles' linear_rgb_to_gray: the scene's luminance,
# Rec.709 in Blender's configuration); surface.glsl's gray().
GRAY_WEIGHTS = np.array([0.2126, 0.7152, 0.0722], np.float32)


@dataclass
class Material:
    """A surface for direct light: Blender's Principled BSDF inputs (docs/materials.md), or
    with ``glossy_weight`` > 0 a Glossy BSDF mixed with a diffuse of ``base_color``. The
    defaults are a Lambertian surface (Specular IOR Level 0: no specular lobe at all)."""

    name: str = "Material"
    base_color: tuple = (0.8, 0.8, 0.8)  # linear albedo (with a texture: its mean)
    emission_color: tuple = (0.0, 0.0, 0.0)  # with emission_texture: the image's mean
    emission_strength: float = 0.0
    base_color_texture: ImageTexture | None = None  # replaces base_color where drawn
    # Images into Roughness and Metallic (their colour's gray(), as Blender converts it):
    # they replace the values where drawn, which then hold their means.
    roughness_texture: ImageTexture | None = None
    metallic_texture: ImageTexture | None = None
    # A tangent-space Normal Map node's image (Non-Color) and Strength, on the mesh's
    # tangents (Mesh.tangents; none: the normal is left as it is)
    normal_texture: ImageTexture | None = None
    normal_strength: float = 1.0
    # Alpha: a cut-out where it is under ALPHA_CLIP (the G-buffer and the light maps leave
    # those points out), from alpha_texture's alpha channel (an image's Alpha into the
    # input; 1 where it has none) or else the plain value
    alpha: float = 1.0
    alpha_texture: ImageTexture | None = None
    # A Bump node on an image's height (its colour's gray()) into the Normal (after the
    # normal map where it feeds the Bump's Normal): Strength, Distance (negative: Invert)
    # and Filter Width (pixels) as Blender's sockets
    bump_texture: ImageTexture | None = None
    bump_strength: float = 1.0
    bump_distance: float = 0.001
    bump_filter_width: float = 0.1
    # An image into Emission Color (an Emission shader's Color), times emission_strength:
    # it replaces emission_color where drawn
    emission_texture: ImageTexture | None = None
    # Principled BSDF (Blender's socket values)
    roughness: float = 0.5
    metallic: float = 0.0
    ior: float = 1.5
    specular_ior_level: float = 0.0  # 0: no specular lobe (Blender's default is 0.5)
    specular_tint: tuple = (1.0, 1.0, 1.0)
    coat_weight: float = 0.0
    coat_roughness: float = 0.03
    coat_ior: float = 1.5
    coat_tint: tuple = (1.0, 1.0, 1.0)
    multiscatter: bool = True  # Distribution: Multiscatter GGX (Blender's default) or GGX
    # A Glossy BSDF (no Fresnel) of this colour and roughness, weighted by glossy_weight (a
    # Mix Shader's factor; 1: the Glossy BSDF alone), besides a diffuse of base_color; the
    # Principled inputs above are then unused.
    glossy_color: tuple = (0.8, 0.8, 0.8)
    glossy_weight: float = 0.0

    @property
    def emission(self) -> np.ndarray:
        return np.asarray(self.emission_color, np.float32) * np.float32(self.emission_strength)

    @property
    def emits(self) -> bool:
        return bool(np.any(self.emission > 0) or (self.emission_texture is not None
                                                  and self.emission_strength > 0))

    @property
    def images(self) -> tuple:
        """The images the material reads."""
        return tuple(t for t in (self.base_color_texture, self.roughness_texture,
                                 self.metallic_texture, self.normal_texture,
                                 self.alpha_texture, self.emission_texture,
                                 self.bump_texture)
                     if t is not None)

    @property
    def varies(self) -> bool:
        """An image drives an input of the closures: they are set up per pixel."""
        return self.roughness_texture is not None or self.metallic_texture is not None

    @property
    def has_cutout(self) -> bool:
        """Some of the surface is cut out (an image's alpha, or a plain alpha under the
        threshold: then all of it)."""
        return self.alpha_texture is not None or self.alpha < ALPHA_CLIP

    @property
    def is_glossy_bsdf(self) -> bool:
        return self.glossy_weight > 0.0

    @property
    def has_specular(self) -> bool:
        """Whether any GGX lobe is there (Cycles builds none for Specular IOR Level 0 and no
        metal, coat or glossy)."""
        if self.is_glossy_bsdf:
            return True
        if self.is_metal or self.coat_weight > 1e-5:
            return True
        return self.specular_ior_level > 0.0 and self.ior != 1.0

    @property
    def has_metal_tint(self) -> bool:
        """A metal with Specular Tint: its F82 Fresnel needs a term of its own."""
        return (not self.is_glossy_bsdf and self.is_metal
                and any(min(float(t), 1.0) != 1.0 for t in self.specular_tint[:3]))

    @property
    def is_metal(self) -> bool:
        """Metallic somewhere: the plain value, or an image into it."""
        return self.metallic > 1e-5 or self.metallic_texture is not None

    @property
    def has_coat(self) -> bool:
        return not self.is_glossy_bsdf and self.coat_weight > 1e-5


@dataclass
class Instance:
    """One placement of a mesh. Many instances may share one Mesh (drawn instanced)."""

    mesh: int  # index into Scene.meshes
    matrix: np.ndarray  # (4, 4) object-to-world
    materials: tuple = ()  # slot -> index into Scene.materials; empty or out of range -> default
    cast_shadow: bool = True  # Blender's visible_shadow
    visible_camera: bool = True
    name: str = ""


@dataclass
class Light:
    type: str  # one of LIGHT_TYPES
    matrix: np.ndarray  # (4, 4) object-to-world; position is the translation, -Z the direction
    color: tuple = (1.0, 1.0, 1.0)
    power: float = 1000.0  # W (point, spot, area) or W/m^2 (sun strength); the bridge folds
    # in exposure and an un-normalized area light's size, see docs/light_units.md
    spot_size: float = 0.785398  # full cone angle, radians (Blender's spot_size)
    spot_blend: float = 0.15
    cast_shadow: bool = True  # Blender's use_shadow
    radius: float = 0.0  # Blender's shadow_soft_size (point, spot), metres
    angle: float = 0.0  # sun: Blender's angle, the sun disc's angular diameter, radians
    area: float = 0.0  # area light: its surface, m^2 (soft shadows as a disc of that area)
    shape: str = "SQUARE"  # area light: Blender's shape, one of AREA_SHAPES
    size: tuple = (0.0, 0.0)  # area light: its extent along local X and Y in world metres (a
    # disk's or ellipse's diameters); (0, 0): a point cosine emitter at its centre
    soft_falloff: bool = True  # Blender's use_soft_falloff: intensity * d^2 / (d^2 + r^2)
    shadow_map_size: int = 0  # 0: use Settings.shadow_map_size
    blur_radius: float = -1.0  # < 0: use Settings.blur_radius
    name: str = "Light"

    @property
    def position(self) -> np.ndarray:
        return np.asarray(self.matrix, np.float64)[:3, 3]

    @property
    def direction(self) -> np.ndarray:
        """Unit vector the light shines along (local -Z in world space)."""
        d = -np.asarray(self.matrix, np.float64)[:3, 2]
        n = np.linalg.norm(d)
        return d / n if n > 0 else np.array([0.0, 0.0, -1.0])


@dataclass
class Camera:
    view_matrix: np.ndarray  # (4, 4) world-to-view (inverse of the camera's matrix_world)
    projection_matrix: np.ndarray  # (4, 4) OpenGL clip-space projection
    clip_start: float = 0.1
    clip_end: float = 100.0

    @property
    def is_ortho(self) -> bool:
        return abs(float(np.asarray(self.projection_matrix)[3, 3]) - 1.0) < 1e-6


@dataclass
class World:
    color: tuple = (0.0, 0.0, 0.0)  # background radiance, also the uniform ambient light


@dataclass
class Scene:
    camera: Camera
    meshes: list = field(default_factory=list)
    instances: list = field(default_factory=list)
    materials: list = field(default_factory=list)
    lights: list = field(default_factory=list)
    world: World = field(default_factory=World)


@dataclass
class Settings:
    """Render settings; defaults are the physically meaningful ones."""

    resolution: tuple = (640, 360)  # (width, height) in pixels
    samples: int = 400  # RSM samples per gathered pixel
    sample_radius: float = 0.2  # r_max as a fraction of the RSM width (scripts/sample_study.py)
    local_fraction: float = 0.5  # share of samples near the pixel's RSM projection; the
    # rest spread over the whole map (see shaders/indirect.frag)
    indirect_strength: float = 1.0  # 1.0 = physically one diffuse bounce
    indirect_downscale: int = 4  # indirect light is gathered on a grid 1/N of the frame
    indirect_occlusion: bool = True  # each sample's path is tested for occlusion; off:
    # the bounce passes through objects (the RSM paper's approximation)
    occlusion_method: str = "VOXELS"  # OCCLUSION_METHODS: world space, through a voxel grid
    # of the shadow casters, or screen space, behind what the camera sees (docs/design.md)
    occlusion_thickness: float = 0.5  # SCREEN: metres behind a seen surface that still block
    voxel_resolution: int = 256  # VOXELS: voxels along the longest side of the casters'
    # bounding box (32-512); the voxel edge is that side / resolution
    small_frame_boost: bool = True  # small frames gather on a finer grid, with more samples
    # and marched segments per pixel (frame.MIN_GRID_ROWS ...); off for interactive frames
    shadow_map_size: int = 1024
    bounce_map_size: int = 512  # RSM edge the local samples read (reduced from the light's
    # map, flux kept); the global samples read one 4x coarser (light_maps.GLOBAL_MAP_DIVISOR)
    blur_radius: float = 1.0  # VSM Gaussian blur radius in shadow-map texels
    soft_shadows: bool = True  # penumbrae from each light's size (direct.frag), on the blur
    # area lights and spot lights with a radius: depth maps from this many points over the
    # emitter (a square number, up to 16), whose tests are averaged; 1: one map (PCSS)
    soft_shadow_samples: int = 16
    light_bleed_reduction: float = 0.2
    min_variance: float = 1e-6
    film_samples: int = 9  # samples a pixel where edges are (film.py); 1: the centre only,
    # unfiltered (the viewport's first frame, files from before the film). 9, not 8: nine
    # rooks keep the centre on their own middle row and column (docs/fidelity.md)
    filter_size: float = 1.5  # px, Blender's render.filter_size: the film's
    # Blackman-Harris window reaches this far from the pixel centre along each axis
    antialiasing: int = 1  # supersampling: render pixels per output pixel and axis (1-4)
    film_transparent: bool = False
    debug_rsm: bool = False  # also return the first shadow light's flux buffer
    debug_shadow_depth: bool = False  # ... and its shadow map's depths (ShadowDepth)
    passes: tuple = ()  # names of the passes to read back; empty: all of them
    # One pass of a progressive frame, (residue, modulus): the gather takes only the
    # samples i with i % modulus == residue in each sample set, scaled by the modulus. Passes
    # over a partition of the residues, averaged with weights 1 / modulus, give the frame of
    # all samples (the viewport's accumulation); (0, 1) is the whole frame.
    sample_pass: tuple = (0, 1)
