#version 330 core
// Per-fragment Phong. L points FROM the light; V from the fragment to the camera.
//   R        = reflect(L, N)
//   diffuse  = max(-(N.L), 0)                  Lambert's cosine law
//   specular = pow(max(V.R, 0), shininess)     0 where diffuse == 0
//   color    = ambient * Cd + Kd * Cd * Cl * diffuse + Ks * Cl * specular
// Guards (`shaderbench stress`): nonzero() keeps normalize() off a zero vector, pow(x, 0) = 1.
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
vec3 nonzero(vec3 v, vec3 fallback) { return dot(v, v) > 1e-20 ? v : fallback; }
void main() {
    vec3 N = normalize(nonzero(v_normal, vec3(0.0, 0.0, 1.0)));
    vec3 L = normalize(nonzero(u_light_dir, vec3(0.0, -1.0, 0.0)));
    vec3 V = normalize(nonzero(u_camera_pos - v_world_pos, N));
    vec3 R = reflect(L, N);
    float diffuse = max(-dot(N, L), 0.0);
    float specular = diffuse > 0.0 ? (u_shininess > 0.0 ? pow(max(dot(V, R), 0.0), u_shininess) : 1.0) : 0.0;
    vec3 color = u_ambient_color * u_diffuse_color
               + u_kd * u_diffuse_color * u_light_color * diffuse
               + u_ks * u_light_color * specular;
    frag_color = vec4(color, 1.0);
}
