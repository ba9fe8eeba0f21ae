# Variant of CLEVER: a slower (smaller) tilt valve.
#
# What changes: a valve with 60% of the orifice area of the base's, so its flow gain Kq, its
# orifice coefficient Ce and its pressure gain Kc are all 0.6 times ../clever.yaml's:
# Kq 1.06e-3 -> 6.36e-4 m^3/s, Ce 3.771e-7 -> 2.263e-7, Kc -3.187e-12 -> -1.912e-12.
# The tilt time constant of eq 57 goes from 0.254 s to 0.421 s (tilt_time_constant).
# (tests/test_variant_headers.py computes every number of this header with the tool.)
# Why try it: a cheaper or smaller valve lags the tilt demand more, and the steer-tilt
# controller's steering gain acts on that lag (the tilt error); the schedule must be redone
# for such a valve. (`tiltgain compare configs/clever.yaml configs/variants/slower-valve.yaml`
# shows that Kdtheta falls, 0.430 -> 0.271 at 30 km/h: the larger tilt error needs a smaller
# gain for the same steer correction, and 20 km/h becomes feasible.)
# Everything not written here comes from ../clever.yaml.
# Assumed (not in Table 1): the three values (a hypothetical valve).

extends: ../clever.yaml
name: CLEVER, slower tilt valve (60% orifice area)

hydraulics:
  K_q:
    value: 6.36e-4 m^3/s
    assumed: "0.6 x the base's 1.06e-3 m^3/s (the valve's flow gain at rest, ../clever.yaml): a valve with 60% of the orifice area"
  C_e:
    value: 2.263e-7 m^3/(s*Pa^0.5)
    assumed: "0.6 x Table 1's 3.771e-7: the same smaller orifice"
  K_c:
    value: -1.912e-12 m^3/(s*Pa)
    assumed: "0.6 x Table 1's -3.187e-12 m^3/(s*Pa): the same smaller orifice"
