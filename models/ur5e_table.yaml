# A 3-D scenario on a real-robot-class arm (issue 13): the UR5e-class arm of
# models/robots/ur5e.urdf on a table, its hand pointing down, pressing on the table top beside a
# box that an overhead camera watches; full 6-D initial estimation error. Keys not written take
# the loader's defaults (models/README.md).
name: ur5e_table
description: >-
  UR5e-class arm (models/robots/ur5e.urdf), table top z_w = 0, box watched by an overhead camera,
  hand pressing down at 20 N 10 cm beside the box; without Q_phi in free flight (with it, the
  wrist spins into a singularity: docs/findings.md).

robot:
  kind: urdf
  urdf: robots/ur5e.urdf      # relative to this file
  base_link: base_link        # the base frame is the world frame
  tip_link: tool0             # the flange: the hand frame
  gravity: [0, 0, -9.81]      # in the plane of motion now: g(q) enters plant and law [m/s^2]

camera:
  p_wc: [0.50, 0.13, 1.2]     # 1.2 m above the box [m]
  xi_theta_wc: [pi, 0, 0]     # looking straight down
  focal: 1.0                  # normalised image coordinates (lambda_f = 1)

target:
  p_wo: [0.50, 0.13, 0]       # the box on the table [m]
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
  K_s: [10, 10, 10, 10, 10, 10]
  k_F: 25
  alpha: 1.0
  K_c: [40, 40, 40, 20, 20, 20]
  K_e: [50, 50, 50, 50, 50, 50]
  f_n_d: 20                   # [N]
  # Desired g_ho: the box 10 cm from the hand along -y_h, the hand's z down (R_wh = R_ho^T,
  # a half turn about (1, -1, 0)/sqrt 2: the hand's x along -y_w).
  p_d: [0, -0.1, 0]
  xi_theta_d: [2.221441469079183, -2.221441469079183, 0]
  project_in_free_flight: false  # with the paper's true the wrist spins into a singularity at t = 0.46 s
  image_prediction: hold      # a sampled camera's frames: hold the last (zero-order) or extrapolate (MODEL.md §4)

initial:
  q: [pi, -pi/2, pi/2, -pi/2, -pi/2, 0]  # [rad]: the hand 0.49 m above the table, pointing down, 9 cm off the goal
  p_ee: [0.02, -0.01, 0.015]             # g_ee(0): a full 6-D estimation error [m]
  xi_theta_ee: [0.05, -0.04, 0.1]        # [rad]

simulation:
  t_end: 3.0
