"""m2acd: trajectory planning for 7-axis cobots (Newton-MP IK, M2ACD agents, NURBS smoothing).

The numerical core is Rust (``m2acd._native``); this package adds the gymnasium environments,
the PyTorch agents and the training tools.
"""

from m2acd._native import __version__

__all__ = ["__version__"]
