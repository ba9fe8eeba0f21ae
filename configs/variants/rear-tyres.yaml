# Variant of CLEVER: other rear tyres, 27% stiffer in cornering.
#
# What changes: the rear tyres' slip stiffness, from Table 1's 15.7 kN/rad per tyre to
# 20 kN/rad (a wider or lower-profile small-car tyre).
# Why try it: the rear slip stiffness sets the understeer of the bicycle model (Kus =
# m(b/Caf - a/(2 Car))/L, docs/model.md) and the lag of the lateral response; a tyre change at
# service is the most likely parameter change of a vehicle in use. Everything not written here
# comes from ../clever.yaml (the non-linear model's rear tyre follows Table 1's value, as
# rear_tyre.stiffness is table-1, so both models see the new tyre).
# Assumed (not in Table 1): the new stiffness.

extends: ../clever.yaml
name: CLEVER, stiffer rear tyres (20 kN/rad)

lateral:
  C_alpha_r:
    value: 20000 N/rad
    assumed: >-
      a stiffer rear tyre than Table 1's 15.7 kN/rad; small car tyres at about 1.3 kN of load
      give 15-25 kN/rad
