"""The configured controller as portable C for a robot's control loop (``pfollow export-c``).

:func:`write_export` writes the library; :func:`replay` and :func:`closed_loop` build it with
the system compiler and check it against a recording and against the simulated arm.

The names (declared in ``__init__.pyi``) load on first use: the command line imports
:mod:`.command` for its parser, which must not pay for CasADi and scipy at start-up.
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
