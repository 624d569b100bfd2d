"""The film's extra samples of listed pixels gather a bounce of their own (docs/design.md
"The film", step 2; docs/fidelity.md "The film's samples' own gather").

Where a listed pixel's film samples lie off the centre's surface (film_edges.frag's test:
a normal more than about 26 degrees off, or a point more than half a pixel off the centre's
tangent plane), those samples are listed again, one compact list per sample
(sample_mask.frag over the pixel list, scattered and read back as 8 bits a pixel),
gathered in full by the listed pixels' program with the sample as the receiver
(indirect.frag FILM_RECEIVER), undenoised, and the edge pixels' composite takes that bounce
(composite.frag SAMPLE_OWN_GATHER) instead of the grid's or a neighbour centre's. Such
samples are a crease's or a silhouette's far side, whose bounce a centre a pixel away does
not hold. ENABLED = False gives the frame before (no program, target or readback of it
runs)."""
from __future__ import annotations

import numpy as np

from . import pixel_list as lists
from .targets import set_uniforms
from .uniforms import footprint

ENABLED = True
OPTIONS: dict = {}  # study: "all": every film sample of a listed pixel, on the centre's
# surface too (area_mesh 0.0589, but spheres_area 0.0608 and 2-6x the bounce at 1080p)
# On frames of at least NEIGHBOUR_ROWS rows (the passes' own, before supersampling) a sample
# off the centre's surface gathers no bounce of its own where the neighbouring centre the
# composite would take for it lies on its surface (sample_mask.frag NEIGHBOUR_HOLDS): there
# a pixel is a small piece of the picture and that centre's bounce, a pixel away, serves.
# 1080p Cornell: 21,720 receivers -> 638; area_mesh indirect rRMSE 256^2 .0625 -> .0632,
# 512^2 .0770 -> .0769, but 128^2 .0614 -> .0649, so smaller frames keep every receiver
# (docs/fidelity.md "The film samples' receivers on larger frames"). 0: on every frame.
NEIGHBOUR_ROWS = 192
MAX_SAMPLES = 8  # film samples a pixel's mask holds (8 bits); more are not gathered
_state: dict = {}  # this frame's film samples, per-sample lists {k: (PixelList, values)}
# and, after the denoise, bounces {k: frame-sized target}


def prepare(device, frame, gbuffer, interpolation, samples):
    """The per-sample lists of this frame, before its lights (none where off)."""
    _state.clear()
    if (not ENABLED or samples is None or interpolation is None
            or interpolation.pixel_list is None):
        return
    listed = interpolation.pixel_list
    ks = list(range(1, min(frame.film.samples, MAX_SAMPLES + 1)))
    mask_list = device.targets.target("sample_mask_list", listed.slots.size, [(4, "f4")])
    program = device.programs.get("fullscreen.vert", "sample_mask.frag", SAMPLES=len(ks),
                                  **({"ALL_SAMPLES": 1} if OPTIONS.get("all") else {}),
                                  **({"NEIGHBOUR_HOLDS": 1} if neighbour_holds(frame) else {}))
    set_uniforms(program, **gbuffer.camera, **footprint(frame),
                 u_offsets=frame.film.offsets[ks].astype(np.float32).tobytes())
    units = list(range(4, 4 + len(ks)))
    for unit, k in zip(units, ks):
        samples.targets[k - 1].textures[0].use(location=unit)
    program["u_geometry"].value = units if len(ks) > 1 else units[0]
    device.targets.draw_fullscreen(program, mask_list, g_position=gbuffer.position,
                                   g_normal=gbuffer.normal,
                                   u_pixel_list=listed.slots.textures[0])
    mask = device.targets.target("sample_mask", frame.size, [(1, "f1")])
    mask.fbo.clear()
    lists.scatter(device, frame.size, listed, mask_list, mask)
    bits = np.asarray(mask.read(0, 1, "f1")[..., 0], np.uint8)
    _state.update(samples=samples, lists={}, listed=listed.count, mask=mask)
    # the few marked pixels (np.nonzero, in a fifth of its time), then each sample's
    rows, cols = lists._marked_pixels(bits != 0)
    marks = bits[rows, cols]
    for k in ks:
        pick = (marks >> (k - 1)) & 1 > 0
        # (no frame-sized array a sample: the marked pixels' rows and columns, picked)
        one = lists.build_pixels(device, rows[pick], cols[pick], bits.shape[1],
                                 f"sample_list_{k}")
        if one is None:
            continue
        values = device.targets.target(f"sample_values_{k}", one.size, frame.gather_formats())
        values.fbo.clear()
        _state["lists"][k] = (one, values)


def neighbour_holds(frame) -> bool:
    """Whether this frame's samples leave those a neighbouring centre serves to it
    (NEIGHBOUR_ROWS)."""
    return frame.output_size[1] >= NEIGHBOUR_ROWS


def gather(device, frame, define, contact, uniforms, textures):
    """One light's bounce at the listed film samples (additive, like the list's)."""
    if not _state.get("lists"):
        return
    program = device.programs.get("fullscreen.vert", "indirect.frag", PIXEL_LIST=1,
                                  FILM_RECEIVER=1, **define, **contact)
    set_uniforms(program, **uniforms, u_scale=1, u_pixel_shift=True)
    for k, (one, values) in _state["lists"].items():
        set_uniforms(program, u_sample_offset=np.asarray(frame.film.offsets[k], float))
        bound = dict(textures, u_pixel_list=one.slots.textures[0],
                     f_geometry=_state["samples"].textures(k)["f_geometry"])
        # only the samplers it reads: one more than the list's program could pass the units
        device.targets.draw_fullscreen(program, values, **used(program, bound))


def scatter(device, frame):
    """The samples' bounces put back at their pixels, one frame-sized target each."""
    if not _state.get("lists"):
        return
    bounces = {}
    # The gathers' formats (a fragment that writes no output leaves its attachment
    # undefined); not cleared: the composite reads them only where the mask's bit is set.
    formats = frame.gather_formats()
    for k, (one, values) in _state["lists"].items():
        target = device.targets.target(f"sample_bounce_{k}", frame.size, formats)
        lists.scatter(device, frame.size, one, values, target)
        bounces[k] = target
    _state["bounces"] = bounces


def used(program, textures: dict) -> dict:
    """The textures among ``textures`` whose samplers ``program`` reads (bind_textures binds
    every one it is given to a unit of its own)."""
    return {name: t for name, t in textures.items() if program.get(name, None) is not None}


def release():
    """Drop this frame's targets (after the composite)."""
    _state.clear()


def bounces() -> dict:
    """{k: frame-sized target of sample k's own bounce where its mask bit is set}, empty
    where off or where no sample has one."""
    return _state.get("bounces", {}) if ENABLED else {}


def mask():
    """The frame's mask (bit k - 1: sample k has its own bounce), with bounces()."""
    return _state["mask"]

