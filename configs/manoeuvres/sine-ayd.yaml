# tiltgain manoeuvre: a sine of the lateral acceleration demand (slalom).
#
# No figure of the paper shows this run (Berote, Darling & Plummer 2011 excite frequencies only
# with the chirps of section 5). It is our time-domain check of the frequency response the
# schedule is tuned on: section 6 finds the lateral acceleration and load transfer responses
# peaking "between 1Hz and 2Hz", "at this frequency that roll over problems were experienced with
# the prototype DTC vehicle". Values are SI and carry their units exactly as shown; the format
# is in docs/manoeuvres.md. Every value is our choice, with the reason.

name: sine in lateral acceleration demand
description: >-
  a_yd = 3 m/s^2 * sin(2*pi*1 Hz*(t - 0.5 s)) from 0.5 s: four full periods of a slalom at 1 Hz
  in a 4.5 s run. Not a figure of the paper; checks in the time domain the rise of |ay/ayd| near
  1 Hz that the gain schedule is designed to remove.
input: a_yd
duration: 4.5 s              # our choice: 0.5 s straight, then exactly four periods
signal:
  type: sine
  amplitude: 3 m/s^2         # our choice: a brisk slalom, well below the ~8 m/s^2 adhesion
                             # limit of figures 30-31 even with some overshoot
  frequency: 1 Hz            # our choice: the low end of the 1-2 Hz range where section 6
                             # finds the responses peaking (and DTC rolling over); inside the
                             # 0.01-2 Hz criterion band of configs/clever.yaml
  start: 0.5 s               # our choice, as in step-ayd.yaml
