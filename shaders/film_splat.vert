// One point per edge pixel of the film's list (edges.py), covering the output pixels its
// samples reach (the point size is film.Film.splat_size).
in vec2 in_pixel;  // the edge pixel, in render pixels
in vec2 in_slot;   // its slot in the list
uniform vec2 u_output_size;
uniform int u_scale;
flat out ivec2 v_pixel;
flat out ivec2 v_slot;

void main() {
    v_pixel = ivec2(in_pixel);
    v_slot = ivec2(in_slot);
    vec2 centre = (in_pixel + 0.5) / float(u_scale);  // in output pixels
    gl_Position = vec4(centre / u_output_size * 2.0 - 1.0, 0.0, 1.0);
}
