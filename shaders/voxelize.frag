// One depth bit per fragment: slice k = floor(depth * N) of its column, as bit (k & 31) of
// word (k >> 5) & 3 of attachment k >> 7. The target ORs it in (glLogicOp(GL_OR)), so every
// surface crossing the column leaves its bit. Up to 4 attachments: 512 slices.
in float v_depth;
uniform int u_slices;  // N along the draw's axis

layout(location = 0) out uvec4 out_bits0;
#if SLICE_TARGETS > 1
layout(location = 1) out uvec4 out_bits1;
#endif
#if SLICE_TARGETS > 2
layout(location = 2) out uvec4 out_bits2;
#endif
#if SLICE_TARGETS > 3
layout(location = 3) out uvec4 out_bits3;
#endif

void main() {
    int k = int(floor(v_depth * float(u_slices)));
    if (k < 0 || k >= u_slices) discard;
    uvec4 bits = uvec4(0u);
    bits[(k >> 5) & 3] = 1u << uint(k & 31);
    int target = k >> 7;
    out_bits0 = target == 0 ? bits : uvec4(0u);
#if SLICE_TARGETS > 1
    out_bits1 = target == 1 ? bits : uvec4(0u);
#endif
#if SLICE_TARGETS > 2
    out_bits2 = target == 2 ? bits : uvec4(0u);
#endif
#if SLICE_TARGETS > 3
    out_bits3 = target == 3 ? bits : uvec4(0u);
#endif
}
