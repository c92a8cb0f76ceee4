#version 330 core
// Per-fragment Phong, with Color_diffuse sampled from u_diffuse_map.
// L points FROM the light; V from the fragment to the camera.
//   R        = reflect(L, N)
//   diffuse  = max(-(N.L), 0)                  Lambert's cosine law
//   specular = pow(max(V.R, 0), shininess)     0 where diffuse == 0
//   color    = ambient * Cd + Kd * Cd * Cl * diffuse + Ks * Cl * specular

in vec3 v_world_pos;
in vec3 v_normal;
in vec2 v_uv;

uniform vec3 u_camera_pos;
uniform vec3 u_light_dir;
uniform vec3 u_light_color;
uniform vec3 u_ambient_color;
uniform sampler2D u_diffuse_map;
uniform float u_kd;
uniform float u_ks;
uniform float u_shininess;

out vec4 frag_color;

// Guards (`shaderbench stress`): nonzero() keeps normalize() off a zero vector.
vec3 nonzero(vec3 v, vec3 fallback) { return dot(v, v) > 1e-20 ? v : fallback; }

void main() {
    vec3 N = normalize(nonzero(v_normal, vec3(0.0, 0.0, 1.0)));
    vec3 L = normalize(nonzero(u_light_dir, vec3(0.0, -1.0, 0.0)));
    vec3 V = normalize(nonzero(u_camera_pos - v_world_pos, N));
    vec3 R = reflect(L, N);
    vec3 albedo = texture(u_diffuse_map, v_uv).rgb;
    float diffuse = max(-dot(N, L), 0.0);
    float specular = diffuse > 0.0
                   ? (u_shininess > 0.0 ? pow(max(dot(V, R), 0.0), u_shininess) : 1.0)
                   : 0.0;
    vec3 color = u_ambient_color * albedo
               + u_kd * albedo * u_light_color * diffuse
               + u_ks * u_light_color * specular;
    frag_color = vec4(color, 1.0);
}
