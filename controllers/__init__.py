"""Control laws and their designs from linear models (installed as ``invpend_mj.controllers``).

Every design takes a :class:`~invpend_mj.linear.analytic.LinearModel` (a document's analytic model
or the MuJoCo linearisation of any MJCF) and returns a :class:`~.law.StateFeedback`.
``DESIGNS`` maps the ``invpend design --controller`` names to them.
"""

from collections.abc import Callable

from .law import StateFeedback
from .lqr import lqr
from .pd_aircraft import pd_aircraft
from .pole_placement import pole_placement, pole_placement_integral
from .root_locus import root_locus_pd, root_locus_pid
from .three_state import three_state

DESIGNS: dict[str, Callable[..., StateFeedback]] = {
    "pd-aircraft": pd_aircraft,
    "three-state": three_state,
    "pole-placement": pole_placement,
    "pole-placement-integral": pole_placement_integral,
    "root-locus-pd": root_locus_pd,
    "root-locus-pid": root_locus_pid,
    "lqr": lqr,
}
"""Controller name -> design function (plant, **options) -> StateFeedback."""
CHAIN_DESIGNS = ("lqr", "pole-placement", "pole-placement-integral")
"""The designs that take any cart's linear model, a chain of links too (the others are one pendulum's)."""

__all__ = [
    "CHAIN_DESIGNS",
    "DESIGNS",
    "StateFeedback",
    "lqr",
    "pd_aircraft",
    "pole_placement",
    "pole_placement_integral",
    "root_locus_pd",
    "root_locus_pid",
    "three_state",
]
