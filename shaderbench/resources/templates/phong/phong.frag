#version 330 core
// Per-fragment Phong. L points FROM the light; V from the fragment to the camera.
//   R        = reflect(L, N)
//   diffuse  = max(-(N.L), 0)                  Lambert's cosine law
//   specular = pow(max(V.R, 0), shininess)     0 where diffuse == 0
//   color    = ambient * Cd + Kd * Cd * Cl * diffuse + Ks * Cl * specular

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

void main() {
    vec3 N = normalize(v_normal);
    vec3 L = normalize(u_light_dir);
    vec3 V = normalize(u_camera_pos - v_world_pos);
    vec3 R = reflect(L, N);
    float diffuse = max(-dot(N, L), 0.0);
    float specular = diffuse > 0.0 ? pow(max(dot(V, R), 0.0), u_shininess) : 0.0;
    vec3 color = u_ambient_color * u_diffuse_color
               + u_kd * u_diffuse_color * u_light_color * diffuse
               + u_ks * u_light_color * specular;
    frag_color = vec4(color, 1.0);
}
