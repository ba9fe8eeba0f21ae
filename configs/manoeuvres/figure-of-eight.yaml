# tiltgain manoeuvre: a figure of eight, entering and leaving a steady corner each way.
#
# Berote, Darling & Plummer (2011), section 7, figures 24-25: "a figure of eight manoeuvre",
# "entering and exiting a steady state corner", at 30 km/h with K_dtheta = 0, 0.2 and 0.4 (speed
# and gain are given with the run). The paper says it needs about 1.2 kJ from the actuator and
# almost rolls the direct-tilt vehicle over. Values are SI and carry their units exactly as
# shown; the format is in docs/manoeuvres.md. Every value the paper does not state is marked
# "our choice" with the reason.

name: figure of eight
description: >-
  Piecewise-linear a_yd: straight until 0.5 s, into a -3.5 m/s^2 corner by 1.0 s, held until
  3.5 s, through to a +3.5 m/s^2 corner by 4.5 s, held until 7.0 s, back to straight by 7.5 s;
  8 s in all. The manoeuvre of the paper's figures 24 (lateral acceleration) and 25 (left wheel
  load).
input: a_yd
duration: 8 s                # figures 24-25 run from 0 to 8 s
signal:
  type: piecewise
  # our choice, all levels and times: the paper gives no values. Figure 24's a_y axis spans
  # -4 to 3 m/s^2 over 0-8 s; +-3.5 m/s^2 is a brisk corner below the ~8 m/s^2 adhesion limit
  # of figures 30-31. The 0.5 s ramps (7 m/s^3) make a quick corner entry, the kind of
  # transient in which section 7 finds direct tilt control overshooting; about 2.5 s in each
  # corner lets a_y settle before the next change.
  points:
    - [0 s, 0 m/s^2]
    - [0.5 s, 0 m/s^2]
    - [1.0 s, -3.5 m/s^2]
    - [3.5 s, -3.5 m/s^2]
    - [4.5 s, 3.5 m/s^2]
    - [7.0 s, 3.5 m/s^2]
    - [7.5 s, 0 m/s^2]
