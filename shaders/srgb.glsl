// Cycles' color_srgb_to_linear (negative values to 0), for 8-bit sRGB images that are
// filtered as their bytes and decoded afterwards, as Cycles reads them (geometry.py
// cycles_encoded).
#ifndef SRGB_GLSL
#define SRGB_GLSL
vec3 srgb_decode(vec3 c) {
    return mix(max(c, 0.0) / 12.92, pow((max(c, 0.04045) + 0.055) / 1.055, vec3(2.4)),
               step(vec3(0.04045), c));
}
#endif
