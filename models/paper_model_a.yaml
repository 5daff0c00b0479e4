# The paper's own closed-loop model, (27) with (33) as printed (MODEL.md §7 (A)): the check
# of the paper's algebra. Along it V-dot = -x^T N^T K N x holds identically (w = 0), which the
# toolkit shows to integrator accuracy. Gains, camera, target and surface are the paper's
# (MODEL.md §11); the start is ON the constraint, as model A requires:
#   phi(q0) = 0 and J_phi^T s0 = -alpha F_e0   (checked by the loader to 1e-9).
# q0 puts the hand at (0.44, -0.12) m, on the plane x_w = 0.44, with hand angle
# q1 + q2 + q3 = -0.6 rad, on the elbow branch of the paper's q(0) (q2 > 0). It was computed
# by two-link inverse kinematics of the wrist (0.44 - 0.1 cos(-0.6), -0.12 - 0.1 sin(-0.6))
# and is written with 17 significant digits; phi(q0) evaluates to 0 (to 1e-16).
name: paper_model_a
description: >-
  MODEL.md §7 (A): the paper's (27)+(33) from a consistent start on the surface x_w = 0.44 m
  (hand at y = -0.12 m, angle -0.6 rad), s = 0, F_e = 0, a small initial estimation error.

robot:
  kind: planar
  lengths: [0.2, 0.2, 0.1]    # [m] (paper §IV)
  masses: [1.0, 1.0, 0.5]     # [kg] (MODEL.md §3 defaults)
  base:
    p: [0, 0, 0]
    xi_theta: [0, 0, 0]
  gravity: [0, 0, -9.81]
  singularity_tol: 1.0e-3
  joint_limits: report
  torque_limits: report

camera:
  p_wc: [0.47, 0.05, 1.0]
  xi_theta_wc: [pi, 0, 0]     # Rx(pi), MODEL.md §11
  focal: 1.0
  z_min: 1.0e-3
  rate: 0                     # model (A) has the paper's continuous camera
  latency: 0
  pixel_noise: 0
  dropout: 0
  jitter: 0
  outliers: 0                 # probability that a frame is corrupted (one feature off by a gross error); needs rate > 0
  outlier_size: 20            # sigma of that error per coordinate [image units]
  noise_seed: 1

target:
  p_wo: [0.47, 0.05, 0]
  xi_theta_wo: [0, 0, 0]
  features:
    - [0.03, 0.03, 0]
    - [-0.03, 0.03, 0]
    - [-0.03, -0.03, 0]
    - [0.03, -0.03, 0]
  motion:
    kind: static              # the paper's target does not move (w = 0, Theorem 1)

contact:
  model: rigid
  normal: [-1, 0, 0]
  offset: -0.44               # the plane x_w = 0.44 (n^T x = d with n = (-1, 0, 0))
  moves_with_target: false    # the plane stays where it is (true: it is fixed to the target and moves with it, MODEL.md §5)
  baumgarte_zeta: 1.0
  baumgarte_omega: 50.0
  restitution: 0.0
  landing_speed: 1.0e-3       # [m/s] a rebound slower than this lands (e_r > 0 only)
  impact_map: plant
  integrate_impulse: true
  max_events: 100
  stiffness: 1.0e+5
  damping: 1.0e+3

controller:
  K_s: [10, 10, 10]           # paper §IV
  k_F: 25
  alpha: 1.0
  K_c: [40, 40, 20, 20, 20, 40]
  K_e: [50, 50, 50, 50, 50, 50]
  lambda_d: 5
  p_d: [0.03, 0, 0]
  xi_theta_d: [0, 0, 0]
  project_in_free_flight: true
  image_prediction: hold
  image_rate_frames: 2        # extrapolate: the frames whose least-squares line predicts the image (MODEL.md §4)
  fault: none                 # a deliberately broken controller for certificate tests (models/README.md)

initial:
  q: [-0.60899439483174411, 0.86618458130428977, -0.85719018647254563]   # [rad], on the surface
  s: [0, 0, 0]                # J_phi^T s0 = 0 = -alpha F_e0
  F_e: 0
  p_ee: [0.05, -0.08, 0]      # g_ee(0): a small initial estimation error [m]
  xi_theta_ee: [0, 0, 0.3]    # [rad]

simulation:
  model: A                    # MODEL.md §7 (A)
  t_end: 3.0
  rtol: 1.0e-8
  atol: 1.0e-10
  output_dt: 1.0e-3
  method: bdf
  max_steps: 2000000

excitation:                   # test input u_ext(t) of the certificate's passivity check (MODEL.md §8)
  enabled: false              # vff simulate applies it only when true
  seed: 1
  sines: 3                    # sinusoids per input channel
  f_min: 0.5                  # [Hz]
  f_max: 5.0                  # [Hz]
  amplitude_s: 1.0            # [N m] per u_s channel
  amplitude_F: 1.0            # u_F
  amplitude_c: 0.05           # per channel of Ad_{g_d^-1} u_h [m/s, rad/s]
  amplitude_e: 0.05           # per channel of u_e [m/s, rad/s]

certificate:                  # tolerances of vff certify (MODEL.md §8)
  closure_tol: 1.0e-8
  identity_tol: 1.0e-6
  identity_tol_loose: 1.0e-2
  floor: 1.0e-15              # x max nuKnu; rows below it are round-off, not assessed
  integral_tol: 1.0e-6
  convergence_tol: 1.0e-6
