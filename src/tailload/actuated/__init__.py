"""The actuated tail: core material, rods and cables, servos, and the forward model.

:mod:`~tailload.actuated.material` (elastic core), :mod:`~tailload.actuated.actuation`
(actuator layout and the required actuation of a prescribed motion),
:mod:`~tailload.actuated.rod` (the forward Cosserat rod: statics and dynamics by
shooting; its grid in :mod:`~tailload.actuated.rod_grid`, its compiled shot in
:mod:`~tailload.actuated.rod_kernels`, its compiled Newton's method and time steps in
:mod:`~tailload.actuated.rod_stepping`). Numerical only: numpy, scipy and numba.
"""
