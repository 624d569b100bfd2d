// Writes a listed pixel's value from the compact list back to its place in the frame.
uniform sampler2D u_values;
flat in ivec2 v_slot;
layout(location = 0) out vec4 out_value;
#ifdef VISIBILITY
uniform sampler2D u_visibility;  // the marched samples' light (indirect.frag)
layout(location = 1) out vec4 out_visibility;
#endif

void main() {
    out_value = texelFetch(u_values, v_slot, 0);
#ifdef VISIBILITY
    out_visibility = texelFetch(u_visibility, v_slot, 0);
#endif
}
