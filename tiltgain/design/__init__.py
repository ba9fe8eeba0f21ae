"""Gain design (sections 6-7): the exact minimum steering gain at each speed.

:mod:`.optimiser` turns a criterion into bounds on the gain and solves them exactly;
:mod:`.sweep` runs it over the speeds into a :class:`~.sweep.Schedule`; :mod:`.bode` gives the
frequency responses of figures 20-23; :mod:`.brute_force` is the slow, obvious scan the fast
code is checked against. No I/O.
"""
