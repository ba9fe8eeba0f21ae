# tiltgain vehicle file: the CLEVER tilting three-wheeler, read as closely as the paper allows.
#
# The PAPER PRESET. It is configs/clever.yaml with the one setting the paper itself uses and a
# vehicle team would not ship: the steer demand law of eq 6 (kinematic, delta_d = L*a_yd/V^2,
# i.e. the original CLEVER's mechanical steering delta_f = Rw*delta_w when K_dtheta = 0). With
# it the linear model reproduces figures 20-23 and the non-linear model the counter-steer and
# falling overshoot of figures 26-27; above about 57 km/h the vehicle turns against the demand
# in a steady turn, so no gain meets the criterion there and the sweep holds those rows. What
# each file is for and where they differ: docs/presets.md. How close it comes to the paper,
# row by row: docs/paper-reproduction.md. `tiltgain show configs/clever-paper.yaml` prints every
# value with the file it comes from.

extends: clever.yaml

name: CLEVER, paper preset (Berote, Darling & Plummer 2011, eq 6 kinematic steer demand)

controller:
  steer_demand: kinematic                  # eq 6, the paper's law; fails above ~57 km/h: docs/model.md

# >>> calibrated by docs/scripts/calibrate_preset.py: do not edit by hand
lateral:
  tyre_lag: front-only                     # the paper's "third order G1 and G2": docs/model.md
  sigma_f:
    value: 0.175 m
    assumed: >-
      calibrated (python docs/scripts/calibrate_preset.py): of 4641 grid points, 16 meet all 29 reachable constraints (of 31) of figures 14-23 and the text under front-only; this one has K_dtheta(30 km/h) nearest 0.4, then the largest margin
  sigma_r:
    value: 0.4 m
    assumed: >-
      not used under tyre_lag front-only (that axle is not lagged); the default file's value, kept for --set lateral.tyre_lag=both-axles
hydraulics:
  actuator: first-order                    # eq 57, the paper's design model (section 3.4); clever.yaml designs on coupled
  K_xv:
    value: 0.458256 1/rad
    assumed: >-
      tau = 0.23 s of eq 57 with K_q above; calibrated (python docs/scripts/calibrate_preset.py): of 4641 grid points, 16 meet all 29 reachable constraints (of 31) of figures 14-23 and the text under front-only; this one has K_dtheta(30 km/h) nearest 0.4, then the largest margin
# <<< calibrated
