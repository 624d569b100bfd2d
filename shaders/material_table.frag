// Each material's closures as functions of the view, cos(n, v) = mu (brdf.glsl's, for its
// plain socket values): the G-buffer and the light maps read them here (material_table.glsl)
// instead of setting them up at every pixel, whose table lookups were the costly part. A
// block of 7 rows per material, texel i at mu = i / (width - 1). What depends on the base
// colour (the diffuse weight's colour, the metal's F0 and so its multiple scattering) the
// reader adds, per pixel: here the base colour is 1.
#define SPECULAR
#include "surface.glsl"
#include "ltc.glsl"

uniform int u_first_row;  // this material's block
uniform int u_mu_samples;  // the texels of a row

layout(location = 0) out vec4 out_row;

void main() {
    int k = int(gl_FragCoord.y) - u_first_row;
    float mu = floor(gl_FragCoord.x) / float(u_mu_samples - 1);
    Closures c = material_closures(vec2(0.0), mu);
    float r = sqrt(c.alpha);
    float e = table2(u_ggx_e, r, mu);
    if (k == 0) {
        out_row = vec4(c.diffuse, e);  // the diffuse weight per unit base colour
    } else if (k == 1) {
        out_row = vec4(c.spec_w, c.coat_w.x);
    } else if (k == 2) {
        out_row = vec4(c.metal_weight, table2(u_ggx_eavg, r, 0.0));
    } else if (k == 3) {  // the albedos of the dielectric lobe and of the coat
        vec3 spec = e * c.spec_w * mix(c.spec_f0, vec3(1.0), ior_s(r, mu, c.spec_eta));
        float rc = sqrt(c.coat_alpha);
        float coat = c.coat_w.x * table2(u_ggx_e, rc, mu)
                     * mix(f0_from_ior(c.coat_eta), 1.0, ior_s(rc, mu, c.coat_eta));
        out_row = vec4(spec, coat);
    } else if (k == 4) {  // the lobe's mean Schlick and F82 terms (the metal's albedo)
        vec4 amp = table2_rgba(u_ltc_amp, r, sqrt(clamp(1.0 - mu, 0.0, 1.0)));
        out_row = vec4(amp.y, amp.z, c.spec_eta, c.coat_eta);
    } else if (k == 5) {
        out_row = vec4(c.spec_f0, sqrt(c.coat_alpha));
    } else {  // the diffuse weight a bounce leaves with (the light maps' flux)
        out_row = vec4(material_bounce_diffuse(vec2(0.0), mu), 0.0);
    }
}
