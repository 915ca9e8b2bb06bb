"""Physical parameters of a cart-pendulum (the documents' sets: invpend_mj.documents).

Units and signs: invpend_mj.conventions.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from invpend_mj.errors import InputError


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
