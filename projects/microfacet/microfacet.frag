#version 330 core
// Cook-Torrance microfacet BRDF: GGX distribution, Smith-Schlick geometry, Schlick Fresnel.
// L points FROM the light; V from the fragment to the camera; H = normalize(V - L).
//   alpha    = roughness^2                  roughness >= MIN_ROUGHNESS (perceptual -> GGX)
//   D        = alpha^2 / (pi ((N.H)^2 (alpha^2 - 1) + 1)^2)          GGX / Trowbridge-Reitz
//   G        = G1(N.L) G1(N.V),  G1(x) = x / (x (1 - k) + k),  k = (roughness + 1)^2 / 8
//   F        = F0 + (1 - F0) (1 - V.H)^5,   F0 = mix(0.04, base color, metalness)
//   specular = D G F / (4 N.L N.V)                                   (the BRDF's value)
//   diffuse  = (1 - F) (1 - metalness) base color / pi               (Lambert, energy kept)
//   color    = ambient * base color + (diffuse + specular) * light * intensity * N.L
// Linear output, no tone mapping: intensity = pi makes a white Lambert surface lit head-on
// exactly 1, the scale of phong_sphere.
//
// Numerically safe forms:
// - D: (N.H)^2 (alpha^2 - 1) + 1 = (1 - (N.H)^2) + (N.H alpha)^2. Near the highlight N.H is
//   close to 1 and 1 - (N.H)^2 cancels: in float32 it is off by ~1e-7 (rounding, and N, H
//   being unit only to ~1e-7), against alpha^2 >= 4.1e-6 at the roughness floor: D is off
//   by up to ~13%. Here 1 - (N.H)^2 is |N x H|^2, from the cross product, whose error
//   shrinks with the angle itself (Filament's D_GGX does the same): D is off by < 1e-4.
//   The sum is >= alpha^2 > 0 for unit N, H, so D is finite everywhere; D = 0 where
//   N.H <= 0 (microfacets facing away).
// - specular: G / (4 N.L N.V) is 0/0 at grazing angles. The N.L and N.V of G cancel:
//   Vis = 1 / (4 (N.L (1 - k) + k) (N.V (1 - k) + k)), and k >= 0.13 bounds it by ~14.
// - N.V is clamped to >= 1e-4 (interpolated normals face slightly away at silhouettes);
//   the Fresnel power is multiplied out, not pow(): no pow(0, 0).

in vec3 v_world_pos;
in vec3 v_normal;

uniform vec3 u_camera_pos;
uniform vec3 u_light_dir;
uniform vec3 u_light_color;
uniform float u_light_intensity;  // radiance scale: pi lights white Lambert head-on to 1
uniform vec3 u_ambient_color;
uniform vec3 u_diffuse_color;     // the base colour: albedo (dielectric) or F0 (metal)
uniform float u_roughness;        // perceptual roughness, 0..1 (floored at MIN_ROUGHNESS)
uniform float u_metalness;        // 0 dielectric .. 1 metal

out vec4 frag_color;

const float PI = 3.14159265358979;
const float MIN_ROUGHNESS = 0.045;  // alpha^2 >= 4.1e-6: D stays finite in float32
const float MIN_NDOTV = 1e-4;
const vec3 DIELECTRIC_F0 = vec3(0.04);  // 4% reflectance at normal incidence (IOR ~1.5)

// normalize(v), or `fallback` where v is (nearly) zero and normalize would give NaN:
// a degenerate normal, the camera on the surface, V exactly opposite the light vector.
vec3 safe_normalize(vec3 v, vec3 fallback) {
    return dot(v, v) > 1e-20 ? normalize(v) : fallback;
}

void main() {
    vec3 N = safe_normalize(v_normal, vec3(0.0, 0.0, 1.0));
    vec3 L = safe_normalize(u_light_dir, vec3(0.0, -1.0, 0.0));
    vec3 V = safe_normalize(u_camera_pos - v_world_pos, N);
    vec3 H = safe_normalize(V - L, N);
    float NdotL = max(-dot(N, L), 0.0);
    float NdotV = max(dot(N, V), MIN_NDOTV);
    float NdotH = dot(N, H);
    float VdotH = clamp(dot(V, H), 0.0, 1.0);
    float roughness = clamp(u_roughness, MIN_ROUGHNESS, 1.0);
    float metalness = clamp(u_metalness, 0.0, 1.0);
    float alpha = roughness * roughness;

    vec3 NxH = cross(N, H);
    float a = NdotH * alpha;
    float t = alpha / (dot(NxH, NxH) + a * a);
    float D = NdotH > 0.0 ? t * t / PI : 0.0;

    float k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    float GL = NdotL * (1.0 - k) + k;
    float GV = NdotV * (1.0 - k) + k;
    float G = (NdotL / GL) * (NdotV / GV);
    float Vis = 0.25 / (GL * GV);

    vec3 F0 = mix(DIELECTRIC_F0, u_diffuse_color, metalness);
    float m = 1.0 - VdotH;
    float m5 = (m * m) * (m * m) * m;
    vec3 F = F0 + (1.0 - F0) * m5;

    vec3 specular = D * Vis * F;
    vec3 diffuse = (1.0 - F) * (1.0 - metalness) * u_diffuse_color / PI;
    vec3 color = u_ambient_color * u_diffuse_color
               + (diffuse + specular) * u_light_color * u_light_intensity * NdotL;
    frag_color = vec4(color, 1.0);
}
