// Unit normals as one float: octahedral, two 12-bit integers, exact in a float32. The film's
// samples store their normal so (surface_sample.glsl); a pixel centre whose shading normal a
// normal or bump map perturbed stores its smooth normal so in g_normal.w, offset by 1, for
// the bounce's same-surface tests (same_surface.glsl), which must not see a bumpy floor as
// many surfaces.
#ifndef NORMAL_CODE_GLSL
#define NORMAL_CODE_GLSL
vec2 octahedral(vec3 n) {
    n /= abs(n.x) + abs(n.y) + abs(n.z);
    vec2 e = n.xy;
    if (n.z < 0.0) e = (1.0 - abs(e.yx)) * vec2(e.x >= 0.0 ? 1.0 : -1.0, e.y >= 0.0 ? 1.0 : -1.0);
    return e;
}

vec3 from_octahedral(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    if (n.z < 0.0) {
        n.xy = (1.0 - abs(n.yx)) * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);
    }
    return normalize(n);
}

float pack_normal(vec3 n) {
    vec2 e = floor(clamp(octahedral(n) * 0.5 + 0.5, 0.0, 1.0) * 4095.0 + 0.5);
    return e.x + 4096.0 * e.y;
}

vec3 unpack_normal(float code) {
    vec2 e = vec2(mod(code, 4096.0), floor(code / 4096.0));
    return from_octahedral(e / 4095.0 * 2.0 - 1.0);
}

// g_normal.w on geometry: 1, or 1 + the smooth normal's code where it differs from n.
float surface_code(vec3 n, vec3 smooth_n) {
    return dot(n, smooth_n) > 0.99999 ? 1.0 : 1.0 + pack_normal(smooth_n);
}

// The normal the same-surface tests compare, from a centre's g_normal.
vec3 tested_normal(vec4 n4) {
    return n4.w > 1.0 ? unpack_normal(n4.w - 1.0) : n4.xyz;
}
#endif
