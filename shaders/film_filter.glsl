// The film's window (film.py): Cycles' Blackman-Harris over +-u_filter_size output pixels
// along each axis, and its integral over each render pixel, tabulated per axis in
// u_weights for the TAPS render pixels u_scale * p + u_first + i around output pixel p
// (TAPS is a define: the loops over it unroll).
uniform float u_weights[TAPS];
uniform int u_first;
uniform int u_scale;         // render pixels per output pixel (supersampling)
uniform float u_filter_size;

float blackman_harris(float x) {
    if (abs(x) >= u_filter_size) return 0.0;
    float c = cos(6.28318530717959 * (x / (2.0 * u_filter_size) + 0.5));
    // cos 2t and cos 3t from cos t (one cosine instead of three)
    return 0.35875 - 0.48829 * c + 0.14128 * (2.0 * c * c - 1.0)
        - 0.01168 * c * (4.0 * c * c - 3.0);
}

// The weight of render pixel q in output pixel p along one axis (render pixels 0 to
// size - 1): its tap's, and at the frame's edges those of the taps beyond it, which
// film_resolve.frag reads from the edge pixel.
float tap_weight(int q, int p, int size) {
    int first = p * u_scale + u_first;
    float w = 0.0;
    for (int i = 0; i < TAPS; ++i) {
        if (clamp(first + i, 0, size - 1) == q) w += u_weights[i];
    }
    return w;
}
