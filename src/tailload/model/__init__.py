"""The numerical core: tail, trajectory, kinematics and loading.

Modules in the order the data flows: :mod:`~tailload.model.tail` (geometry and
mass), :mod:`~tailload.model.trajectory` (curvature in time),
:mod:`~tailload.model.kinematics` (every cross-section's motion, in closed form),
:mod:`~tailload.model.loading` (the tip-to-base Cosserat balance), with
:mod:`~tailload.model.special_functions` and :mod:`~tailload.model.checks` beneath
them. Nothing here reads files, plots or parses arguments: numpy and scipy only.
"""
