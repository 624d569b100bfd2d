// Direct light of one light on the G-buffer, added to the frame (additive blending).
#include "lights.glsl"

uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform sampler2D g_albedo;
#ifdef CUBE
uniform samplerCube u_moments;
#else
uniform sampler2D u_moments;
uniform mat4 u_light_view_proj;
#endif
uniform bool u_shadowed;
uniform float u_radius2;  // light radius squared when soft falloff is on, else 0

layout(location = 0) out vec4 out_direct;      // shadowed radiance
#ifdef ALL_OUTPUTS
layout(location = 1) out vec4 out_unshadowed;  // radiance ignoring shadows (Shadow pass)
#endif

float visibility(vec3 x) {
    if (!u_shadowed) return 1.0;
    float t = moment_depth(x);
#ifdef CUBE
    return chebyshev(texture(u_moments, x - u_light_pos).xy, t);
#else
    vec4 clip = u_light_view_proj * vec4(x, 1.0);
    vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
    if (clip.w <= 0.0 || any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))))
        return 1.0;  // outside the map: outside the cone or the fitted scene bounds
    return chebyshev(texture(u_moments, uv).xy, t);
#endif
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 n4 = texelFetch(g_normal, px, 0);
    if (n4.w == 0.0) {
        out_direct = vec4(0.0);
#ifdef ALL_OUTPUTS
        out_unshadowed = vec4(0.0);
#endif
        return;
    }
    vec3 x = texelFetch(g_position, px, 0).xyz;
    vec3 n = n4.xyz;
    vec3 irradiance;
    if (u_light_type == LIGHT_SUN) {
        irradiance = u_light_intensity * max(-dot(n, u_light_dir), 0.0);
    } else {
        vec3 to_x = x - u_light_pos;
        float d2 = max(dot(to_x, to_x), 1e-12);
        vec3 w = to_x * inversesqrt(d2);
        irradiance = light_intensity(w) * max(-dot(n, w), 0.0) / (d2 + u_radius2);
    }
    vec3 radiance = texelFetch(g_albedo, px, 0).rgb / PI * irradiance;
    out_direct = vec4(radiance * visibility(x), 1.0);
#ifdef ALL_OUTPUTS
    out_unshadowed = vec4(radiance, 1.0);
#endif
}
