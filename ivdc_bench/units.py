"""Unit conversions: the only place degrees, km/h and g meet the SI interior."""

import numpy as np

G = 9.80665  # standard gravity [m/s^2]
DEG = np.pi / 180.0  # one degree [rad]
KPH = 1.0 / 3.6  # one km/h [m/s]


def deg2rad(x):
    """Degrees to radians."""
    return np.asarray(x, dtype=float) * DEG


def rad2deg(x):
    """Radians to degrees."""
    return np.asarray(x, dtype=float) / DEG


def kph2mps(x):
    """km/h to m/s."""
    return np.asarray(x, dtype=float) * KPH


def mps2kph(x):
    """m/s to km/h."""
    return np.asarray(x, dtype=float) / KPH


def g2mps2(x):
    """Multiples of g to m/s^2."""
    return np.asarray(x, dtype=float) * G


def mps22g(x):
    """m/s^2 to multiples of g."""
    return np.asarray(x, dtype=float) / G
