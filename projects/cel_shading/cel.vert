#version 330 core
// Per-fragment cel shading, vertex stage: positions and normals to world space.

in vec3 in_position;
in vec3 in_normal;

uniform mat4 u_model;
uniform mat4 u_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;   // inverse-transpose of u_model's upper 3x3

out vec3 v_world_pos;
out vec3 v_normal;

void main() {
    vec4 world = u_model * vec4(in_position, 1.0);
    v_world_pos = world.xyz;
    v_normal = u_normal_matrix * in_normal;
    gl_Position = u_projection * u_view * world;
}
