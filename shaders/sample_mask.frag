// The study switch sample_gather.py's mask, over the listed pixels' compact list: bit k - 1
// set where film sample k lies off the centre's surface (film_edges.frag's test: another
// normal, or more than half a pixel off its tangent plane, or the background's edge);
// ALL_SAMPLES: every sample that sees geometry.
#include "same_surface.glsl"
uniform sampler2D g_position;
uniform sampler2D g_normal;
uniform sampler2D u_pixel_list;
uniform sampler2D u_geometry[SAMPLES];  // the samples' view depth + normal
uniform vec2 u_offsets[SAMPLES];        // their positions in the pixel, px
uniform mat3 u_camera_origins;
uniform mat3 u_camera_rays;
layout(location = 0) out vec4 out_mask;

void main() {
    vec2 listed = texelFetch(u_pixel_list, ivec2(gl_FragCoord.xy), 0).xy;
    out_mask = vec4(0.0);
    if (listed.x < 0.0) return;
    ivec2 px = ivec2(listed);
    vec4 c4 = texelFetch(g_position, px, 0);
    vec4 n4 = texelFetch(g_normal, px, 0);
    int bits = 0;
    for (int i = 0; i < SAMPLES; ++i) {
        vec2 g = texelFetch(u_geometry[i], px, 0).xy;
        if (g.x == 0.0) continue;  // the background takes no bounce
        vec3 w = vec3(1.0, vec2(px) + 0.5 + u_offsets[i]);
        vec3 xs = u_camera_origins * w + g.x * (u_camera_rays * w);
        bool on = n4.w != 0.0 && dot(unpack_normal(g.y), n4.xyz) > SAME_SURFACE_COS
            && abs(dot(xs - c4.xyz, n4.xyz)) < 0.5 * pixel_size(c4.w);
#ifdef ALL_SAMPLES
        on = false;
#endif
        if (!on) bits |= 1 << i;
    }
    out_mask = vec4(float(bits) / 255.0);
}
