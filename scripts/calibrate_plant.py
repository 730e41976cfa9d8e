"""Calibrate the default plant on the thesis's open-loop characterization, and print the result.

The calibration targets are the thesis's characterization of its car with the controller off
(the only numbers tuned on; everything else is validation):

* A, the SIS steering amplitude at 0.3 g by the thesis's method (first crossing), 30.18 deg
  (section 5.1);
* the uncontrolled 1.5A sine-with-dwell row of Table 5.1: peak yaw rate -14.13 deg/s and
  lateral displacement 1.092 m at BOS + 1.07 s.

The per-axle cornering stiffness is a plant design value, not tuned: each axle's tires give the
controller's 40 kN/rad (Table 3.1, C_f = C_r) at the axle's static load. The one parameter
tuned is the front compliance steer [deg/kN], solved (bisection) so that A matches; the 1.5A row
is then computed and printed as the second target's check, with its relative errors.

    python scripts/calibrate_plant.py [--config configs/fmvss126.yaml]

prints the calibrated value; write it into ``configs/vehicles/thesis_table31.yaml``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from ivdc_bench.config import load_config  # noqa: E402
from ivdc_bench.procedures.context import context_from_config  # noqa: E402
from ivdc_bench.thesis.calibration import CALIBRATION_TARGETS, characterize  # noqa: E402

TARGET_A_DEG, TARGET_PEAK_1_5A_DEG_S, TARGET_Y_1_5A_M = (t[2] for t in CALIBRATION_TARGETS)


def _characterize(config, compliance_deg_per_kn):
    """The controller-off characterization at a compliance steer: (A, 1.5A peak, Y)."""
    cfg = load_config(config, [f"vehicle.front_compliance_steer_deg_per_kn={compliance_deg_per_kn!r}"]).config
    char = characterize(context_from_config(cfg), cfg, circle=False)
    return char["a_deg"], char["peak_1_5a_deg_s"], char["y_1_5a_m"]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", default=str(REPO / "configs" / "fmvss126.yaml"))
    parser.add_argument("--low", type=float, default=0.0, help="bracket of the compliance steer [deg/kN]")
    parser.add_argument("--high", type=float, default=1.0)
    args = parser.parse_args(argv)
    lo, hi = args.low, args.high
    a_lo, a_hi = _characterize(args.config, lo)[0], _characterize(args.config, hi)[0]
    print(f"A at {lo:.4f} deg/kN: {a_lo:.3f} deg; at {hi:.4f} deg/kN: {a_hi:.3f} deg (target {TARGET_A_DEG})")
    if not (a_lo - TARGET_A_DEG) * (a_hi - TARGET_A_DEG) < 0:
        sys.exit("the bracket does not contain the target A: widen --low/--high")
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        a_mid = _characterize(args.config, mid)[0]
        if (a_mid - TARGET_A_DEG) * (a_lo - TARGET_A_DEG) > 0:
            lo, a_lo = mid, a_mid
        else:
            hi = mid
    c = round(0.5 * (lo + hi), 4)
    a, peak, y = _characterize(args.config, c)
    print(f"calibrated front_compliance_steer_deg_per_kn: {c}")
    print(f"  A (controller off, thesis method): {a:.2f} deg   (target {TARGET_A_DEG}, "
          f"{a - TARGET_A_DEG:+.2f} deg)")
    print(f"  1.5A uncontrolled peak yaw rate:   {peak:.2f} deg/s (target {TARGET_PEAK_1_5A_DEG_S}, "
          f"{100 * (peak / TARGET_PEAK_1_5A_DEG_S - 1):+.1f} %)")
    print(f"  1.5A uncontrolled Y(1.07 s):       {y:.3f} m   (target {TARGET_Y_1_5A_M}, "
          f"{100 * (y / TARGET_Y_1_5A_M - 1):+.1f} %)")
    return c


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
