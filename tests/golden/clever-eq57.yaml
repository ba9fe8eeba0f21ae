# The bundled vehicle file on the paper's tilt servo (eq 57), for the tests of what the coupled
# servo does not offer (sweep --robust; tests/test_robust.py).
extends: ../../configs/clever.yaml

name: CLEVER on eq 57 (tests)

hydraulics:
  actuator: first-order                    # eq 57, the paper's design model
