# Variant of CLEVER: the rear-steer ratio set for a neutral steady state.
#
# What changes: the rear steer coefficient Kdr (delta_r = Kdr theta, eq 11), from Table 1's
# 0.181 to 0.06808, the value at which the vehicle, tilting as the controller tilts it, is
# neutral-steering in a steady turn.
# How the value is computed: the steady state of eqs 11-12 is (docs/model.md)
#     ay (L/V^2 + Kus) = delta_f - (Kdr - Ctf/Caf) theta,   Kus = m (b/Caf - a/(2 Car))/L
# and in a steady turn the cabin sits at its demand theta = Ktheta ay/g (eq 5). So the
# understeer gradient with rear steer is Kus + (Kdr - Ctf/Caf) Ktheta/g, and it is zero for
#     Kdr = Ctf/Caf - Kus g/Ktheta = 1200/13600 - 2.0541e-3 x 9.81/1.0 = 0.06808.
# With it the paper's kinematic steer demand of eq 6 (delta_d = L ayd/V^2) gives ay = ayd at
# every speed (tests/test_variants.py checks both).
# Why try it: with Table 1's 0.181 the tilting cabin adds understeer, so the kinematic law
# falls short and reverses above ~57 km/h (docs/model.md); a neutral geometry is the other way
# out besides the compensated steer demand. Everything not written here comes from
# ../clever.yaml.
# Assumed (not in Table 1): the new ratio (a geometry change of the tilt axis, not measured).

extends: ../clever.yaml
name: CLEVER, rear-steer ratio for neutral steady state

lateral:
  K_delta_r:
    value: 0.06808 rad/rad
    assumed: >-
      Ctf/Caf - Kus g/Ktheta with Table 1's values: makes the steady-state understeer gradient
      with rear steer zero (derivation in this file's header)
