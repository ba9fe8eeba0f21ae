# tiltgain manoeuvre: a (ramped) step of the steering-wheel angle.
#
# No figure of the paper shows this run; it is the step of figures 26-29 (Berote, Darling &
# Plummer 2011, section 7) given the way the driver gives it, as a steering-wheel angle. The
# controller turns it into a_yd = delta_w*R_w*V^2/L (eq 5): with the bundled R_w = 0.0844 rad/rad
# at 30 km/h, 1.5 rad is about 3.7 m/s^2, close to step-ayd.yaml. Values are SI and carry their
# units exactly as shown; the format is in docs/manoeuvres.md. Every value the paper does not
# state is marked "our choice" with the reason.

name: step of steering-wheel angle
description: >-
  The steering wheel is turned from 0 to 1.5 rad (86 degrees) between 0.5 s and 0.6 s and held
  for the rest of a 4 s run. At 30 km/h with R_w = 0.0844 rad/rad this asks for about 3.7 m/s^2
  (eq 5), comparable with the a_yd step of the paper's figures 26-29.
input: steering_wheel
duration: 4 s                # as figures 26-29
signal:
  type: step
  amplitude: 1.5 rad         # our choice: gives a_yd of about 3.7 m/s^2 at 30 km/h (eq 5),
                             # comparable with step-ayd.yaml
  start: 0.5 s               # our choice, as in step-ayd.yaml
  rise: 0.1 s                # our choice: a fast driver turns the wheel 1.5 rad in about
                             # 0.1 s; avoids an infinite steering rate
