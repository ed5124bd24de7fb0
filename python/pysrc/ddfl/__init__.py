"""ddfl: data-driven feedback linearization, from Python.

``Controller`` is ddfl-core, the controller the firmware links, compiled
into this extension: the same operations on the same bits (f32 or f64).
``simulate`` and ``study`` are the simulator's (``ddfl scenario`` and
``ddfl study``). See ``help(ddfl.Controller)`` and the package README.
"""

from ._ddfl import Controller, __version__, shapes, simulate, study

__all__ = ["Controller", "simulate", "study", "shapes", "__version__"]
