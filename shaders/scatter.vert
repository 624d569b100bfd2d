// One point per listed pixel, carrying the list slot its value sits in.
in vec2 in_pixel;
in vec2 in_slot;
uniform vec2 u_target_size;
flat out ivec2 v_slot;

void main() {
    v_slot = ivec2(in_slot);
    gl_Position = vec4((in_pixel + 0.5) / u_target_size * 2.0 - 1.0, 0.0, 1.0);
    gl_PointSize = 1.0;
}
