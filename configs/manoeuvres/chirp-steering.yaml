# tiltgain manoeuvre: a chirp of the steering-wheel angle.
#
# Berote, Darling & Plummer (2011), section 5, figures 14-15: "a chirp steer input at the steering
# wheel of +-45 degrees with driving speed of 30 km/h" (3.8 degrees at the road wheel), shown over
# 0-10 s, used to compare the linear and non-linear models; "the results are displayed for
# 0.1 - 2 Hz". Values are SI and carry their units exactly as shown; the format is in
# docs/manoeuvres.md. Every value the paper does not state is marked "our choice" with the reason.

name: chirp of steering-wheel angle
description: >-
  Linear chirp of the steering-wheel angle, +-45 degrees (0.785398 rad), sweeping from 0.1 Hz to
  2 Hz over the whole 10 s run: the input of the paper's figures 14 and 15 (lateral acceleration
  and load transfer responses, linear and non-linear models, at 30 km/h).
input: steering_wheel
duration: 10 s               # figures 14-15 run from 0 to 10 s
signal:
  type: chirp
  amplitude: 0.785398 rad    # 45 degrees, as stated in section 5
  f0: 0.1 Hz                 # section 5 displays 0.1-2 Hz; the paper does not state the sweep's
  f1: 2 Hz                   # own limits, so we take the displayed range
  start: 0 s                 # our choice: figure 14's response starts at 0 s
  length: 10 s               # our choice: the whole 0-10 s of figure 14; the paper does not say
                             # whether its sweep is linear or logarithmic, we use linear
