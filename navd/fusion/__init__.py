"""The pure, deterministic navigation core (Liu et al. 2024, sections 2-3, plus extensions).

No I/O, no asyncio, no clock reads: time comes from measurement ``t``/``t_rx``
and from the ``t`` passed to ``Navigator.step``.
"""

from navd.fusion.config import FusionConfig
from navd.fusion.estimator import MODES, Navigator
from navd.fusion.solution import NavFlags, NavSolution, SensorStatus

__all__ = ["MODES", "FusionConfig", "NavFlags", "NavSolution", "Navigator", "SensorStatus"]
