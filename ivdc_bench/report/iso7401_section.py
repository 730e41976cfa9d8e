"""The report's ISO 7401 section: the step input's and the frequency response's characteristic
values of every run beside the linear bicycle's, the step responses and the Bode diagram."""

from __future__ import annotations

from typing import Optional

from . import iso7401_figures
from .building import TABLE_DIGITS, Page, explorer_link, field, fmt, make_table, outcome_cell, read_columns
from .explorer import Group
from .plotting import svg_markup


def _words(row: dict) -> list:
    return [f"{row.get('vehicle')}, {row.get('direction')}", row.get("input")]


#: The section's runs in the run explorer.
STEP_GROUP = Group("iso7401_step", "ISO 7401 step input", describe=_words)
FREQUENCY_GROUP = Group("iso7401_frequency", "ISO 7401 frequency response", describe=_words)

_RUN = [("run", field("run_id")), ("vehicle", field("vehicle")), ("direction", field("direction")),
        ("outcome", lambda r: outcome_cell(r.get("outcome")))]


def _pairs(items) -> list:
    """Columns ``ours`` and ``bicycle`` of each ``(header, key)``."""
    return [c for header, key in items for c in ((header, field(key)), (f"{header}, bicycle", field(f"bicycle_{key}")))]


_STEP = _RUN + _pairs((("yaw-rate response time [s]", "yaw_rate_response_time_s"),
                       ("yaw-rate peak response time [s]", "yaw_rate_peak_response_time_s"),
                       ("yaw-rate overshoot [%]", "yaw_rate_overshoot_pct"),
                       ("yaw-rate gain [1/s]", "yaw_rate_gain_per_s"),
                       ("a_y response time [s]", "ay_response_time_s"),
                       ("a_y peak response time [s]", "ay_peak_response_time_s"),
                       ("a_y overshoot [%]", "ay_overshoot_pct"),
                       ("a_y gain [g/100 deg]", "ay_gain_g_per_100deg")))
_FREQUENCY = _RUN + _pairs((("yaw-rate gain 0 Hz [1/s]", "yaw_rate_gain_0hz_per_s"),
                            ("yaw-rate gain 1 Hz [1/s]", "yaw_rate_gain_1hz_per_s"),
                            ("yaw-rate phase 1 Hz [deg]", "yaw_rate_phase_1hz_deg"),
                            ("yaw-rate resonance [Hz]", "yaw_rate_resonance_hz"),
                            ("yaw-rate bandwidth [Hz]", "yaw_rate_bandwidth_hz"),
                            ("a_y gain 0 Hz [g/100 deg]", "ay_gain_0hz_g_per_100deg"),
                            ("a_y gain 1 Hz [g/100 deg]", "ay_gain_1hz_g_per_100deg"),
                            ("a_y phase 1 Hz [deg]", "ay_phase_1hz_deg"),
                            ("a_y bandwidth [Hz]", "ay_bandwidth_hz"))) + [
    ("min coherence", field("min_coherence"))]


def _step(page: Page, block: dict) -> dict:
    rows = page.summary.table("iso7401_step")
    runs = {}
    for r in rows:
        if r.get("time_origin_s") is None:
            continue
        cols = read_columns(page.run_dir, "iso7401_step", r["run_id"], page.notes, iso7401_figures.STEP_SIGNALS)
        if cols is not None:
            runs[r["run_id"]] = cols
    table = make_table("Step input: the characteristic values of every run beside the linear bicycle's for the same "
                       "handwheel (times from 50 % of the handwheel step)", _STEP, rows, id="table-iso7401-step",
                       significant_digits=TABLE_DIGITS, row_link=explorer_link("iso7401_step"))
    return {"block": block, "table": table, "amplitude": fmt(block.get("amplitude_deg")),
            "ramp": fmt(block.get("ramp_s")), "speed": fmt(block.get("speed_kph")),
            "ay": fmt(block.get("lateral_acceleration_g")),
            "figure": svg_markup(iso7401_figures.step_responses(runs, rows))}


def _frequency(page: Page, block: dict) -> dict:
    rows = page.summary.table("iso7401_frequency")
    table = make_table("Frequency response: the characteristic values of every run beside the linear bicycle's "
                       "(phase negative: the response lags the handwheel)", _FREQUENCY, rows,
                       id="table-iso7401-frequency", significant_digits=TABLE_DIGITS,
                       row_link=explorer_link("iso7401_frequency"))
    return {"block": block, "table": table, "input": block.get("input"), "amplitude": fmt(block.get("amplitude_deg")),
            "pulse": fmt(block.get("pulse_s")), "speed": fmt(block.get("speed_kph")),
            "max_frequency": fmt(block.get("max_frequency_hz")),
            "figure": svg_markup(iso7401_figures.bode(page.summary.table("iso7401_frequency_response")))}


def iso7401_section(page: Page) -> Optional[dict]:
    """The section's context (None when no ISO 7401 test ran)."""
    step, frequency = page.summary.block("iso7401_step"), page.summary.block("iso7401_frequency")
    if not step and not frequency:
        return None
    return {"step": _step(page, step) if step else None,
            "frequency": _frequency(page, frequency) if frequency else None}
