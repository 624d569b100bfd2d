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
// times the edge plane's unit normal, theta / sin(theta) * (a x b), with Hill & Heitz's
// rational fit of theta / sin(theta) ("Real-Time Area Lighting: a Journey from Research to
// Production", 2016; 1.6e-5 relative over the whole range): smooth in a . b where the
// edge is seen at a tiny angle (a far light), unlike acos, and without an atan, which cost
// llvmpipe about half the emitter's time.
vec3 edge_vector(vec3 a, vec3 b) {
    float x = dot(a, b);
    float y = abs(x);
    float q = (5.36843 + (3.11970 + 0.0912368 * y) * y) / (3.4175940 + (4.1616724 + y) * y);
    float theta_over_sin = x > 0.0 ? q : AREA_PI * inversesqrt(max(1.0 - x * x, 1e-7)) - q;
    return theta_over_sin * cross(a, b);
}

// The edge terms summed over the convex emitter (centre and half axes relative to the
// receiver) clipped to dot(p, n) >= 0: its vector form factor times 2 pi. The clipped
// polygon's edges are the kept parts of the emitter's own and, where it crosses the plane,
// the one edge along it from where it goes below to where it comes back, so no vertex list
// is kept: with `sides` a constant the loop unrolls into registers (llvmpipe spills the
// dynamically indexed arrays a list needs).
vec3 clipped_edges(vec3 centre, vec3 u, vec3 v, int sides, vec3 n) {
    vec3 sum = vec3(0.0);
    vec3 prev = emitter_vertex(centre, u, v, sides, sides - 1);
    float h_prev = dot(prev, n);
    vec3 prev_unit = normalize(prev);
    vec3 leaves = vec3(0.0), returns = vec3(0.0);
    bool crossed = false;
    for (int i = 0; i < sides; ++i) {
        vec3 cur = emitter_vertex(centre, u, v, sides, i);
        float h = dot(cur, n);
        vec3 cur_unit = normalize(cur);
        if (h_prev > 0.0 && h > 0.0) {
            sum += edge_vector(prev_unit, cur_unit);
        } else if (h_prev > 0.0 || h > 0.0) {  // the edge crosses the horizon
            vec3 x = normalize(prev + (cur - prev) * (h_prev / (h_prev - h)));
            if (h_prev > 0.0) {
                sum += edge_vector(prev_unit, x);
                leaves = x;
            } else {
                sum += edge_vector(x, cur_unit);
                returns = x;
            }
            crossed = true;
        }
        prev = cur;
        prev_unit = cur_unit;
        h_prev = h;
    }
    if (crossed) sum += edge_vector(leaves, returns);
    return sum;
}

// Projected solid angle of a planar emitter (centre and half axes relative to the
// receiver at the origin, normal n): the polygon clipped to n's side, edge by edge.
float polygon_projected_solid_angle(vec3 centre, vec3 u, vec3 v, int sides, vec3 n) {
    return 0.5 * abs(dot(clipped_edges(centre, u, v, sides, n), n));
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
