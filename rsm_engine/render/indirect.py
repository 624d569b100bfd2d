"""The bounce: which pixels may interpolate the coarse grid (interpolation_mask.frag) and
the compact list of those that may not, the RSM gather per light (indirect.frag) on the
grid and the list (or densely at full resolution), with its paths tested through the voxel
grid (voxels.py) or the G-buffer's depth, and the denoise that merges the interleaved
sample sets and the marched samples' visibility (denoise.frag), with the list's values put
back at their pixels (scatter.vert)."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from . import light_maps, light_tree, off_plane, pixel_list, sample_gather
from .pixel_list import scatter
from .frame import MAX_MARCH_GROUPS, MAX_SAMPLES, SMALL_FRAME_GROUPS, local_count
from .sampling import set_shifts
from .targets import additive, set_uniforms
from .uniforms import cube_define, footprint, light_uniforms

if TYPE_CHECKING:
    from .frame import Accumulators, Device, Frame
    from .gbuffer import GBuffer
    from .light_maps import LightMaps
    from .targets import Target
    from .voxels import VoxelGrid

GRID_WIDE_PERIOD = 6  # the coarse grid's wider denoise window, 7x7 cells (denoise.frag) ...
GRID_WIDE_SHARE = 0.05  # ... used where it lies within this share of the frame height
# On a grid of fewer than NEAR_MAX_ROWS rows (with Settings.small_frame_boost: such frames
# gather more a cell) the narrow window's outer taps weigh NEAR_OUTER, not a half, where
# its wide ring touches another surface: there a cell is a large piece of the picture and
# the bounce's peak by a contact only a few cells wide (denoise.frag).
NEAR_OUTER = 0.25
NEAR_MAX_ROWS = 80
# On such small frames the listed pixels' plane is fitted over their 3x3 window, not the
# 5x5, where its taps on the pixel's surface weigh at least LIST_NARROW (the centre and two
# edge neighbours: 2): a contact's peak one or two pixels wide (a thin pole's foot) is there
# a large piece of the picture, and the 5x5 spread it over five (docs/design.md "The
# listed pixels' window on small frames"). 0: the 5x5 everywhere.
# The window is in the frame's pixels, so it also wants a frame of under LIST_NARROW_PIXEL_ROWS
# rows: at 256^2 (a 64-row grid too) a pixel is half the piece of the picture, the 5x5's
# spread costs a quarter as much, and the 3x3 lost on 3 of 4 scenes over four sample
# patterns (docs/fidelity.md "The small-frame rules at 256x256").
LIST_NARROW = 1.9
LIST_NARROW_ROWS = NEAR_MAX_ROWS  # scripts/bench_indirect.py: the 3x3's cost on every frame
LIST_NARROW_PIXEL_ROWS = 192
# The visible share's wider window on the grid (share_filter.frag): a Gaussian of radius
# SHARE_RADIUS_SHARE of the grid's rows (sigma half that), 3 to 8 cells (docs/design.md).
SHARE_FILTER = True  # off only where a test or script measures the share without it
SHARE_RADIUS_SHARE = 0.06
MIN_SHARE_RADIUS, MAX_SHARE_RADIUS = 3, 8
SET_SHIFTS = set_shifts().astype(np.float32).tobytes()
# Voxel occlusion (indirect.frag, voxel_trace.glsl): one segment marched per group of
# samples (Frame.march_groups), its ends pushed VOXEL_PUSH voxels off their surfaces along
# the normals and VOXEL_SKIP voxels at either end left untested (docs/design.md).
VOXEL_PUSH = 0.5  # the grid's reach past a surface (voxels.INWARD): 1.0 before it
VOXEL_SKIP = 1.5
# The segment's first CONTACT_REACH voxels from the receiver, which the march does not see,
# tested against the G-buffer (contact_trace.glsl) at the listed pixels and on the grid
# (or densely): a point of it more than CONTACT_BIAS voxels under a seen surface's plane and
# at most CONTACT_THICKNESS voxels behind it along the view is blocked; a pixel runs the
# test only where a surface seen round it rises CREASE_BIAS voxels above its tangent plane
# (crease_near). CONTACT_BIAS was 0.1 voxel, as the gate's, until 2026-12-24 day 5: the
# floor's light that Suzanne's brow, eye sockets and cheeks lose to her own surface within
# 2 voxels went through gaps under 0.1 voxel (4 mm at area_mesh) and her creases were
# 1.055x Cycles' (1.021 at 0; docs/fidelity.md "Suzanne's brow"). SCREEN_CONTACT is
# off only where a script measures without it. CONTACT_ON_GRID: on the grid too, where a
# grid pixel by a crease took an unblocked bounce (Suzanne's ear seam: at 512^2 the pixels
# it changes go 1.25x -> 1.15x Cycles', tests/fidelity/test_contact_on_grid.py); off only
# where a script measures without it (scripts/bench_indirect.py).
SCREEN_CONTACT = True
CONTACT_ON_GRID = True
CONTACT_REACH = 1.5
CONTACT_BIAS = 0.0
CREASE_BIAS = 0.1
CONTACT_THICKNESS = 1.0
LOOP_LIMIT = 65535  # llvmpipe's iterations per shader invocation, all loops together
# The bounce map's NEAR_BLOCK x NEAR_BLOCK texels about a receiver's projection summed
# exactly, not sampled (near_texels.glsl): a cluster's two layers each with its own flux
# (light_maps.BOTH_LAYERS) and, with NEAR_PATCHES, a flat texel whose area is within
# PATCH_WHOLE of its cell's footprint (shrunk to the texel's part) as that patch; 2D maps.
# 3: a texel within 0.5 of the projection wholly, to 1.5 in part (4x4: the same teeth).
NEAR_BLOCK = 3
NEAR_PATCHES = True
PATCH_WHOLE = 0.3
# Defines added to the mask's and the gather's programs: empty but where a script measures
# the passes as they were before issue 14 (scripts/bench.py: THREE_VALID, ONE_FORM_SHIFT).
STUDY_DEFINES: dict = {}


@dataclass(frozen=True)
class PixelList:
    """The pixels the grid cannot serve, gathered as a dense image of their own: a
    rasteriser shades whole pixel blocks, so masking the full frame would save little."""

    count: int
    slots: Target  # per slot: (x, y) of its pixel in the frame; x < 0: an unused slot
    values: Target  # per slot: the gathered irradiance
    points: object  # moderngl.Buffer: (pixel x, y, slot x, y) per listed pixel, to scatter


@dataclass(frozen=True)
class Interpolation:
    """How each full-resolution pixel takes its bounce from the coarse grid."""

    weights: Target  # the usable grid samples' bilinear weights; attachment 1 the 8-bit mark
    pixel_list: PixelList | None  # the marked pixels, None where no pixel is


def interpolation_mask(device: Device, frame: Frame, gbuffer: GBuffer,
                       grid: Target) -> Interpolation:
    # The mark is 8 bits: a quarter of the bytes to write and read back.
    weights = device.targets.target("weights", frame.size, [(4, "f4"), (1, "f1")])
    program = device.programs.get("fullscreen.vert", "interpolation_mask.frag",
                                  **STUDY_DEFINES)
    set_uniforms(program, u_scale=frame.grid_scale, u_grid_size=grid.size, **footprint(frame))
    # No clear: the mask pass writes every pixel.
    device.targets.draw_fullscreen(program, weights, g_position=gbuffer.position,
                                   g_normal=gbuffer.normal)
    marked = weights.read(1, 1, "f1")[..., 0] > 127
    return Interpolation(weights, _pixel_list(device, frame, marked))


def _pixel_list(device, frame, marked) -> PixelList | None:
    listed = pixel_list.build(device, marked, "pixel_list")
    if listed is None:
        return None
    values = device.targets.target("list_values", listed.size, frame.gather_formats())
    values.fbo.clear()
    return PixelList(listed.count, listed.slots, values, listed.points)


def _near_defines(maps: LightMaps) -> dict:
    """The gather's defines for the bounce map's other layers (light_maps.BOTH_LAYERS) and
    its near texels' block (NEAR_BLOCK, NEAR_PATCHES; 2D maps)."""
    other = bool(maps.local_rsm.other_layer)
    each = other and light_maps.OTHER_EACH_SAMPLE
    defines = {"OTHER_LAYER": 1, **({"OTHER_EACH_SAMPLE": 1} if each else {})} if other else {}
    patches = NEAR_PATCHES and not maps.view.cube
    if NEAR_BLOCK and ((other and not each) or patches):
        defines["NEAR_BLOCK"] = int(NEAR_BLOCK)
        if patches:
            defines.update(NEAR_PATCHES=1, PATCH_WHOLE=float(PATCH_WHOLE))
    return defines


# -- the gather ----------------------------------------------------------------------------
def gather(device: Device, frame: Frame, gbuffer: GBuffer, maps: LightMaps,
           accumulators: Accumulators, interpolation: Interpolation | None,
           voxels: VoxelGrid | None = None):
    """One light's bounce added into the accumulators: densely at full resolution, or on
    the coarse grid and at the listed pixels."""
    uniforms = _gather_uniforms(frame, gbuffer, maps)
    textures = _gather_textures(gbuffer, maps)
    tree_define, tree_uniforms, tree_textures = light_tree.clusters(device, maps)
    if not tree_define:  # the global samples off the dominant plane (off_plane.py)
        tree_define, tree_uniforms, tree_textures = off_plane.cells(device, maps)
    uniforms.update(tree_uniforms)
    textures.update(tree_textures)
    define = dict(cube_define(maps.view), **frame.sample_pass_define(), **tree_define,
                  **_near_defines(maps), **STUDY_DEFINES)
    if voxels is not None:
        define.update(VOXELS=1, **voxels.defines(), **march_define(frame))
        uniforms.update(voxels.uniforms(), **_march_uniforms(frame, voxels.box.voxel))
        textures.update(voxels.textures())
        # The film samples' own gathers march no more groups than a large frame's pixel:
        # a small frame's extra marches (MAX_GROUPS) there cost a third of its frame.
        film = ({k: v for k, v in define.items() if k != "MAX_GROUPS"},
                dict(uniforms, **_march_uniforms(frame, voxels.box.voxel, MAX_MARCH_GROUPS)))
    else:
        film = (define, dict(uniforms))  # a copy: its sample counts are its own
    film[1].update(_film_sample_counts(frame))
    with additive(device.ctx):
        _gather_pass(device, frame, define, uniforms, textures, accumulators, interpolation,
                     film)


def _gather_pass(device, frame, define, uniforms, textures, accumulators, interpolation,
                 film):
    """One program of the gather drawn densely, or on the grid and the listed pixels. The
    contact test runs where creases are: at the listed pixels and (CONTACT_ON_GRID) on the
    grid, or everywhere when dense."""
    contact = {"SCREEN_CONTACT": 1} if SCREEN_CONTACT and "VOXELS" in define else {}
    if not frame.interpolate:
        program = device.programs.get("fullscreen.vert", "indirect.frag", **define, **contact)
        set_uniforms(program, **uniforms, u_scale=1, u_pixel_shift=False)
        device.targets.draw_fullscreen(program, accumulators.full, **textures)
        return
    program = device.programs.get("fullscreen.vert", "indirect.frag", **define,
                                  **(contact if CONTACT_ON_GRID else {}))
    set_uniforms(program, **uniforms, u_scale=frame.grid_scale, u_pixel_shift=True)
    device.targets.draw_fullscreen(program, accumulators.grid, **textures)
    pixel_list = interpolation.pixel_list
    if pixel_list is not None:
        program = device.programs.get("fullscreen.vert", "indirect.frag", PIXEL_LIST=1,
                                      **define, **contact)
        set_uniforms(program, **uniforms, u_scale=1, u_pixel_shift=True)
        device.targets.draw_fullscreen(program, pixel_list.values, **textures,
                                       u_pixel_list=pixel_list.slots.textures[0])
        sample_gather.gather(device, frame, film[0], contact, film[1], textures)


def _gather_uniforms(frame, gbuffer, maps) -> dict:
    settings, view = frame.settings, maps.view
    residue, modulus = frame.sample_pass
    return dict(light_uniforms(view, settings), **gbuffer.camera, u_samples=frame.samples,
                u_pass_residue=residue, u_pass_modulus=modulus,
                u_set_shift=SET_SHIFTS,
                u_occlusion=frame.occlusion == "SCREEN",
                u_occlusion_thickness=float(max(settings.occlusion_thickness, 0.0)),
                u_local_samples=frame.local_samples,
                u_radius=float(min(max(settings.sample_radius, 1e-4), 1.0)),
                u_local_map_size=float(maps.local_rsm.edge),
                u_mid_map_size=float(maps.mid_rsm.edge),
                u_near_samples=near_samples(frame.local_samples, maps),
                u_global_map_size=float(maps.global_rsm.edge),
                u_light_view_proj=None if view.cube else view.view_proj())


def near_samples(local_samples, maps) -> int:
    """How many local samples read the bounce map itself, within light_maps.NEAR_SHARE of
    the sample radius (all of them where the mid level is the bounce map)."""
    if maps.mid_rsm.edge >= maps.local_rsm.edge:
        return local_samples
    return int(round(light_maps.NEAR_SHARE * local_samples))


def march_define(frame) -> dict:
    """indirect.frag's MAX_GROUPS where a small frame marches more groups than its default
    arrays hold (frame.SMALL_FRAME_GROUPS); none otherwise, so larger frames' programs are
    the same as before."""
    if frame.march_groups <= MAX_MARCH_GROUPS:
        return {}
    return {"MAX_GROUPS": SMALL_FRAME_GROUPS}


def _film_sample_counts(frame) -> dict:
    """The film samples' own gathers take half the small frames' sample boost
    (frame._sample_counts): at least the Samples setting, at most half the frame's. The
    boost's up-to-4x samples were most of their gathers' time at 256² (166 -> 50 ms with
    a quarter); half of them keeps 128²'s errors within noise (out/unboost2.py), the
    setting alone does not (textured_sun .0693 -> .0711). Frames without the boost (1080p)
    (about 960x540 and up) are unchanged. The march's group size stays the frame's."""
    setting = int(min(max(frame.settings.samples, 1), MAX_SAMPLES))
    samples = min(frame.samples, max(setting, frame.samples // 2))
    return dict(u_samples=samples, u_local_samples=local_count(samples, frame.settings))


def _march_uniforms(frame, voxel, most: int | None = None) -> dict:
    """The occlusion's groups (indirect.frag: one segment marched per group, at most
    ``most`` groups where given) and march."""
    group = -(-frame.samples // min(frame.march_groups, most or frame.march_groups))
    modulus = frame.sample_pass[1]
    visited = -(-frame.samples // modulus)  # the samples of one pass (all: modulus 1)
    groups = -(-visited // group)
    # The marches share what llvmpipe's loop limit leaves the sample loops (voxel_trace.glsl);
    # a pass also steps its sequences over the samples it skips, one iteration each.
    loops = frame.samples * (2 if modulus > 1 else 1)
    steps = max(16, (LOOP_LIMIT - loops - 1000) // groups)
    return dict(u_group=group, u_voxel_push=VOXEL_PUSH, u_voxel_skip=VOXEL_SKIP,
                u_voxel_steps=int(steps), u_contact_reach=float(CONTACT_REACH * voxel),
                u_contact_bias=float(CONTACT_BIAS * voxel),
                u_crease_bias=float(CREASE_BIAS * voxel),
                u_contact_thickness=float(CONTACT_THICKNESS * voxel))


def _gather_textures(gbuffer, maps) -> dict:
    occlusion = gbuffer.occlusion_depth
    local_rsm, mid_rsm, global_rsm = maps.local_rsm, maps.mid_rsm, maps.global_rsm
    other = dict(zip(("rsm_other_position", "rsm_other_normal", "rsm_other_flux"),
                     local_rsm.other_layer))
    return dict(g_position=gbuffer.position, g_normal=gbuffer.normal, **other,
                # Without the occlusion test any texture will do: the shader skips it.
                u_occlusion_depth=(occlusion.textures[0] if occlusion is not None
                                   else gbuffer.position),
                rsm_local_position=local_rsm.position, rsm_local_normal=local_rsm.normal,
                rsm_local_flux=local_rsm.flux, rsm_mid_position=mid_rsm.position,
                rsm_mid_normal=mid_rsm.normal, rsm_mid_flux=mid_rsm.flux,
                rsm_global_position=global_rsm.position,
                rsm_global_normal=global_rsm.normal, rsm_global_flux=global_rsm.flux)


# -- the denoise ---------------------------------------------------------------------------
def denoise_indirect(device: Device, frame: Frame, gbuffer: GBuffer,
                     accumulators: Accumulators,
                     interpolation: Interpolation | None) -> Accumulators:
    """The accumulators with their irradiance filtered (and the list's put back)."""
    if not frame.interpolate:
        full = denoise(device, frame, gbuffer, accumulators.full, "indirect_full_denoised", 1)
        return replace(accumulators, full=full)
    full = accumulators.full
    if interpolation.pixel_list is not None:
        full = _denoise_list(device, frame, gbuffer, interpolation.pixel_list, full)
        sample_gather.scatter(device, frame)
    grid = denoise(device, frame, gbuffer, accumulators.grid, "indirect_grid_denoised",
                   frame.grid_scale)
    return replace(accumulators, full=full, grid=grid)


def denoise(device: Device, frame: Frame, gbuffer: GBuffer, source: Target, name, scale,
            pixel_list: PixelList | None = None) -> Target:
    """The geometry-aware filter that merges the interleaved sample sets, into a target
    of the source's size; with ``pixel_list``, at the listed pixels only, into a target
    laid out as that list."""
    size = pixel_list.values.size if pixel_list is not None else source.size
    out = device.targets.target(name, size, [(4, "f4")])
    defines = {"PIXEL_LIST": 1} if pixel_list is not None else {}
    visibility = source.textures[1] if len(source.textures) > 1 else None
    if visibility is not None:
        defines["VISIBILITY"] = 1
        if pixel_list is None and SHARE_FILTER:
            visibility = _filter_share(device, frame, gbuffer, source, scale)
            defines["SHARE_FILTERED"] = 1
    wide = GRID_WIDE_PERIOD if scale > 1 else 0
    outer = near_outer(source.size[1], frame.settings.small_frame_boost)
    narrow = list_narrow(frame) if pixel_list is not None else 0.0
    # The branches no pixel of this draw takes, compiled out (llvmpipe runs a branch's
    # body for a whole block of pixels, taken or not): the same frame, bit for bit.
    defines.update(({"WIDE_WINDOW": 1} if wide else {}), **({"NARROW_FIT": 1} if narrow else {}),
                   **({"NEAR_TEST": 1} if scale > 1 and outer != 0.5 else {}))
    program = device.programs.get("fullscreen.vert", "denoise.frag", **defines, **STUDY_DEFINES)
    set_uniforms(program, u_scale=scale, u_period=period(scale), u_wide_period=wide,
                 u_wide_share=GRID_WIDE_SHARE, u_near_outer=outer, u_list_narrow=narrow,
                 **footprint(frame))
    device.targets.draw_fullscreen(
        program, out, u_source=source.textures[0], u_visibility=visibility,
        g_position=gbuffer.position, g_normal=gbuffer.normal,
        u_pixel_list=pixel_list.slots.textures[0] if pixel_list is not None else None)
    return out


def near_outer(rows: int, boosted: bool = True) -> float:
    """The grid's narrow window's outer weight near another surface, for a grid of ``rows``:
    NEAR_OUTER below NEAR_MAX_ROWS rows of a small frame's raised counts (``boosted``), else
    the half weight of everywhere else."""
    return NEAR_OUTER if boosted and rows < NEAR_MAX_ROWS else 0.5


def list_narrow(frame: Frame) -> float:
    """The weight the listed pixels' 3x3 window needs to replace their 5x5 (LIST_NARROW)
    on frames whose grid is small as near_outer's (LIST_NARROW_ROWS) and whose pixels are
    large pieces of the picture (under LIST_NARROW_PIXEL_ROWS rows); 0 (never) on others."""
    rows = -(-frame.size[1] // frame.grid_scale)
    small = (frame.settings.small_frame_boost and rows < LIST_NARROW_ROWS
             and frame.size[1] < LIST_NARROW_PIXEL_ROWS)
    return LIST_NARROW if small else 0.0


def share_radius(rows: int) -> int:
    """The visible share's filter radius in cells (share_filter.frag) for a grid of
    ``rows``: SHARE_RADIUS_SHARE of them, within [MIN, MAX]_SHARE_RADIUS."""
    return int(min(max(round(SHARE_RADIUS_SHARE * rows), MIN_SHARE_RADIUS), MAX_SHARE_RADIUS))


def _filter_share(device, frame, gbuffer, source: Target, scale):
    """The marched samples' light (all, visible) of ``source`` averaged over the share's
    wider window, along x and then y; returns the texture."""
    radius = share_radius(source.size[1])
    program = device.programs.get("fullscreen.vert", "share_filter.frag", RADIUS=radius)
    set_uniforms(program, u_scale=scale, u_radius=radius,
                 u_reach=GRID_WIDE_SHARE * frame.size[1] * radius / 3.0, **footprint(frame))
    marched = source.textures[1]
    for axis, name in (((1, 0), "share_x"), ((0, 1), "share_xy")):
        out = device.targets.target(name, source.size, [(4, "f4")])
        set_uniforms(program, u_axis=axis)
        device.targets.draw_fullscreen(program, out, u_source=source.textures[0],
                                       u_marched=marched, g_position=gbuffer.position,
                                       g_normal=gbuffer.normal)
        marched = out.textures[0]
    return marched


def period(scale):
    """The denoise window's period: 4 (5x5) at full resolution, which weighs the 16
    interleaved sets of a dense gather evenly; 2 (3x3) on the coarse grid, whose
    filter would otherwise blur over 4 grid cells near edges (its 7x7 window runs only
    where the whole window fits on one surface, GRID_WIDE_PERIOD)."""
    return 4 if scale == 1 else 2


def _denoise_list(device, frame, gbuffer, pixel_list: PixelList, full: Target) -> Target:
    """The listed pixels' gathers, put back in the frame, filtered there as a dense pass
    over the list (a full-frame pass would shade every pixel for a few percent of them)
    and put back again, in a target of their own that the composite reads only there."""
    scatter(device, frame.size, pixel_list, pixel_list.values, full)
    denoised = denoise(device, frame, gbuffer, full, "list_denoised", 1, pixel_list)
    out = device.targets.target("indirect_full_denoised", frame.size, [(4, "f4")])
    scatter(device, frame.size, pixel_list, denoised, out)
    return out
