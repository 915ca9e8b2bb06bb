"""Exact conversions between the 1973 thesis's US customary units and SI.

The definitions are exact (international yard and pound, 1959; standard gravity, 1901).
Use them only at the edges (invpend_mj.conventions).
"""

LBM_KG = 0.45359237
"""One pound-mass in kg."""
INCH_M = 0.0254
"""One inch in m."""
FOOT_M = 0.3048
"""One foot in m."""
G0 = 9.80665
"""Standard gravity in m/s^2 (32.174 ft/s^2)."""
LBF_N = LBM_KG * G0
"""One pound-force in N (4.4482216152605)."""
SLUG_KG = LBF_N / FOOT_M
"""One slug (lbf s^2/ft) in kg."""
