"""Physical parameters of a cart-pendulum, and the three documents' parameter sets.

Units and signs: invpend_mj.conventions.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from . import units
from .errors import InputError


@dataclass(frozen=True)
class PlantParams:
    """Parameters of a cart with a rigid pendulum on a hinge (the plant of eqs (1)-(2), doc 000).

    Attributes
    ----------
    M : float
        Mass moving with the cart but not with the pendulum, kg (0 for doc 000's aircraft).
    m : float
        Pendulum mass, kg.
    l : float
        Pivot to pendulum centre of mass, m.
    I : float
        Pendulum moment of inertia about its centre of mass, about the hinge axis, kg m^2.
    b : float
        Viscous friction on the cart, N s/m (force -b x_dot).
    g : float
        Gravitational acceleration, m/s^2.
    c : float
        Viscous friction on the hinge, N m s/rad (torque -c theta_dot); 0 in every document.
    """

    M: float
    m: float
    l: float
    I: float
    b: float = 0.0
    g: float = 9.81
    c: float = 0.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not math.isfinite(value):
                raise InputError(f"plant parameter {name} = {value}: expected a finite number")
        for name in ("M", "I", "b", "c"):
            if getattr(self, name) < 0:
                raise InputError(f"plant parameter {name} = {getattr(self, name)}: expected >= 0")
        for name in ("m", "l", "g"):
            if getattr(self, name) <= 0:
                raise InputError(f"plant parameter {name} = {getattr(self, name)}: expected > 0")
        if self.M == 0 and self.I == 0:
            raise InputError(
                "plant parameters M = 0 and I = 0: the pendulum has no inertia to "
                "balance; give the cart a mass or the pendulum an inertia"
            )

    def as_dict(self) -> dict[str, float]:
        """Return the parameters with SI-suffixed keys (``M_kg``, ``I_kgm2``, ...)."""
        return {
            "M_kg": self.M,
            "m_kg": self.m,
            "l_m": self.l,
            "I_kgm2": self.I,
            "b_Nspm": self.b,
            "g_mps2": self.g,
            "c_Nmsprad": self.c,
        }


DOC000 = PlantParams(M=0.0, m=15180.0, l=5.4, I=4.2138e5, b=0.0, g=9.81)
"""Doc 000, section 1: aircraft m, I, l; the cart's mass is negligible (M = 0) and b = 0
before eq (13); g = 9.81 m/s^2, the value for which m g equals its thrust of 148916 N."""

DOC000_THRUST_N = 148916.0
"""Doc 000, section 4: engine thrust, N."""
DOC000_NOZZLE_LIMIT_RAD = math.radians(20.0)
"""Doc 000, section 1: nozzle deflection limit, +-20 deg."""
DOC000_NOZZLE_RATE_RADPS = math.radians(60.0)
"""Doc 000, section 1: nozzle rate limit, 60 deg/s."""
DOC000_NOZZLE_TF = ([400.0], [1.0, 40.0, 400.0])
"""Doc 000, section 1: nozzle dynamics 400/(s^2 + 40 s + 400), numerator and denominator."""

DOC001 = PlantParams(
    M=2 * units.LBM_KG,
    m=0.25 * units.LBM_KG,
    l=8 * units.INCH_M,
    I=0.0,
    b=0.013 * units.LBF_N / units.FOOT_M,
    g=units.G0,
)
"""Doc 001, chapter VII: m1 = 2 lbm, m2 = 0.25 lbm (point bob), l = 8 in, K = 0.013 lbf s/ft,
in SI; g is standard gravity g0 = 9.80665 m/s^2 (32.17405 ft/s^2; the thesis's 32.174 changes
H1 by 4e-7 relative)."""

DOC002 = PlantParams(M=2.0, m=0.1, l=0.5, I=0.0, b=0.0, g=9.81)
"""Doc 002, Task 1 (a): M = 2 kg, m = 0.1 kg (point mass), l = 0.5 m, g = 9.81, no friction."""
