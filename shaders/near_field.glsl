// The near field of one RSM texel (indirect.frag's texel_light): F_p/pi cos_p cos / d^4,
// regularised as a disc of the texel's area and capped at its plane's form factor.
// v = x - x_p, d2 = |v|^2, b = max(n.(x_p - x), 0)
// (cos times d), np the texel's normal (scaled for a reduced cluster's spread), n the
// receiver's normal, area A_p.
//
// The near field: the texel is a disc of its area A_p = pi R^2 about x_p in its plane, and
// the mean of cos_p cos / d^4 over that disc is its centre's value times 1 + c, to second
// order in R/d, with (the disc's tangential Laplacian of the integrand, R^2/8 of it)
//     c = (A_p/pi) / d^2 (1 - 3 cos_p^2 - (n.n_p) cos_p / cos).
// Where c < 0 the factor is 1/(1 - c), bounded and exact on the axis (c = -A_p/(pi d^2):
// the disc's exact form factor, 1/(d^2 (d^2 + A_p/pi))); where c > 0 it is 1 + min(c, 1).
// At a crease (x on a wall h above a floor texel s away, n.n_p = 0) c = (A_p/pi)
// (s^2 - 2 h^2) / d^4: the on-axis form used everywhere before, -(A_p/pi) / d^2, darkened
// the contact between a lit floor and a wall standing on it.
// The texel then counts at most as its whole plane would: a plane's form factor from x is
// (1 - n.n_p) / 2 at most, so the texel's (its irradiance over its exitance, K A_p / pi)
// is capped there. Without the cap a texel whose centre lies nearer the receiver's plane
// than to x kept its point value, which grows as 1 / d^2 (the Point Room's corners were
// 1.11x Cycles' at the 512 map's texel phase, and the gain side added to that:
// docs/design.md "The near field at a crease"). With the spread's scaled normal the cap
// takes n.n_p' (L n.n_p, L <= 1), as the square root costs more than it would change.
// Returned in one division: with q = L^2 b d^4 (the loop's cost: a reduced cluster's normal
// n_p' = L n_p is scaled, L <= 1, so with a' = n_p'.v the whole is multiplied through by
// L^2 b) and u = (A_p/pi) (b (3 a'^2 - L^2 d^2) + (n.n_p') a' d^2) = -c q, the factor's
// denominator is s = q + max(u, 0), and 1 / (s A_p) gives both 1 / s and 1 / A_p:
//     min(cos_p b^2 L^2 / s (1 + clamp(-u / s, 0, 1)), (1 - n.n_p') (pi / 2) / A_p).
// Only the local samples (`local`, a constant at each call) take it: they carry the near
// field (the bounce map about x's projection), and the global ones, spread over the whole
// map and weighed down near x by the local samples' density there, keep the on-axis form,
// which costs less in the loop (docs/design.md "The near field at a crease").
float near_light(float cos_p, vec3 v, float d2, float b, vec3 np, vec3 n, float area,
                 bool local) {
#ifndef ON_AXIS_DISC  // ON_AXIS_DISC: scripts/bench_indirect.py, the rule as it was
    if (local) {
        float l2 = dot(np, np);
        float a = dot(np, v);
        float q = l2 * b * d2 * d2;
        float u = area / PI * (b * (3.0 * a * a - l2 * d2) + dot(n, np) * a * d2);  // -c q
#ifdef ONE_SIDED_DISC  // scripts/bench_indirect.py: the loss side only, uncapped
        return cos_p * b * b * l2 / (q + max(u, 0.0) + 1e-30);
#else
        float span = q + max(u, 0.0);
        float inv = 1.0 / (span * area + 1e-30);
        float inv_span = area * inv;  // 1 / (q (1 - min(c, 0)))
        float gain = 1.0 + clamp(-u * inv_span, 0.0, 1.0);  // 1 + c where c > 0, at most 2
        return min(cos_p * b * b * l2 * inv_span * gain,
                   (1.0 - dot(n, np)) * (0.5 * PI) * span * inv);
#endif
    }
#endif
    return cos_p * b / (d2 * (d2 + area / PI) + 1e-30);
}
