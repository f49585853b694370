#version 330 core
// Face mesh: positions in mesh mm, smooth per-vertex normals, an optional per-vertex tint.
layout(location = 0) in vec3 in_position_mm;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_tint;
uniform mat4 u_camera_from_mesh;
uniform mat4 u_clip_from_camera;
out vec3 v_position_in_camera;
out vec3 v_normal_in_camera;
out vec3 v_tint;
void main() {
  vec4 p = u_camera_from_mesh * vec4(in_position_mm, 1.0);
  v_position_in_camera = p.xyz;
  v_normal_in_camera = mat3(u_camera_from_mesh) * in_normal;
  v_tint = in_tint;
  gl_Position = u_clip_from_camera * p;
}
