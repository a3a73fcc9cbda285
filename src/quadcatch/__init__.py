"""quadcatch — a Unitree Go1 stands on its rear legs and catches a thrown object between its
front feet (after Schakkal, Bellegarda & Ijspeert, "Dynamic Object Catching with Quadruped Robot
Front Legs", EPFL).

The pipeline, in folders: :mod:`quadcatch.perception` → :mod:`quadcatch.estimation` →
:mod:`quadcatch.catching` → control, with :mod:`quadcatch.standup`, :mod:`quadcatch.sim` and
:mod:`quadcatch.hardware` beside them.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
