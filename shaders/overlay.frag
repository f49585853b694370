#version 330 core
in vec4 v_colour;
uniform int u_round_points;
out vec4 out_colour;
void main() {
  if (u_round_points == 1) {
    vec2 d = gl_PointCoord - vec2(0.5);
    if (dot(d, d) > 0.25) discard;
  }
  out_colour = v_colour;
}
