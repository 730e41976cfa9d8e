"""Run metrics of the thesis's tables (4.2, 5.2, 5.3): RMSEs by eq. 4.37, mean speed, peak a_y.

Functions take plain arrays (SI) and return dicts of named scalars in the tables' units
(deg, deg/s, km/h, g): this module is where the tables' units are made.
"""

import numpy as np

from .units import DEG, KPH, G


def rmse(simulated, desired):
    """Root mean square error ``sqrt(sum((y_sim - y_des)^2) / n)`` (eq. 4.37); nan-safe."""
    e = np.asarray(simulated, float) - np.asarray(desired, float)
    e = e[np.isfinite(e)]
    return float(np.sqrt(np.mean(e * e))) if e.size else float("nan")


def run_metrics(signals: dict) -> dict:
    """The Table 4.2 / 5.3 columns of one run from its recorded signals (SI names).

    Returns ``rmse_yaw_rate_deg_s`` (yaw rate vs desired), ``rmse_side_slip_deg`` (true side
    slip vs desired), ``rmse_side_slip_estimator_deg`` (estimate vs true),
    ``rmse_side_slip_rate_estimator_deg_s`` (estimated vs true rate), ``mean_speed_kph``,
    ``max_abs_ay_g``, and ``max_abs_side_slip_deg``.
    """
    s = signals
    return {
        "rmse_yaw_rate_deg_s": rmse(s["yaw_rate_rad_s"], s["yaw_rate_des_rad_s"]) / DEG,
        "rmse_side_slip_deg": rmse(s["side_slip_rad"], s["side_slip_des_rad"]) / DEG,
        "rmse_side_slip_estimator_deg": rmse(s["side_slip_est_rad"], s["side_slip_rad"]) / DEG,
        "rmse_side_slip_rate_estimator_deg_s": rmse(s["side_slip_rate_est_rad_s"], s["side_slip_rate_rad_s"]) / DEG,
        "mean_speed_kph": float(np.nanmean(s["vx_mps"])) / KPH,
        "max_abs_ay_g": float(np.nanmax(np.abs(s["ay_mps2"]))) / G,
        "max_abs_side_slip_deg": float(np.nanmax(np.abs(s["side_slip_rad"]))) / DEG,
    }
