"""The anti-lock braking system: four-state logic, slip, equilibrium manifold, tuning and
the controller that runs in the simulation loop.

Every kernel of the controller's step (here and in :mod:`frabs.estimation.kernels`,
:mod:`frabs.estimation.nets`) is compiled with numba's ``_nrt=False``: it allocates
nothing, and without numba's runtime the array views it takes (``s[a:b]``) and passes on
cost no atomic reference counting, which was most of the numba step's time
(docs/notes/online-step.md). A kernel that allocated would fail to compile.
"""

import frabs._jit  # noqa: F401  (numba cache keyed by each module's sources; before any kernel)
