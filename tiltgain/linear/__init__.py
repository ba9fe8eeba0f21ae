"""The paper's linearised model (section 3): blocks G1…G11 and the vehicle system P11…P22.

One module per block: :mod:`.lateral_dynamics` (eqs 7-19), :mod:`.cabin_moment` (eqs 20-33),
:mod:`.suspension` (eqs 34-36), :mod:`.tilt_actuator` (eqs 37-57), :mod:`.controller`
(eqs 5-6, 58), and :mod:`.vehicle_system` (eqs 59-63); the closed loop of eq 64 on a frequency
grid is :mod:`.response` (the blocks evaluated once) and :mod:`.closed_loop` (the responses of
N vehicles or one), with :mod:`.lti` the small linear-system types they share and
:mod:`.time_response` the model's response to sampled inputs. Plain floats and numpy in SI; no
I/O.
"""
