# A 3-D scenario on a redundant real-robot-class arm (issue 13): the 7-joint Panda-class arm of
# models/robots/panda.urdf mounted on a table, a 10 cm probe on its flange pointing down,
# pressing on the table top beside a box that an overhead camera watches; full 6-D initial
# estimation error. Keys not written take the loader's defaults (models/README.md).
name: panda_table
description: >-
  Panda-class 7-joint arm (models/robots/panda.urdf) with a 10 cm probe, table top z_w = 0,
  box watched by an overhead camera, probe pressing down at 15 N 10 cm beside the box; the
  self-motion is left to K_s (MODEL.md §6, redundancy). The joint limits of the URDF are
  reported, not enforced: with these (the paper's) gains the arm exceeds its velocity and torque
  limits (docs/findings.md).

robot:
  kind: urdf
  urdf: robots/panda.urdf     # relative to this file
  base_link: panda_link0      # the base frame is the world frame (the arm stands on the table)
  tip_link: panda_link8       # the flange
  tool:
    p: [0, 0, 0.1]            # a 10 cm probe along the flange's z: the hand frame at its tip [m]
  gravity: [0, 0, -9.81]

camera:
  p_wc: [0.55, 0.0, 1.2]      # 1.2 m above the box [m]
  xi_theta_wc: [pi, 0, 0]     # looking straight down
  focal: 1.0

target:
  p_wo: [0.55, 0.0, 0]        # the box on the table [m]
  xi_theta_wo: [0, 0, 0]
  features:                   # four corners of the box's 8 cm top, 6 cm up, and one on the table: not coplanar
    - [0.04, 0.04, 0.06]
    - [-0.04, 0.04, 0.06]
    - [-0.04, -0.04, 0.06]
    - [0.04, -0.04, 0.06]
    - [0.0, 0.05, 0.0]

contact:
  model: rigid
  normal: [0, 0, 1]           # the table top z_w = 0, free space above
  offset: 0

controller:
  K_s: [10, 10, 10, 10, 10, 10, 10]
  k_F: 25
  alpha: 1.0
  K_c: [40, 40, 40, 20, 20, 20]
  K_e: [50, 50, 50, 50, 50, 50]
  f_n_d: 15                   # [N]
  # Desired g_ho: the box 10 cm from the probe tip along -y_h, the hand's z down (R_wh = R_ho^T,
  # a half turn about (1, -1, 0)/sqrt 2: the hand's x along -y_w).
  p_d: [0, -0.1, 0]
  xi_theta_d: [2.221441469079183, -2.221441469079183, 0]
  project_in_free_flight: false
  image_prediction: hold

initial:
  q: [0.0, 0.35, 0.15, -2.35, -0.25, 2.9, 1.85]  # [rad]: the probe 10.7 cm above the table, off the goal in all six directions
  p_ee: [0.02, -0.01, 0.015]             # g_ee(0): a full 6-D estimation error [m]
  xi_theta_ee: [0.05, -0.04, 0.1]        # [rad]

simulation:
  t_end: 3.0
