"""The words the vehicle file and the command line accept for each choice.

One place for each vocabulary, below every other module (no imports), so that the command
line can list the choices in its help without loading the parameter model
(:mod:`tiltgain.params`, which validates them).
"""

from __future__ import annotations

__all__ = ["STEER_DEMAND_LAWS", "TYRE_LAG_READINGS", "ACTUATOR_MODELS", "CRITERIA",
           "ACTUATOR_LOADS", "REAR_STIFFNESS_SOURCES", "INFEASIBLE_POLICIES", "ENGINES"]

STEER_DEMAND_LAWS = ("compensated", "kinematic")
TYRE_LAG_READINGS = ("both-axles", "front-only", "rear-only")
ACTUATOR_MODELS = ("first-order", "second-order", "coupled", "full")
CRITERIA = ("no-rise", "monotone", "below-demand")
ACTUATOR_LOADS = ("cabin", "none")
REAR_STIFFNESS_SOURCES = ("table-1", "c1")
INFEASIBLE_POLICIES = ("hold", "least-rise", "fail")
ENGINES = ("auto", "python", "compiled")
