# tiltgain study file: the spread of CLEVER's assumed values (configs/clever.yaml).
#
# Each range is the one the vehicle file's 'assumed:' reason gives (sigma_f, sigma_r), or an
# assumption of this study stated here: K_xv +-25 % (the tilt lag is fitted, not measured),
# K_theta 0.9-1.05 (between the balance angle and zero steady actuator moment, docs/model.md),
# the mass of the driver +-20 kg, the yaw inertia +-10 %.
#   tiltgain study configs/studies/clever-spread.yaml --out study
#   tiltgain sweep configs/clever.yaml --robust configs/studies/clever-spread.yaml --out robust
name: CLEVER, spread of the assumed values
vehicle: ../clever.yaml
method: sobol
samples: 10000
seed: 11
parameters:
  lateral.sigma_f: {uniform: [0.1 m, 0.25 m]}
  lateral.sigma_r: {uniform: [0.3 m, 0.6 m]}
  # +-25 % of the vehicle file's K_xv, 0.415472 1/rad (the value that keeps eq 57's
  # tau = 0.254 s with the valve's flow gain at rest, docs/tilt-loop.md)
  hydraulics.K_xv: {uniform: [0.3116 1/rad, 0.5193 1/rad]}
  controller.K_theta: {uniform: [0.9 rad, 1.05 rad]}
  lateral.m: {normal: [408 kg, 7 kg]}
  lateral.I_z: {uniform: [212 kg*m^2, 259 kg*m^2]}
