"""The non-linear time-domain model (sections 4, 5, 7) and the checks made with it.

:mod:`.tyres` and :mod:`.hydraulics` are the saturating sub-models; :mod:`.vehicle` the
equations of motion and their integration; :mod:`.manoeuvre` the demand signals;
:mod:`.runs` a manoeuvre at several controller settings; :mod:`.compiled` (with
:mod:`.kernels`) the same equations compiled with numba, when installed, and :mod:`.engine`
the choice of integrator; :mod:`.trajectory` what a run gives;
:mod:`.metrics` what is measured on it; :mod:`.compare` the linear-against-non-linear chirps of
section 5. No I/O.
"""
