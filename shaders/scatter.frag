// Writes a listed pixel's value from the compact list back to its place in the frame.
uniform sampler2D u_values;
flat in ivec2 v_slot;
out vec4 out_value;

void main() {
    out_value = texelFetch(u_values, v_slot, 0);
}
