"""shaders/near_field.glsl, run on the GL device: a bounce map's texels of a lit floor summed
at a point on a wall standing on it, against the exact integral of the floor's light
(docs/design.md "The near field at a crease"). The texels' grid starts at the wall with
every phase (where a map's texel centres fall along a crease is the map's accident)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rsm_engine.render import gl

COLS, ROWS = 48, 96  # texels along the floor away from the wall, and along the wall
TEST_MAIN = """
uniform vec3 u_x;        // the receiver on the wall x = 0 (normal +x)
uniform float u_texel;   // the texels' edge
uniform vec2 u_phase;    // the first column's centre, in texels from the wall; the rows'
out vec4 out_value;

void main() {
    ivec2 c = ivec2(gl_FragCoord.xy);
    vec3 xp = vec3((float(c.x) + u_phase.x) * u_texel,
                   (float(c.y) - 0.5 * float(textureSize_rows) + u_phase.y) * u_texel, 0.0);
    vec3 n = vec3(1.0, 0.0, 0.0);
    vec3 np = vec3(0.0, 0.0, 1.0);
    vec3 v = u_x - xp;
    float area = u_texel * u_texel;
    float k = near_light(max(dot(np, v), 0.0), v, dot(v, v), max(-dot(n, v), 0.0), np, n,
                         area, true);
    out_value = vec4(k * area, 0.0, 0.0, 1.0);  // its share of pi E / B
}
"""


@pytest.fixture(scope="module")
def texel_sum(renderer):
    """texel_sum(h, phase, defines) -> sum over the floor's texels of pi E / B at height h."""
    ctx = renderer._context()
    vertex, _ = gl.load_source("fullscreen.vert")
    target = ctx.texture((COLS, ROWS), 4, dtype="f4")
    fbo = ctx.framebuffer([target])
    programs = {}

    def run(h, phase, defines=()):
        key = tuple(defines)
        if key not in programs:
            library, _ = gl.load_source("near_field.glsl", dict.fromkeys(defines, 1))
            head = f"#define PI {math.pi}\nconst int textureSize_rows = {ROWS};\n"
            version, rest = library.split("\n", 1)
            program = ctx.program(vertex_shader=vertex,
                                  fragment_shader=version + "\n" + head + rest + TEST_MAIN)
            programs[key] = (program, ctx.vertex_array(program, []))
        program, vao = programs[key]
        program["u_x"].value = (0.0, 0.0, h)
        program["u_texel"].value = 1.0
        program["u_phase"].value = tuple(phase)
        fbo.use()
        vao.render(vertices=3)
        values = np.frombuffer(target.read(), np.float32).reshape(ROWS, COLS, 4)[..., 0]
        return float(values.astype(np.float64).sum())

    yield run
    for program, vao in programs.values():
        vao.release()
        program.release()
    fbo.release()
    target.release()


def exact(h, k=1200):
    """pi E / B at height h on the wall from the floor 0 < s < COLS, |y| < ROWS / 2 (texel
    units): the integral of s h / d^4, its inner one over y in closed form."""
    s = (np.arange(k) + 0.5) / k
    s = COLS * s**3  # dense by the crease
    w = np.gradient(s)
    a2 = s * s + h * h
    y = ROWS / 2
    inner = (y / (a2 * (a2 + y * y)) + np.arctan(y / np.sqrt(a2)) / a2**1.5)  # 2x over y>0
    return float((s * h * inner * w).sum())


PHASES = [(a, b) for a in (np.arange(8) + 0.5) / 8 for b in (np.arange(8) + 0.5) / 8]


def phase_mean(texel_sum, h, defines=()):
    return np.mean([texel_sum(h, p, defines) for p in PHASES]) / exact(h)


def test_wall_foot_by_a_lit_floor_over_the_texels_phases(texel_sum):
    """Averaged over where the texels' centres fall (8 x 8 phases), the texels' sum low on
    the wall is the floor's light: 0.94 / 0.94 / 0.97 of it at a quarter, half and one
    texel up. The loss side alone took no gain where the disc's mean exceeds its centre's
    value (a texel farther from the wall than from the receiver): 0.83 / 0.90 / 0.96."""
    for h in (0.25, 0.5, 1.0):
        ratio = phase_mean(texel_sum, h)
        assert 0.92 < ratio < 1.05, (h, ratio)
    assert phase_mean(texel_sum, 0.25, ["ONE_SIDED_DISC"]) < 0.88


def test_no_texel_gives_more_than_its_plane(texel_sum):
    """A texel beside the receiver counts at most as its whole plane would, (1 - n.n_p) / 2
    of its exitance: the sum stays below 1.5x the floor's light at every phase at 0.02-0.25
    texel up. Without the bound a texel whose centre lies nearer the wall than the receiver
    kept its point value, which grows as 1 / h^2 (11.8x at 0.02 texel, 5.1x at 0.1; the
    Point Room's corners were 1.11x Cycles' so, at the 512 map's phase there)."""
    for h in (0.02, 0.1, 0.25):
        worst = max(texel_sum(h, p) for p in PHASES) / exact(h)
        assert worst < 1.6, (h, worst)
    assert max(texel_sum(0.1, p, ["ONE_SIDED_DISC"]) for p in PHASES) / exact(0.1) > 3.0
