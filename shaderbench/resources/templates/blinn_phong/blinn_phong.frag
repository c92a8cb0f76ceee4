#version 330 core
// Per-fragment Blinn-Phong. L points FROM the light; V from the fragment to the camera.
//   H        = normalize(V - L)                 half vector between V and the light vector -L
//   diffuse  = max(-(N.L), 0)                   Lambert's cosine law
//   specular = pow(max(N.H, 0), shininess)      0 where diffuse == 0
//   color    = ambient * Cd + Kd * Cd * Cl * diffuse + Ks * Cl * specular
//
// The angle between N and H is about half the angle between R and V (exactly half when
// V, L and N lie in one plane), so for the same highlight size the Blinn-Phong exponent is
// about 4x the Phong one: u_shininess = 192 here matches phong_sphere's 48.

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

out vec4 frag_color;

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
    float diffuse = max(-dot(N, L), 0.0);
    float NdotH = max(dot(N, H), 0.0);
    // pow(0, 0) is undefined in GLSL: the exponent stays >= 1.
    float specular = diffuse > 0.0 ? pow(NdotH, max(u_shininess, 1.0)) : 0.0;
    vec3 color = u_ambient_color * u_diffuse_color
               + u_kd * u_diffuse_color * u_light_color * diffuse
               + u_ks * u_light_color * specular;
    frag_color = vec4(color, 1.0);
}
