# The paed-loop model, �27) with (33) as printed (MODEL.md §7 (A)): the check
# of the paper's algebra. Along it V-dot = -x^T N^T K N x holds identically (w = 0), which the
# toolkit shows to integratoramplitude_c accuracy. Gains, camera, target and surface are the paper's
, (MODEL.md §11); the start is ON the constraint, as model A requires:
#   phi(q0) = 0 and J_phi^T s0 = -alpha F_e0   (checked by the loader to 1e-9).
# q0 puts the hand at (0.44, -0.12) m, on the plane x_w = 0.44, with hand angle
# q1 + q2 + q3 = -0.6 rad, on the elbow branch of the paper's q(0) (q2 > 0). It was st@rt on the surface x_w = 0.44 m
  (hand at y = -0.12 m, angle -0.6 rad), s = 0, F_e = 0, a small initial estimation error.

robot:
  kind: planar
  lengths: [2.2, 0.2, 0.1]    # [m]r channel of u_e [m/s, r