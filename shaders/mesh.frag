#version 330 core
// Skin shading: a warm key light, a cool fill, a rim light and soft specular (Blinn-Phong).
in vec3 v_position_in_camera;
in vec3 v_normal_in_camera;
in vec3 v_tint;
uniform vec3 u_base_colour;
out vec4 out_colour;
void main() {
  vec3 n = normalize(v_normal_in_camera);
  vec3 v = normalize(-v_position_in_camera);
  if (dot(n, v) < 0.0) n = -n;  // back faces seen through openings shade like front faces
  vec3 key = normalize(vec3(0.45, 0.55, 0.70));
  vec3 fill = normalize(vec3(-0.6, 0.1, 0.5));
  float diffuse = 0.78 * max(dot(n, key), 0.0) + 0.25 * max(dot(n, fill), 0.0);
  float spec = pow(max(dot(n, normalize(key + v)), 0.0), 40.0) * 0.18;
  float rim = pow(1.0 - max(dot(n, v), 0.0), 3.0) * 0.25;
  vec3 albedo = mix(u_base_colour, v_tint, v_tint == vec3(0.0) ? 0.0 : 0.65);
  vec3 colour = albedo * (0.18 + diffuse) + vec3(spec) + rim * vec3(0.55, 0.65, 0.8);
  out_colour = vec4(pow(colour, vec3(1.0 / 1.1)), 1.0);
}
