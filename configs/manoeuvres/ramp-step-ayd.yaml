# tiltgain manoeuvre: a ramp-step in the lateral acceleration demand.
#
# The step of step-ayd.yaml (paper figures 26-29, Berote, Darling & Plummer 2011, section 7)
# with a 0.3 s ramp: what a driver can actually do at the steering wheel. Values are SI and carry
# their units exactly as shown; the format is in docs/manoeuvres.md. Every value the paper does
# not state is marked "our choice" with the reason.

name: ramp-step in lateral acceleration demand
description: >-
  a_yd ramps from 0 to 4 m/s^2 between 0.5 s and 0.8 s and is then held for the rest of a 4 s
  run: the step of the paper's figures 26-29 with a finite demand rate.
input: a_yd
duration: 4 s                # figures 26-29 run from 0 to 4 s
signal:
  type: step
  amplitude: 4 m/s^2         # our choice, as in step-ayd.yaml (the paper gives no value)
  start: 0.5 s               # our choice, as in step-ayd.yaml (the paper gives no step time)
  rise: 0.3 s                # our choice: a quick but human steering input (about 13 m/s^3);
                             # compares the ideal step with a demand whose rate is bounded
