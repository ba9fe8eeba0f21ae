# Variant of CLEVER: a softer rear suspension.
#
# What changes: the rear spring stiffness from Table 1's 21 kN/m to 15 kN/m (-29%), with the
# damping scaled by the square root of the stiffness ratio, 1890 x sqrt(15/21) = 1597 N*s/m,
# so that the damping ratio of the rear-module roll mode stays the same.
# Why try it: a softer rear for ride comfort lets the rear module roll more (phi of eq 34),
# which changes the load transfer dFz = -(Ks phi + Cs phi') T/2 (eq 35) the schedule is judged
# by. Everything not written here comes from ../clever.yaml.
# Assumed (not in Table 1): both values.

extends: ../clever.yaml
name: CLEVER, softer rear suspension (15 kN/m)

suspension:
  K_s:
    value: 15000 N/m
    assumed: "a softer rear spring than Table 1's 21 kN/m, for ride comfort"
  C_s:
    value: 1597 N*s/m
    assumed: "Table 1's 1890 N*s/m times sqrt(15/21): the same roll damping ratio"
