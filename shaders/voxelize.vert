// Binary voxelization (Eisemann & Decoret 2006), one draw per axis: the casters seen along
// axis u_axis through the voxel grid's box, orthographically. The image axes are the next
// two axes in turn (x: (y, z), y: (z, x), z: (x, y)); the depth along the axis selects the
// bit the fragment shader sets.
in vec3 in_position;
in vec3 in_normal;
in vec4 i_m0;
in vec4 i_m1;
in vec4 i_m2;
in vec4 i_m3;
in vec3 i_n0;
in vec3 i_n1;
in vec3 i_n2;

uniform vec3 u_grid_lo;      // world corner of the grid
uniform vec3 u_grid_extent;  // world size of the grid along x, y, z
uniform int u_axis;          // 0: x, 1: y, 2: z
uniform float u_inward;      // world length the surface is moved in along its normal

out float v_depth;           // along the axis, 0..1 over the grid

void main() {
    vec4 world = mat4(i_m0, i_m1, i_m2, i_m3) * vec4(in_position, 1.0);
    vec3 n = mat3(i_n0, i_n1, i_n2) * in_normal;
    vec3 p = world.xyz / world.w - u_inward * n * inversesqrt(max(dot(n, n), 1e-20));
    vec3 g = (p - u_grid_lo) / u_grid_extent;
    vec3 r = u_axis == 0 ? g.yzx : (u_axis == 1 ? g.zxy : g);
    v_depth = r.z;
    gl_Position = vec4(r.xy * 2.0 - 1.0, 0.0, 1.0);
}
