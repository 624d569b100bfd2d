// Screen-space indirect occlusion (the RSM itself has none): a sample's light counts as
// blocked when a point of the segment to its texel lies behind the surface the camera sees
// there, by less than u_occlusion_thickness metres (EEVEE's "thickness" idea). Points off
// screen, behind the camera or over the background count as open.
#define OCCLUSION_TAPS 2
uniform bool u_occlusion;
uniform mat4 u_camera_view_proj;
uniform vec3 u_camera_pos;
uniform vec3 u_camera_forward;
uniform float u_occlusion_thickness;
uniform sampler2D u_occlusion_depth;  // view depth, downsampled (occlusion_depth.frag)

// Points of a segment map linearly to clip space and to view depth, so the ends are
// transformed once (x's once per pixel, the texel's once per sample).
float screen_visibility(vec4 clip_x, float depth_x, vec3 xp) {
    vec2 gsize = vec2(textureSize(u_occlusion_depth, 0));
    vec4 clip_p = u_camera_view_proj * vec4(xp, 1.0);
    float depth_p = dot(xp - u_camera_pos, u_camera_forward);
    for (int k = 1; k <= OCCLUSION_TAPS; ++k) {
        float t = float(k) / float(OCCLUSION_TAPS + 1);
        vec4 clip = mix(clip_x, clip_p, t);
        if (clip.w <= 0.0) continue;
        vec2 uv = clip.xy / clip.w * 0.5 + 0.5;
        if (any(lessThan(uv, vec2(0.0))) || any(greaterThanEqual(uv, vec2(1.0)))) continue;
        float seen = texelFetch(u_occlusion_depth, ivec2(uv * gsize), 0).r;
        if (seen >= 1e29) continue;  // background in the block
        float behind = mix(depth_x, depth_p, t) - seen;
        if (behind > 0.02 * seen && behind < u_occlusion_thickness) return 0.0;
    }
    return 1.0;
}
