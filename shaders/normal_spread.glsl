// A cluster's spread of normals as a wrapped cosine about its mean normal (rsm_reduce.frag
// explains the wrap a and its code; rsm_coverage.frag writes a texel's the same way).
// The length of the mean normal whose first moment the wrap a gives.
float mean_length(float a) {
    return (1.0 + 1.5 * a - 0.5 * a * a * a) / ((1.0 + a) * (1.0 + a));
}

// The wrap a whose first moment is a mean normal of length L (bisection: L(a) falls).
float wrap_of(float L) {
    float lo = 0.0, hi = 1.0;
    for (int k = 0; k < 20; ++k) {
        float a = 0.5 * (lo + hi);
        if (mean_length(a) > L) lo = a; else hi = a;
    }
    return 0.5 * (lo + hi);
}
