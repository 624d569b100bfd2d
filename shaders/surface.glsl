// A material's inputs at a surface point, one function per input, so that an image can later
// feed any of them: the base colour (its image at the surface's UVs where it has one;
// TEXTURES: some material of the scene has one) and, with SPECULAR, the Principled BSDF's
// other inputs and the closures Cycles builds of them (brdf.glsl).
uniform vec3 u_albedo;

// Blender's Color -> Float (Cycles' linear_rgb_to_gray; scene.GRAY_WEIGHTS)
float gray(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }
// Roughness and metallic images are read a little sharper than their footprint's mip level
// (base colour and emission images: image_rgb below): the film filters the pixel centres with
// Blackman-Harris weights integrated over each pixel, so a centre read already averaged
// over the pixel was blurred twice against Cycles' point samples under the same window
// (textured_sun direct-only 0.0183 -> 0.0147 against Cycles' filtered frame; -1: 0.0150,
// -2: 0.0173, where aliasing starts). Alpha cut-outs and normal maps read at their level.
const float SHADED_LOD_BIAS = -0.75;
#include "srgb.glsl"

// Base colour and emission images are read anisotropically (as EXT_texture_filter_
// anisotropic does): IMAGE_TAPS taps at most along the footprint's longer axis, each at the
// level of its share of that axis, sharper by the read's bias. Cycles' window averages point
// samples over the pixel's own footprint; one isotropic read, at the longer axis' level,
// blurred Suzanne's grazing texture across the shorter one too (textured_sun, 128², albedo
// rRMSE against Cycles' Diffuse Color, Suzanne / cube: 0.046 / 0.060 -> 0.045 / 0.052;
// indirect 0.0701 -> 0.0663 over four sample patterns, direct 0.0146 -> 0.0138; 2 taps
// 0.0671; 8 as 4: docs/fidelity.md "Image textures as Cycles reads them").
// The film's extra samples (FILM_SAMPLE), nine to an edge pixel, stand for Cycles' point
// samples under the window: one tap each, near level 0 (bias -3.25; -1.25 with one tap
// 0.0654, -2.25 0.0632, -20 as -3.25; four taps cost +2.6 s of film samples at 1080p on the
// loaded host, and gave 0.0663).
// A pixel centre (the G-buffer) stands for its whole pixel in the film's window
// (film_resolve.frag: the window integrated over each pixel), which then spreads it over
// its neighbours: a grid of up to CENTRE_GRID x CENTRE_GRID anisotropic reads over the
// middle CENTRE_SPAN of the pixel, as many a side as that span is texels long (cells of at
// least CELL_TEXELS: a magnified image takes one read), each at its own cell's level. With
// the film's spread the pixel's whole box is too wide against Cycles' window (a least-
// squares screen kernel from the centres to Cycles' Diffuse Color is narrower than the
// film's), and one sharp read aliases (it was 1.25 levels sharper than the pixel):
// textured_sun albedo rRMSE Suzanne / cube 0.040 / 0.041 -> 0.034 / 0.036, indirect over
// four sample patterns 0.0623 -> 0.0594, direct 0.0126 -> 0.0116 (default pattern, one
// read a cell, spans 0.5 / 0.6 / 0.75 / 1.0 / 1.25: 0.0638 / 0.0617 / 0.0599 / 0.0614 /
// 0.0669; 2x2 over 0.6: 0.0627; docs/fidelity.md "The pixel centre's texture read").
// Sharper cells alias where an image is minified (test_textures' minified mean 1.4% high
// with cells 0.75 levels sharper). Cost, textured frames only: on llvmpipe the loops cost
// even where one cell is read (textured_sun at 1920x1080, G-buffer 0.41 / 0.49 -> 0.78 /
// 0.91 s min / median on the loaded host).
#ifdef FILM_SAMPLE
const int IMAGE_TAPS = 1;
const float IMAGE_LOD_BIAS = -3.25;
#else
const int IMAGE_TAPS = 4;
const float IMAGE_LOD_BIAS = -1.25;  // the light views' and the material table's reads
#endif
#ifdef PIXEL_CENTRE
const int CENTRE_GRID = 3;
const float CENTRE_SPAN = 0.8;
const float CELL_TEXELS = 1.0;
#endif

// An 8-bit sRGB image (geometry.cycles_encoded) as Cycles reads it, filtered as its bytes
// and then decoded, at level lod: level 0 from `level0` (its bytes, bilinear), the levels
// from 1 in linear light from `coarse` (level 1 and its mip chain: the means of those
// values, image_levels.frag), the two mixed between level 0 and 1 as the GL mixes levels.
vec3 encoded_rgb(sampler2D level0, sampler2D coarse, vec2 uv, float lod) {
    vec3 fine = vec3(0.0), far = vec3(0.0);
    if (lod < 1.0) fine = srgb_decode(textureLod(level0, uv, 0.0).rgb);
    if (lod > 0.0) far = textureLod(coarse, uv, max(lod, 1.0) - 1.0).rgb;
    return mix(fine, far, clamp(lod, 0.0, 1.0));
}

// One anisotropic read at uv of the footprint dx, dy (lx, ly: their lengths in texels).
vec3 anisotropic_rgb(sampler2D mipped, sampler2D level0, sampler2D coarse, bool encoded,
                     vec2 uv, vec2 dx, vec2 dy, float lx, float ly, float bias) {
    vec2 axis = lx > ly ? dx : dy;
    float longer = max(lx, ly), shorter = min(lx, ly);
    float taps = clamp(ceil(longer / max(shorter, 1e-8)), 1.0, float(IMAGE_TAPS));
    float lod = log2(max(longer / taps, 1e-8)) + bias;
    vec3 sum = vec3(0.0);
    for (int i = 0; i < IMAGE_TAPS; ++i) {
        if (float(i) >= taps) break;
        vec2 p = uv + axis * ((float(i) + 0.5) / taps - 0.5);
        sum += encoded ? encoded_rgb(level0, coarse, p, lod) : textureLod(mipped, p, lod).rgb;
    }
    return sum / taps;
}

// A shaded image's colour at uv: an encoded one through encoded_rgb, others from `mipped`
// as the GL filters its levels; a film sample's one read, a centre's grid (above). The
// derivatives are taken before any branch.
vec3 image_rgb(sampler2D mipped, sampler2D level0, sampler2D coarse, bool encoded, vec2 uv) {
    vec2 dx = dFdx(uv), dy = dFdy(uv);
    vec2 size = vec2(textureSize(mipped, 0));
    float lx = length(dx * size), ly = length(dy * size);
#ifdef PIXEL_CENTRE
    float n = clamp(ceil(CENTRE_SPAN * max(lx, ly) / CELL_TEXELS), 1.0, float(CENTRE_GRID));
    float cell = CENTRE_SPAN / n;
    vec3 sum = vec3(0.0);
    for (int j = 0; j < CENTRE_GRID; ++j) {
        if (float(j) >= n) break;
        for (int i = 0; i < CENTRE_GRID; ++i) {
            if (float(i) >= n) break;
            vec2 o = cell * (vec2(i, j) + 0.5 - 0.5 * n);
            sum += anisotropic_rgb(mipped, level0, coarse, encoded, uv + dx * o.x + dy * o.y,
                                   dx * cell, dy * cell, lx * cell, ly * cell, 0.0);
        }
    }
    return sum / (n * n);
#else
    return anisotropic_rgb(mipped, level0, coarse, encoded, uv, dx, dy, lx, ly,
                           IMAGE_LOD_BIAS);
#endif
}

#ifdef TEXTURES
uniform bool u_textured;
uniform sampler2D u_base_texture;
uniform sampler2D u_base_level0;
uniform sampler2D u_base_coarse;
uniform bool u_base_encoded;

// u_textured is a uniform: the branch is uniform, so image_rgb's derivatives stay defined
// (materials without an image skip its reads).
vec3 base_color(vec2 uv) {
    if (!u_textured) return u_albedo;
    return image_rgb(u_base_texture, u_base_level0, u_base_coarse, u_base_encoded, uv);
}
#else
vec3 base_color(vec2 uv) {
    return u_albedo;
}
#endif

// The shading normal, or the triangle's own where the mesh's is zero or not a number.
// The derivatives are taken unconditionally: they are undefined in divergent branches.
vec3 surface_normal(vec3 n, vec3 world) {
    vec3 face = cross(dFdx(world), dFdy(world));
    float len = length(n);
    if (len > 1e-20 && !isnan(len) && !isinf(len)) return n / len;
    float face_len = length(face);
    return face_len > 0.0 ? face / face_len : vec3(0.0, 0.0, 1.0);
}

#ifdef ALPHA  // cut-outs: some material of the scene has an alpha under the threshold
uniform float u_alpha;
uniform bool u_alpha_textured;
uniform sampler2D u_alpha_texture;

// Whether the surface is cut out at uv (scene.ALPHA_CLIP): the image's alpha, else the
// plain value. Called where discard may follow, after every derivative is taken.
bool cut_out(vec2 uv) {
    float image_alpha = texture(u_alpha_texture, uv).a;  // outside the uniform branch
    return (u_alpha_textured ? image_alpha : u_alpha) < 0.5;
}
#else
bool cut_out(vec2 uv) { return false; }
#endif

#ifdef NORMAL_MAP
in vec3 v_object_normal;
in vec4 v_tangent;
flat in vec3 v_n0;
flat in vec3 v_n1;
flat in vec3 v_n2;
uniform bool u_normal_mapped;
uniform sampler2D u_normal_texture;  // Non-Color: the tangent-space normal as 0.5 + n / 2
uniform float u_normal_strength;

// Cycles' tangent-space Normal Map (svm_node_normal_map) of the image at uv: c = 2 texel - 1,
// c.xy *= strength, c.z = mix(1, c.z, saturate(strength)), then c.x T + c.y B + c.z N with
// B = sign cross(N, T) of the interpolated (unnormalised) object-space normal and tangent,
// to world space by the normal matrix. The smooth normal n where the mesh has no tangents.
vec3 mapped_normal(vec3 n, vec2 uv) {
    vec3 c = 2.0 * texture(u_normal_texture, uv).rgb - 1.0;  // outside the branch below
    if (!u_normal_mapped || dot(v_tangent.xyz, v_tangent.xyz) == 0.0) return n;
    float strength = max(u_normal_strength, 0.0);
    c.xy *= strength;
    c.z = mix(1.0, c.z, min(strength, 1.0));
    vec3 b = v_tangent.w * cross(v_object_normal, v_tangent.xyz);
    vec3 m = mat3(v_n0, v_n1, v_n2) * (c.x * v_tangent.xyz + c.y * b + c.z * v_object_normal);
    float len = length(m);
    return len > 1e-20 && !isnan(len) && !isinf(len) ? m / len : n;
}
#else
vec3 mapped_normal(vec3 n, vec2 uv) { return n; }
#endif

#ifdef BUMP  // Bump nodes on images: some material of the scene has one
uniform bool u_bumped;
uniform sampler2D u_bump_texture;  // the height: its colour's gray()
uniform bool u_bump_closest;  // the image's Interpolation: Closest, else Linear
uniform bool u_bump_repeat;  // its Extension: Repeat, else Extend
uniform float u_bump_strength;
uniform float u_bump_distance;  // negative with Invert
uniform float u_bump_filter_width;

ivec2 bump_texel(ivec2 t, ivec2 size) {
    return u_bump_repeat ? (t % size + size) % size : clamp(t, ivec2(0), size - 1);
}

// The height at uv as Cycles reads an image without mipmaps: its texels at full precision,
// interpolated with float weights (a sampler's filtering has 8-bit weights on many GPUs,
// too coarse for differences over a tenth of a pixel).
float bump_height(vec2 uv) {
    ivec2 size = textureSize(u_bump_texture, 0);
    vec2 p = uv * vec2(size);
    if (u_bump_closest)
        return gray(texelFetch(u_bump_texture, bump_texel(ivec2(floor(p)), size), 0).rgb);
    p -= 0.5;
    ivec2 t = ivec2(floor(p));
    vec2 f = p - floor(p);
    float h00 = gray(texelFetch(u_bump_texture, bump_texel(t, size), 0).rgb);
    float h10 = gray(texelFetch(u_bump_texture, bump_texel(t + ivec2(1, 0), size), 0).rgb);
    float h01 = gray(texelFetch(u_bump_texture, bump_texel(t + ivec2(0, 1), size), 0).rgb);
    float h11 = gray(texelFetch(u_bump_texture, bump_texel(t + ivec2(1, 1), size), 0).rgb);
    return mix(mix(h00, h10, f.x), mix(h01, h11, f.x), f.y);
}

// Cycles' Bump node (svm_node_set_bump) on the image's height at uv, from the normal n (the
// smooth one facing the viewer, or a Normal Map's): the height at the point and at
// Filter Width pixels along each screen axis (Cycles' ray differentials, here the
// derivatives of the world position and of the UVs), N' = normalize(fw |det| n -
// distance sign(det) ((h_x - h_c) R_x + (h_y - h_c) R_y)), R_x = dPdy x n, R_y = n x dPdx,
// det = dPdx . R_x; then mixed with n by Strength. Derivatives first: every pixel takes them.
vec3 bumped_normal(vec3 n, vec3 world, vec2 uv) {
    vec3 dpdx = dFdx(world);
    vec3 dpdy = dFdy(world);
    vec2 duvdx = dFdx(uv);
    vec2 duvdy = dFdy(uv);
    if (!u_bumped) return n;
    float fw = u_bump_filter_width;
    float h_c = bump_height(uv);
    float h_x = bump_height(uv + fw * duvdx);
    float h_y = bump_height(uv + fw * duvdy);
    vec3 rx = cross(dpdy, n);
    vec3 ry = cross(n, dpdx);
    float det = dot(dpdx, rx);
    vec3 m = fw * abs(det) * n - u_bump_distance * sign(det) * ((h_x - h_c) * rx
                                                                + (h_y - h_c) * ry);
    float len = length(m);
    if (!(len > 0.0) || isinf(len)) return n;
    float strength = max(u_bump_strength, 0.0);
    return normalize(strength * (m / len) + (1.0 - strength) * n);
}
#else
vec3 bumped_normal(vec3 n, vec3 world, vec2 uv) { return n; }
#endif

#ifdef SPECULAR
#include "brdf.glsl"

// Principled BSDF socket values (scene.Material), or a Glossy BSDF of u_glossy_color mixed
// with a diffuse of the base colour, when u_glossy_weight > 0.
uniform float u_roughness;
uniform float u_metallic;
uniform float u_ior;
uniform float u_specular_ior_level;
uniform vec3 u_specular_tint;
uniform float u_coat_weight;
uniform float u_coat_roughness;
uniform float u_coat_ior;
uniform vec3 u_coat_tint;
uniform bool u_multiscatter;
uniform vec3 u_glossy_color;
uniform float u_glossy_weight;

#ifdef PIXEL_CLOSURES  // images into Roughness and Metallic (closures set up per pixel)
uniform bool u_roughness_textured;
uniform bool u_metallic_textured;
uniform sampler2D u_roughness_texture;
uniform sampler2D u_metallic_texture;

float material_roughness(vec2 uv) {
    return u_roughness_textured ? gray(texture(u_roughness_texture, uv, SHADED_LOD_BIAS).rgb)
                                : u_roughness;
}
float material_metallic(vec2 uv) {
    return u_metallic_textured ? gray(texture(u_metallic_texture, uv, SHADED_LOD_BIAS).rgb)
                               : u_metallic;
}
#else
float material_roughness(vec2 uv) { return u_roughness; }
float material_metallic(vec2 uv) { return u_metallic; }
#endif
float material_specular_ior_level(vec2 uv) { return u_specular_ior_level; }
float material_coat_weight(vec2 uv) { return u_coat_weight; }

Principled material_principled(vec2 uv) {
    return Principled(base_color(uv), material_metallic(uv), material_roughness(uv), u_ior,
                      material_specular_ior_level(uv), u_specular_tint,
                      material_coat_weight(uv), u_coat_roughness, u_coat_ior, u_coat_tint,
                      u_multiscatter);
}

// What Cycles builds of the material at uv seen at cos(n, v) = mu.
Closures material_closures(vec2 uv, float mu) {
    if (u_glossy_weight > 0.0) {  // a Mix Shader's shares: no layering between them
        Closures c = glossy_closures(u_glossy_color, material_roughness(uv), mu,
                                     u_multiscatter);
        c.metal_w *= u_glossy_weight;
        c.metal_weight *= u_glossy_weight;
        c.diffuse = base_color(uv);
        return c;
    }
    return principled_closures(material_principled(uv), mu);
}

// The diffuse weight the bounce leaves with (brdf.glsl's principled_bounce_diffuse); a Mix
// Shader's diffuse share has no layer above it.
vec3 material_bounce_diffuse(vec2 uv, float mu) {
    if (u_glossy_weight > 0.0) return base_color(uv);
    return principled_bounce_diffuse(material_principled(uv), mu);
}
#endif
