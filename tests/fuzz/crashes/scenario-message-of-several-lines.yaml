# The paper's own closed-loop model, (27) with (33) as printed (MODEL.md Â§7 (A)): the check
# of the paper's algebra. Along it V-dot = -x^T N^T K N x holds identically (w = 0), which the
# toolkit shows to integrator accuracy. Gains, camera, target and surface are the pape
'sr# (MODEL.mrad/s]

certificate:                  # tolerances of vff certify (MODEL.md Â§8)
  closure¡‹“ÅßÎ×0e-8
  identity_tol: 1.0e-6
  identity_tol_loose: 1.0e-2
  floor: 1.0e-15              # x max nuKnu; rows below it are round-off, not assessed
  integral_tol: 1.0e-6
  convergence_tol: 1.0e-6
