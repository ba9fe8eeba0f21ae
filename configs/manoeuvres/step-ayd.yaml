# tiltgain manoeuvre: an ideal step in the lateral acceleration demand.
#
# Berote, Darling & Plummer (2011), section 7, figures 26-29: "a step input in the lateral
# acceleration demand", run at 30 km/h with K_dtheta = 0.2, 0.3 and 0.4 (the speed and the gain
# are given with the run, not here). The paper says it needs about 1.3 kJ from the actuator.
# Values are SI and carry their units, exactly as shown (nothing is converted); the format is in
# docs/manoeuvres.md. Every value the paper does not state is marked "our choice" with the reason.

name: step in lateral acceleration demand
description: >-
  Ideal step of a_yd from 0 to 4 m/s^2 at 0.5 s, held for the rest of a 4 s run: the
  manoeuvre of the paper's figures 26-29 (steer, lateral acceleration, left wheel load and tilt
  angle responses to a step in the lateral acceleration demand).
input: a_yd
duration: 4 s                # figures 26-29 run from 0 to 4 s
signal:
  type: step
  amplitude: 4 m/s^2         # our choice: the paper gives no value; figure 27's a_y axis spans
                             # -1 to 5 m/s^2, and 4 m/s^2 lies below the ~8 m/s^2 adhesion
                             # limit of figures 30-31
  start: 0.5 s               # our choice: the paper gives no step time; 0.5 s of straight
                             # running first shows that the run starts in equilibrium
  rise: 0 s                  # an ideal step, as the paper's word "step" reads (the paper does
                             # not say whether its step was filtered; see ramp-step-ayd.yaml)
