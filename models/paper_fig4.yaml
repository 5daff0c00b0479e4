# The paper's simulation (§IV, Figs. 4-6) as resolved in MODEL.md §11.
# Every key of the schema (models/README.md) is written out; each value equals the
# loader's default, so this file is also the reference for what a missing key means.
name: paper_fig4
description: >-
  Paper §IV / MODEL.md §11: planar 3-link arm, camera above the target, plane x_w = 0.44 m,
  lambda_d = 5, initial estimate from Fig. 6's caption (p_ee_y = -0.95).

robot:
  kind: planar                # MODEL.md §3: joint axes along world z, motion in the x-y plane
  lengths: [0.2, 0.2, 0.1]    # l1, l2, l3 [m] (paper §IV)
  masses: [1.0, 1.0, 0.5]     # [kg]; not in the paper: uniform thin rods (MODEL.md §3)
  base:
    p: [0, 0, 0]              # base at the world origin [m]
    xi_theta: [0, 0, 0]       # [rad]
  gravity: [0, 0, -9.81]      # normal to the plane of motion, so g(q) = 0 [m/s^2]
  singularity_tol: 1.0e-3     # sigma_min of the (v_x, v_y, w_z) Jacobian below this is an event
  joint_limits: report        # the planar arm has no joint limits: nothing to watch
  torque_limits: report       # nor effort limits: the drives apply the law's torque

camera:
  p_wc: [0.47, 0.05, 1.0]     # [m] (paper §IV)
  xi_theta_wc: [pi, 0, 0]     # Rx(pi): the paper's 0 puts the target behind a +z camera (MODEL.md §11)
  focal: 1.0                  # lambda_f; not in the paper (MODEL.md §11)
  z_min: 1.0e-3               # "feature behind camera" below this depth [m] (MODEL.md §4)
  rate: 0                     # frames per second [Hz]; 0: continuous, the paper's camera (MODEL.md §4)
  latency: 0                  # [s] from taking a frame (or the image) to the controller using it
  pixel_noise: 0              # Gaussian noise per image coordinate and frame [image units]; needs rate > 0
  dropout: 0                  # probability that a frame is lost (the previous one is held)
  jitter: 0                   # [s] half-width of the frame times' uniform jitter; needs rate > 0
  outliers: 0                 # probability that a frame is corrupted (one feature off by a gross error); needs rate > 0
  outlier_size: 20            # sigma of that error per coordinate [image units]
  noise_seed: 1               # of the noise and the lost frames

target:
  p_wo: [0.47, 0.05, 0]       # [m] (paper §IV)
  xi_theta_wo: [0, 0, 0]      # [rad]
  features:                   # object frame [m]; not in the paper: a 6 cm square (MODEL.md §11)
    - [0.03, 0.03, 0]
    - [-0.03, 0.03, 0]
    - [-0.03, -0.03, 0]
    - [0.03, -0.03, 0]
  motion:
    kind: static              # the paper's target does not move (w = 0, Theorem 1)

contact:
  model: rigid                # MODEL.md §5
  normal: [-1, 0, 0]          # world frame, into free space (x_w < 0.44 is free)
  offset: -0.44               # d of n^T x = d [m]: with n = (-1, 0, 0) this is the plane x_w = +0.44
  moves_with_target: false    # the plane stays where it is (true: it is fixed to the target and moves with it, MODEL.md §5)
  baumgarte_zeta: 1.0         # Baumgarte damping ratio (MODEL.md §5)
  baumgarte_omega: 50.0       # Baumgarte frequency [rad/s]
  restitution: 0.0            # inelastic impact
  landing_speed: 1.0e-3       # [m/s] a rebound slower than this lands (e_r > 0 only)
  impact_map: plant           # actuators deliver no impulse (MODEL.md §5)
  integrate_impulse: true     # F_e jumps by the generalised impulse at an impact
  max_events: 100             # more contact events in one run is a "Zeno" failure
  stiffness: 1.0e+5           # compliant model only [N/m]
  damping: 1.0e+3             # compliant model only [N s/m]

controller:
  K_s: [10, 10, 10]           # K_s = 10 I_3 (paper §IV)
  k_F: 25
  alpha: 1.0
  K_c: [40, 40, 20, 20, 20, 40]
  K_e: [50, 50, 50, 50, 50, 50]
  lambda_d: 5                 # generalised set point; f_n -> 36.8 N at the goal (MODEL.md §5)
  p_d: [0.03, 0, 0]           # desired g_ho: the hand 3 cm in front of the target [m]
  xi_theta_d: [0, 0, 0]
  project_in_free_flight: true  # the paper applies Q_phi before the first contact too (MODEL.md §6)
  image_prediction: hold      # a sampled camera's frames: hold the last (zero-order) or extrapolate (MODEL.md §4)
  image_rate_frames: 2        # extrapolate: the frames whose least-squares line predicts the image (MODEL.md §4)
  fault: none                 # a deliberately broken controller for certificate tests (models/README.md)

initial:
  q: [-pi/2, pi/2, pi/2]      # [rad] (paper §IV)
  qd: [0, 0, 0]               # [rad/s]
  F_e: 0
  p_ee: [0.53, -0.95, 0]      # g_ee(0) from Fig. 6's caption; the text's +0.95 is paper_text_estimate.yaml
  xi_theta_ee: [0, 0, pi/4]

simulation:
  model: B                    # the physical closed loop (MODEL.md §7)
  t_end: 3.0                  # [s] (paper §IV)
  rtol: 1.0e-8
  atol: 1.0e-10
  output_dt: 1.0e-3           # [s]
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

tuning:                       # vff tune: gain optimisation (MODEL.md §10); optional section
  free: [K_s, k_F, alpha, K_c, K_e]  # gain groups that are tuned; the others stay frozen
  lower: 0.5                  # lower bound of every tuned gain (> 0: passivity needs positive gains)
  upper: 500                  # upper bound of every tuned gain
  t_end: 1.0                  # horizon T of the objective [s] (the impact is at t = 0.289 s)
  w_c: [1, 1, 1, 1, 1, 1]     # W_c (diagonal) on the pose error e_c
  w_e: 1                      # weight of |e_e|^2
  w_lambda: 1.0e-3            # weight of e_lambda^2 (= lambda_d^2 in free flight)
  w_tau: 1.0e-4               # weight of |tau|^2 [1/(N m)^2]
  tau_max: 400                # peak |tau_i| bound [N m] (the paper's gains reach 820 N m at t = 0)
  overshoot: -1               # allowed relative overshoot of f_n; negative: no overshoot constraint
  terminal_error: 1.0e-4      # each of e_c(T), e_e(T), e_lambda(T)/lambda_d within +-r; negative: none
  c_req: 0.1                  # sampled estimator level c*(K_e) >= c_req (an upper bound; the paper's K_e: 0.079); negative: none
  c_req_proven: false         # true: c_req must hold for the PROVEN level c_lo too (proven at the tuned gains after the optimisation, MODEL.md §9)
  aggregate_p: 8              # the aggregates use the 16th power of the ratio
  aggregate_window: 1.0e-4    # delta [s]; a peak wider than delta is bounded conservatively
  initial_conditions: []      # further g_ee(0) (p_ee, xi_theta_ee) for robust tuning, summed
  max_iterations: 80          # the paper's gains violate tau_max and c_req: Ipopt starts infeasible
  tol: 1.0e-6                 # Ipopt's tol
  rtol: 1.0e-8                # integration tolerances while tuning
  atol: 1.0e-10
  threads: 0                  # 0: one per initial condition, at most the hardware's
