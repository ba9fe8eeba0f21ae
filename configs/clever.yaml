# tiltgain vehicle file: the CLEVER tilting three-wheeler (University of Bath).
#
# Values come from Table 1 of Berote, Darling & Plummer (2011), converted to SI.
# Every value that Table 1 does not give is written {value: ..., assumed: "why"}; the reasons
# and the sensitivity of the schedule to each are in docs/vehicle-file.md.
# Each value carries its unit; the unit must be exactly the one shown (nothing is converted).
# Any value can be replaced for one run: tiltgain sweep configs/clever.yaml --set lateral.sigma_f=0.3
#
# The ENGINEERING DEFAULT: what a vehicle team would ship (speed-compensated steer demand, a
# usable table over 10-120 km/h). The paper read as closely as possible is
# configs/clever-paper.yaml; what each is for and where they differ: docs/presets.md.

name: CLEVER (Berote, Darling & Plummer 2011, Table 1)

lateral:                                   # section 3.1, bicycle model with tyre lag (eqs 7-19)
  a: 1.56 m                                # a    CoG to front axle
  b: 0.84 m                                # b    CoG to rear axle
  C_alpha_f: 13600 N/rad                   # Cαf  front tyre slip stiffness (13.6 kN/rad)
  C_alpha_r: 15700 N/rad                   # Cαr  rear tyre slip stiffness, per tyre (15.7 kN/rad)
  C_theta_f: 1200 N/rad                    # Cθf  front tyre camber stiffness (1.2 kN/rad)
  I_z: 235.5 kg*m^2                        # Iz   yaw inertia
  K_delta_r: 0.181 rad/rad                 # Kδr  rear steer coefficient, δr = Kδr·θ
  L: 2.4 m                                 # L    wheelbase
  m: 408 kg                                # m    total mass
  sigma_f:                                 # σf   front tyre relaxation length
    value: 0.2 m
    assumed: >-
      not in the paper; motorcycle tyres relax in 0.1-0.25 m. 0.2 m chosen with
      hydraulics.K_xv so that the default sweep gives K_dtheta near the paper's 0.4 at 30 km/h
  sigma_r:                                 # σr   rear tyre relaxation length
    value: 0.4 m
    assumed: >-
      not in the paper; small car tyres relax in 0.3-0.6 m. 0.4 m chosen with
      hydraulics.K_xv so that the default sweep gives K_dtheta near the paper's 0.4 at 30 km/h
  tyre_lag: both-axles                     # eqs 16-17 lag both axles (fourth order); the paper's
                                           # "third order G1, G2" is front-only: docs/model.md

cabin:                                     # section 3.2, tilt-axis kinematics (eqs 20-33)
  a_c: 1.14 m                              # ac   cabin CoG behind front axle (figure 7)
  a_theta: 1.95 m                          # aθ   tilt bearing behind front axle (figure 7)
  h_c: 0.59 m                              # hc   height of cabin CoG
  h_r: 0.54 m                              # hr   height of rear module CoG
  h_theta: 0.271 m                         # hθ   height of tilt bearing
  l: 1.97 m                                # l    tilt bearing to front contact patch
  l_c: 0.904 m                             # lc   see figure 7
  m_c: 250 kg                              # mc   cabin mass
  m_r: 162 kg                              # mr   rear module mass
  T: 0.84 m                                # T    rear track
  xi: 0.0872665 rad                        # ξ    tilt axis inclination (5°)

suspension:                                # section 3.3, rear-module roll (eqs 34-36)
  C_s: 1890 N*s/m                          # Cs   rear suspension damping
  I_c: 100 kg*m^2                          # Ic   cabin roll inertia
  I_r: 13.3 kg*m^2                         # Ir   rear module roll inertia
  K_s: 21000 N/m                           # Ks   rear suspension spring stiffness (21 kN/m)
  K_r_phi:                                 # Krφ  roll-bar stiffness
    value: 0 N*m/rad
    assumed: >-
      not in the paper; Table 1 lists no roll bar for CLEVER. It only changes the load
      transfer, never ay or the schedule

hydraulics:                                # section 3.4, valve and actuator (eqs 37-57)
  A_p: 8.043e-4 m^2                        # Ap   actuator piston area
  b_theta: 7.27 rad/m                      # bθ   actuator tilt/displacement ratio (Table 1 prints rad^-1)
  B_p: 2000 N*s/m                          # Bp   actuator viscous damping
  C_e: 3.771e-7 m^3/(s*Pa^0.5)             # Ce   valve coefficient (eq 41)
  K_q:                                     # Kq   flow gain (eq 39)
    value: 1.06e-3 m^3/s
    assumed: >-
      derived, not Table 1's 5.505e-4 (the flow gain at ~139 bar of load pressure, "averages
      from a non-linear simulation"): the valve of eqs 38 and 41 linearised where the linear
      model is linearised, spool centred and both chambers at Ps/2, Kq = Ce·√(Ps/2) =
      1.06e-3. So the linear tilt loop and the non-linear valve are one loop
      (docs/tilt-loop.md). Only the product Kq*Kxv enters the linear model (eqs 56-57),
      so its results are those of Table 1's Kq with Kxv = 0.8
  K_c: -3.187e-12 m^3/(s*Pa)               # Kc   pressure gain (eq 40)
  M_t: 2 kg                                # Mt   actuator piston mass
  P_s: 1.6e7 Pa                            # Ps   supply pressure (160 bar)
  V_t: 2.011e-4 m^3                        # Vt   hydraulic system volume
  beta_e: 4.5e8 Pa                         # βe   effective bulk modulus (4500 bar)
  K_xv:                                    # Kxv  spool displacement gain
    value: 0.415472 1/rad
    assumed: >-
      not in the paper; with K_q above it sets the tilt time constant of eq 57 to
      tau = 0.254 s in both models (a lag like the first-order fit of figure 12). Chosen with
      the relaxation lengths so that the default sweep gives K_dtheta near the paper's 0.4 at
      30 km/h (docs/tilt-loop.md)
  actuator:                                # tilt servo of the design: first-order (eq 57), second-order, coupled, full
    value: coupled
    assumed: >-
      a choice, not the paper's (it designs on eq 57, configs/clever-paper.yaml): eqs 54-55
      with the cabin's moment of eq 33 on the piston, the servo this file's own non-linear
      check reduces to at rest (tiltgain linearise: equal to 1e-10). Eq 57 misses it by the
      cabin inertia on the oil column (4.97 Hz, zeta 0.39; theta/theta_d -91 deg at 2 Hz
      against -73 deg) and compare-models' tilt chirp by NRMS 0.42/0.33/0.24 against
      0.18/0.14/0.07 (docs/tilt-loop.md, docs/model.md)

controller:                                # sections 2 and 3.5 (eqs 5, 6, 58)
  K_theta:                                 # Kθ   tilt demand gain, θd = Kθ·ayd/g
    value: 1.0 rad
    assumed: >-
      not in the paper; 1.0 tilts the cabin to the balance angle ay/g of eq 4. With Table 1
      the steady actuator moment would vanish at 0.961 (docs/model.md)
  R_w:                                     # Rw   steering ratio (road wheel per steering wheel)
    value: 0.0844 rad/rad
    assumed: >-
      not in Table 1; section 5 gives 45 deg at the steering wheel as 3.8 deg at the road
      wheel, 3.8/45 = 0.0844
  steer_demand: compensated                # kinematic (eq 6) fails above ~57 km/h: docs/model.md

model:
  g:
    value: 9.81 m/s^2
    assumed: standard gravity to three figures; not in Table 1

front_tyre:                                # section 4.1, simplified Magic Formula (eqs 65-71), Table 3
  C_alpha: 9.74 1/rad                      # Cα = 9.74·Fz (13.6 kN/rad at the static front load, as Table 1)
  C_gamma: 0.86 1/rad                      # Cγ = 0.86·Fz (1.2 kN/rad, as Table 1's Cθf)
  d4: 1.2                                  # peak factor, D = d4·Fz/(1 + d7·γ²)
  d6: 0.1 1/rad                            # SV = d6·Fz·γ
  d7: 0.15 1/rad^2
  d8: 1.6                                  # shape factor C

rear_tyre:                                 # similarity method (eqs 72-81), Table 4 (Table 4's Fz = 1350 N
                                           # is replaced by the static load a·m·g/(2L) = 1301 N)
  F_z0: 3000 N                             # reference load
  C: 1.3                                   # shape factor
  E: -1                                    # curvature factor
  c1: 8                                    # eq 75
  c2: 1.33                                 # eq 75
  mu0: 1                                   # μ0, eq 76
  C_gamma:                                 # camber stiffness per unit load, camber = rear roll φ (eq 81)
    value: 0 1/rad
    assumed: >-
      not in the paper, which calls the rear camber thrust small and has none in the linear
      model; 0 keeps the two models the same vehicle. A car tyre's ~1 /rad makes the vehicle
      markedly less understeering (docs/nonlinear.md)
  stiffness: table-1                       # eq 75 with c1 = 8 gives 23.3 kN/rad, not Table 1's 15.7: docs/nonlinear.md

nonlinear:                                 # sections 4, 5 and 7
  rebound_ratio:
    value: 1.5
    assumed: >-
      not in the paper (it gives one Cs); rebound dampers are typically 1.5-3 times as stiff
      as in compression. Cs is taken as the mean, so the roll damping equals the linear model's
  actuator_load: cabin                     # cabin (physical) or none (the linear model's assumption)
  orifice_transition:
    value: 1.0e5 Pa
    assumed: >-
      numerical: below a 1 bar drop the orifice flow turns laminar, which keeps dQ/dP finite;
      1 bar is under 1% of the supply pressure
  sample_rate:
    value: 200 Hz
    assumed: output sampling; about 40 samples per period of the fastest mode (5.0 Hz, cabin on oil)
  max_step:
    value: 0.02 s
    assumed: >-
      integrator step limit, a tenth of that period (samples come from the method's
      continuous extension and cost no steps); halving it changes the metrics of step-ayd and
      figure-of-eight by less than 1e-6 relative, except step-ayd's ay overshoot (1.4e-5 of it)
  rtol:
    value: 3.0e-7
    assumed: >-
      integrator tolerance, chosen for the sine's kinks (docs/nonlinear.md); halving it
      changes the metrics of step-ayd and figure-of-eight by less than 2e-6 relative, except
      step-ayd's ay overshoot (7e-6 of it)

sweep:                                     # section 7, figure 32
  speeds: 10:120:10 km/h                   # the paper's 10 km/h steps up to 120 km/h
  band: [0.01 Hz, 2 Hz]                    # the paper's analysis starts at 0.01 Hz; 2 Hz tops its principal range
  points_per_decade:
    value: 100
    assumed: >-
      grid density; at 200 or 1000 the schedule changes by less than 1e-6
      (python docs/scripts/sensitivity.py)
  criterion: no-rise                       # |ay/ayd| never above its steady-state value (section 7)
  tol:
    value: 0 dB
    assumed: the paper asks for no increase at all
  k_max:
    value: 1.0 rad/rad
    assumed: >-
      more than 1 rad of steer change per rad of tilt error is out of any practical range; the
      paper's schedule stays below 0.45
  infeasible:                              # rows where no gain meets the criterion (docs/vehicle-file.md)
    value: hold
    assumed: >-
      not in the paper; below V* (about 28 km/h) no gain meets no-rise, and the paper's
      schedule levels off towards low speed (figure 32), so such rows are held at K*, the gain
      at the feasibility boundary V* (the lowest speed where some gain meets the criterion):
      a gain set by the vehicle and the criterion, not by the table's speeds, and continuous
      with the schedule from V* up (docs/model.md)
  warn_steady_state:
    value: 0.5
    assumed: a steady-state ay/ayd below 0.5 (-6 dB) is reported as far below the demand
  steady_state_tol:
    value: 0.15
    assumed: >-
      not in the paper (it designs at its speeds only): the controller interpolates Kδd
      linearly in speed, the compensated law's Kδd is not linear in speed, so between
      breakpoints ay/ayd leaves 1; 0.15 passes the 10 km/h grid of every bundled vehicle file
      (worst 1.116 at 25 km/h, variants/slower-valve) and fails a 30 km/h grid (1.33 at
      46 km/h, where ramp-step-ayd at 4 m/s^2 rolls the vehicle over); docs/outputs.md
  plot_band: [0.01 Hz, 10 Hz]              # the frequency axis of the paper's figures 20-23
