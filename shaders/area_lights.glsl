// Unshadowed light of the whole emitter, for Blender's area lights, point and spot lights with
// a radius, and the sun's disc. Every function returns the projected solid angle of the
// emitter seen from a receiver (the integral of max(cos, 0) over the directions it covers, in
// sr): times the emitter's radiance, that is the receiver's irradiance. So a face that sees
// part of a large light past its horizon gets exactly that part.
//
// - Polygons (square and rectangle lights, and disks and ellipses as an equal-area polygon):
//   clipped to the receiver's upper hemisphere, then Lambert's edge formula. For the diffuse
//   lobe this is what Linearly Transformed Cosines (Heitz et al. 2016) reduce to with the
//   identity transform: exact, no table.
// - Cones of directions (a sphere, a disc facing the receiver, the sun's disc): the
//   horizon-clipped cone of Snyder (1996), as in Lagarde & de Rousiers, "Moving Frostbite to
//   PBR" (2014).
// Tested against quadrature and analytic form factors in tests/test_area_lights_glsl.py.

#ifndef AREA_LIGHTS_GLSL
#define AREA_LIGHTS_GLSL

const float AREA_PI = 3.14159265358979;
const int EMITTER_MAX_SIDES = 32;  // a polygon clipped by a plane gains at most one vertex
const int CLIPPED_MAX = EMITTER_MAX_SIDES + 1;

// Corner i of the emitter relative to the receiver: a rectangle's corners for 4 sides (the
// half axes u and v to its edges), otherwise a regular polygon inscribed in the ellipse of
// half axes u and v, scaled to the ellipse's area.
vec3 emitter_vertex(vec3 centre, vec3 u, vec3 v, int sides, int i) {
    if (sides == 4) {
        vec2 s = vec2(i == 1 || i == 2 ? 1.0 : -1.0, i >= 2 ? 1.0 : -1.0);
        return centre + s.x * u + s.y * v;
    }
    float step = 2.0 * AREA_PI / float(sides);
    float scale = sqrt(step / sin(step));  // equal area: pi = sides / 2 * scale^2 sin(step)
    float a = step * float(i);
    return centre + scale * (cos(a) * u + sin(a) * v);
}

// Lambert's term for edge a -> b (unit vectors from the receiver): the angle between them
// times the edge plane's unit normal, projected on n. atan2 keeps the angle exact when the
// edge is seen at a tiny angle (a far light), where acos of a dot product is not.
float edge_projected(vec3 a, vec3 b, vec3 n) {
    vec3 c = cross(a, b);
    float s = length(c);
    float theta = atan(s, dot(a, b));
    return (s > 1e-12 ? theta / s : 1.0) * dot(c, n);
}

// Projected solid angle of a planar emitter (centre and half axes relative to the
// receiver at the origin, normal n): the polygon clipped to n's side, edge by edge.
float polygon_projected_solid_angle(vec3 centre, vec3 u, vec3 v, int sides, vec3 n) {
    vec3 kept[CLIPPED_MAX];
    int count = 0;
    vec3 prev = emitter_vertex(centre, u, v, sides, sides - 1);
    float h_prev = dot(prev, n);
    for (int i = 0; i < EMITTER_MAX_SIDES; ++i) {
        if (i >= sides) break;
        vec3 cur = emitter_vertex(centre, u, v, sides, i);
        float h = dot(cur, n);
        if ((h_prev > 0.0) != (h > 0.0))  // the edge crosses the horizon: keep the crossing
            kept[count++] = prev + (cur - prev) * (h_prev / (h_prev - h));
        if (h > 0.0) kept[count++] = cur;
        prev = cur;
        h_prev = h;
    }
    if (count < 3) return 0.0;
    float sum = 0.0;
    vec3 a = normalize(kept[count - 1]);
    for (int i = 0; i < CLIPPED_MAX; ++i) {
        if (i >= count) break;
        vec3 b = normalize(kept[i]);
        sum += edge_projected(a, b, n);
        a = b;
    }
    return 0.5 * abs(sum);
}

// Projected solid angle of a one-sided planar emitter at `centre` facing `facing` (unit),
// seen from x with normal n: zero behind the emitter's plane.
float area_light_projected(vec3 x, vec3 n, vec3 centre, vec3 facing, vec3 u, vec3 v,
                           int sides) {
    vec3 c = centre - x;
    if (dot(c, facing) >= 0.0) return 0.0;  // x is behind the emitting side
    return polygon_projected_solid_angle(c, u, v, sides, n);
}

// Projected solid angle of a cone of directions of half angle alpha (sin^2 given) whose
// axis makes cos_beta with the normal: pi sin^2(alpha) cos(beta) while the cone lies above
// the horizon, the horizon-clipped part while it straddles it, 0 below.
float cone_projected_solid_angle(float cos_beta, float sin2_alpha) {
    sin2_alpha = clamp(sin2_alpha, 1e-12, 1.0);
    if (cos_beta * cos_beta > sin2_alpha) return AREA_PI * sin2_alpha * max(cos_beta, 0.0);
    float sin_beta = sqrt(max(1.0 - cos_beta * cos_beta, 1e-12));
    float x = sqrt(max(1.0 / sin2_alpha - 1.0, 0.0));  // cot(alpha)
    float y = clamp(-x * cos_beta / sin_beta, -1.0, 1.0);
    float s = sin_beta * sqrt(1.0 - y * y);
    if (x <= 0.0) return max(cos_beta * acos(y) * sin2_alpha + 0.5 * AREA_PI, 0.0);
    // atan(t) - x s sin^2 = t sin^2 + (atan(t) - t) with t = s / x: for small cones (the
    // sun's) both terms are O(alpha^3) while atan(t) and x s sin^2 are O(alpha), so the
    // difference is taken by its series, where a GPU's atan would lose it all.
    float t = s / x;
    float t2 = t * t;
    float atan_less_t = t < 0.1 ? t * t2 * (-1.0 / 3.0 + t2 * (0.2 - t2 / 7.0)) : atan(t) - t;
    return max(cos_beta * acos(y) * sin2_alpha + t * sin2_alpha + atan_less_t, 0.0);
}

// A sphere of radius r at distance d along unit direction l (from the receiver), as Cycles
// renders point and spot lights with a radius and Soft Falloff off.
float sphere_projected(vec3 n, vec3 l, float d, float r) {
    if (d <= r) return AREA_PI;  // inside the sphere: the whole hemisphere
    return cone_projected_solid_angle(dot(n, l), r * r / (d * d));
}

// Cycles' default for point and spot lights with a radius (Soft Falloff on): a disc of
// radius r facing the receiver, whose cone has sin^2 = r^2 / (d^2 + r^2).
float facing_disc_projected(vec3 n, vec3 l, float d, float r) {
    return cone_projected_solid_angle(dot(n, l), r * r / (d * d + r * r));
}

#endif
