"""Machine code of the kernels compiled ahead of time, beneath the numerical core.

:mod:`~tailload.native.ahead` finds and calls the kernels that ``tailload compile``
built into an extension module (no numba at run time);
:mod:`~tailload.native.build` builds that module with numba's ahead-of-time compiler.
Without the module every kernel runs as before: numba's just-in-time compilation.
"""
