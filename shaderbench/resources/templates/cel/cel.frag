#version 330 core
// Cel (toon) shading. L points FROM the light; V from the fragment to the camera.
//   diffuse  = max(-(N.L), 0)                    Lambert, as in Phong
//   band     = min(floor(diffuse * n + BAND_EPS), n - 1) / (n - 1),   n = u_bands >= 2
//   blinn    = pow(max(N.H, 0), shininess)       the Blinn-Phong highlight
//   specular = 1 where diffuse > 0 and blinn >= u_spec_threshold, else 0 (a hard edge)
//   rim      = 1 where N.V < u_rim_width, else 0 (an outline; width 0 turns it off)
//   color    = mix(ambient * Cd + Kd * Cd * Cl * band + Ks * Cl * specular, rim_color, rim)
//
// Stable band edges: the edge between bands k-1 and k sits at diffuse = (k - BAND_EPS) / n,
// not at k / n. Round values such as diffuse = 0.5 exactly (a flat face lit at 60 degrees)
// are common; with the edge exactly there a 1-ULP change of the input (another driver,
// another mesh export) flips the whole face between two bands. Moved by BAND_EPS, the edge
// lies only where diffuse varies continuously (curved surfaces), where it is a clean line.
// BAND_EPS = 1e-3 is far above float32 rounding of diffuse (~1e-7) and far below what the
// eye can see of a band's extent (a 0.1% shift of the edge).

in vec3 v_world_pos;
in vec3 v_normal;

uniform vec3 u_camera_pos;
uniform vec3 u_light_dir;
uniform vec3 u_light_color;
uniform vec3 u_ambient_color;
uniform vec3 u_diffuse_color;
uniform float u_kd;
uniform float u_ks;
uniform float u_shininess;
uniform int u_bands;             // diffuse levels, >= 2 (fewer is treated as 2)
uniform float u_spec_threshold;  // Blinn-Phong specular above this is a hard highlight
uniform vec3 u_rim_color;        // dark: an outline; bright: a rim light
uniform float u_rim_width;       // in N.V: 0 turns the rim off, 0.2 a thin outline

out vec4 frag_color;

const float BAND_EPS = 1e-3;

// normalize(v), or `fallback` where v is (nearly) zero and normalize would give NaN:
// a degenerate normal, the camera on the surface, V exactly opposite the light vector.
vec3 safe_normalize(vec3 v, vec3 fallback) {
    return dot(v, v) > 1e-20 ? normalize(v) : fallback;
}

// x in [0, 1] quantised to `bands` levels 0, 1/(bands-1), ..., 1 with the stable edges above.
float quantize(float x, int bands) {
    float n = float(max(bands, 2));
    return min(floor(x * n + BAND_EPS), n - 1.0) / (n - 1.0);
}

void main() {
    vec3 N = safe_normalize(v_normal, vec3(0.0, 0.0, 1.0));
    vec3 L = safe_normalize(u_light_dir, vec3(0.0, -1.0, 0.0));
    vec3 V = safe_normalize(u_camera_pos - v_world_pos, N);
    vec3 H = safe_normalize(V - L, N);
    float diffuse = max(-dot(N, L), 0.0);
    float band = quantize(diffuse, u_bands);
    float NdotH = max(dot(N, H), 0.0);
    // pow(0, 0) is undefined in GLSL: the exponent stays >= 1.
    float blinn = pow(NdotH, max(u_shininess, 1.0));
    float specular = diffuse > 0.0 && blinn >= u_spec_threshold ? 1.0 : 0.0;
    float NdotV = dot(N, V);
    float rim = u_rim_width > 0.0 && NdotV < u_rim_width ? 1.0 : 0.0;
    vec3 shaded = u_ambient_color * u_diffuse_color
                + u_kd * u_diffuse_color * u_light_color * band
                + u_ks * u_light_color * specular;
    vec3 color = mix(shaded, u_rim_color, rim);
    frag_color = vec4(color, 1.0);
}
