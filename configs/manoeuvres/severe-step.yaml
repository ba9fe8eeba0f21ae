# tiltgain manoeuvre: a severe ramp-step in the lateral acceleration demand.
#
# Berote, Darling & Plummer (2011), section 7, figures 30-31: "a severe manoeuvre requiring
# 2.3 kJ of energy that brings the vehicle to the brink of roll-over"; "at lateral accelerations
# of around 8 m/s^2 the vehicle reaches the adhesion limit of the tyres" and the inner wheel load
# almost reaches zero (K_dtheta = 0.4, 30 km/h, given with the run). Values are SI and carry
# their units exactly as shown; the format is in docs/manoeuvres.md. Every value the paper does
# not state is marked "our choice" with the reason.

name: severe step in lateral acceleration demand
description: >-
  a_yd ramps from 0 to 8 m/s^2 between 0.5 s and 0.7 s and is held for the rest of a 4 s run:
  the severe manoeuvre of the paper's figures 30 (steer and lateral acceleration) and 31 (tilt
  angle and inner wheel load), which reaches the adhesion limit of the tyres.
input: a_yd
duration: 4 s                # figures 30-31 run from 0 to 4 s
signal:
  type: step
  amplitude: 8 m/s^2         # the "around 8 m/s^2" of section 7 (the paper states the a_y
                             # reached, not the demand; taking it as the demand is our choice)
  start: 0.5 s               # our choice, as in step-ayd.yaml
  rise: 0.2 s                # our choice: the paper gives no rate; a short ramp keeps the
                             # demand rate finite while staying close to a step
