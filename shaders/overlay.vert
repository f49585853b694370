#version 330 core
// Overlay lines and points (wireframe, picked vertex, muscles, markers), one colour per vertex.
layout(location = 0) in vec3 in_position_mm;
layout(location = 1) in vec4 in_colour;
layout(location = 2) in float in_size_px;
uniform mat4 u_camera_from_mesh;
uniform mat4 u_clip_from_camera;
uniform float u_depth_bias;
out vec4 v_colour;
void main() {
  vec4 clip = u_clip_from_camera * (u_camera_from_mesh * vec4(in_position_mm, 1.0));
  clip.z -= u_depth_bias * clip.w;
  gl_Position = clip;
  gl_PointSize = in_size_px;
  v_colour = in_colour;
}
