"""pfollow: adaptive and robust following of 3-D paths by manipulators, on Pinocchio.

The method of "Adaptive and robust following of 3D paths by a holonomic manipulator":
the tool's position relative to a path by the orthogonal projection xi = (s, q2, q3), a
kinematic controller (eq. 27) and dynamic controllers: non-adaptive (eq. 32), adaptive
(eqs. 36-37) and robust (eq. 49).

Layers, each a subpackage: ``model`` (the arm on Pinocchio, the plant, disturbances,
parametrisations), ``path`` (curves and their frames, timing laws, path coordinates),
``control`` (the kinematic and dynamic stages), ``engines`` (how the stages' expressions
run: on Pinocchio's numbers or as one compiled loop), ``simulation`` (the simulator, its
recorded series, events and stability bound), ``io`` (configuration, recordings, figures,
the viewer, the command line) and ``study`` (sweeps and tuning of many runs on Dask).

The public names are declared once, in ``__init__.pyi`` (each with the module that defines
it); they load on first use (``lazy_loader.attach_stub``), so that ``import pfollow`` and the
command line's start-up load Pinocchio and CasADi only when they are needed.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)

__version__ = "0.1.0"
