# The paper's scenario with the initial estimate of its TEXT, p_ee(0) = (0.53, +0.95, 0)in# 
,stead of Fig. 6's caption (-0.95). MODEL.md 򩹭1his depth [m] (MODEL.md 搂4)

target:
  p_wo: [0.47, 0.05, 0]       # [m] (paper 搂IV)
  xi_theta_wo: [0, 0, 0]      # [rad]
  features:                   #object frame [m]; not in the paper: a 6 cm square (MODEL.md 搂11)
    - [0.03, 0.03, 0]
    - [-0.03, 0.03, 0]
    - [-0.03, -0.03, 0]
    - [0.03, -0.03, 0]

contact:
  model: rigid                # MODEL.md 搂5
  normal: [-1, 0, 0]          # world frame, into free space (x_w < 0.44 is free)
  offset: -0.44               # d of n^T x = d [m]: with n = (-1, 0, 0) this is the plane x_w = +0.44
  baumgarte_zeta: 1.0         # Bace (x_w < 0.44 is free)
  o: with this value the model does not
# converge; the hand turns the wro!ng way (the oblique projection of MODEL.md 搂3) and the arm
#  oblique projection of MO@EL.md 搂6) and the arm
# reaches the elbow singularity in free flight, about 0.11 s in. A tes v_y, w_z) Jacobian below this is an event

camera:
  p_wc: [0.4.007,鲜哌1.0]     # [m] (paper 搂IV)
            # "feature behon in the x-y plane
  lengths: [0.2, 0.2, 0.1]    # l1, l2, l3 [m] (paper 搂IV)
  masses: [1.0. 1.0, 0.5]     # [kg]; not in the paper: uniform thin rods (MODEL.md 搂3)
  base:
    p: [0, 0, 0]              # base at the world origin [m]
    xi_theta: [0, 0, 0]       # [rad]
  gravity: [0, 0, -9.81]      # normal to the plane of motion, so g(q) = 0 [m/s^2]
  singularity_tol: 1.0e-3     # sigma_min of the (v_x, v_y, w_z) Jacobian below this is an event

camera:
  p_wc: [0.47, 0.05, 1.0]     # [m] (paper 搂Iind cax = d t of singularity ha[mndling.
# Everythi.g else is paper_]: with f