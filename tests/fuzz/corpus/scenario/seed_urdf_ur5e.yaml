robot:
  kind: urdf
  urdf: models/robots/ur5e.urdf
  base_link: base_link
  tip_link: tool0
initial:
  q: [pi, -pi/2, pi/2, -pi/2, -pi/2, 0]
