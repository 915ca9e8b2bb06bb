"""Conventions used everywhere in invpend-mj; every other module cites this one.

Units
    SI inside the package: m, kg, s, N, rad (N m for torques). Other units (degrees, the
    1973 thesis's lbm, in, ft, lbf) appear only at the edges: the command line, reports and
    files, where every name carries its unit (``theta_rad``, ``--theta0-deg``, ``max_force_N``).

Signs
    * ``x``: cart (or carriage) position along the slide joint's axis, which defines +x.
    * ``theta``: pendulum angle, 0 upright, positive when the pendulum's centre of mass moves
      toward +x.
    * ``u``: force on the cart, positive along +x. For the aircraft, the lateral nozzle force
      ``Z = T sin(phi)`` is this force.
    * ``phi``: nozzle angle, positive when the nozzle pushes toward +x.

State order
    The canonical cart-pendulum state is ``STATES = ("x", "theta", "x_dot", "theta_dot")``,
    MuJoCo's own (qpos, qvel) order for a slide joint followed by a hinge. Documents order
    their states differently (002 uses theta, theta_dot, x, x_dot; 001 uses theta,
    theta_dot, x_dot); :func:`reorder` converts only when a document's numbers are reported.
    A chain of N links on a cart (invpend_mj.model.chain) has ``x, theta1 .. thetaN, x_dot,
    theta1_dot .. thetaN_dot``, where theta_k is hinge k's angle relative to the link below it
    (MuJoCo's qpos; theta1 is absolute), each positive toward +x. Arrays that leave the package
    always travel with their state names.
"""

from __future__ import annotations

import numpy as np

STATES: tuple[str, ...] = ("x", "theta", "x_dot", "theta_dot")
"""Canonical cart-pendulum state names, in order."""

INPUT = "u"
"""Name of the canonical input: force on the cart along +x, N."""


def reorder(matrix: np.ndarray, source: tuple[str, ...], target: tuple[str, ...]) -> np.ndarray:
    """Return the rows (and, for a square state matrix, the columns) of ``matrix`` in ``target`` order.

    Parameters
    ----------
    matrix
        (n,) vector, (n x k) input matrix, or (n x n) state matrix whose rows follow ``source``;
        a square (n x n) array is taken as a state matrix and both its axes are reordered.
    source, target
        State names; ``target`` must be a subset of ``source``.
    """
    missing = [name for name in target if name not in source]
    if missing:
        raise KeyError(f"states {missing} are not among {list(source)}")
    idx = [source.index(name) for name in target]
    matrix = np.asarray(matrix)
    out = matrix[idx]
    if matrix.ndim == 2 and matrix.shape == (len(source), len(source)):
        out = out[:, idx]
    return out
