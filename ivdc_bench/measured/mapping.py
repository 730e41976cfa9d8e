"""The mapping of a track log: which column or MDF channel holds which signal, in what unit.

A mapping (YAML, validated by :class:`LogMapping`, unknown keys rejected)::

    name: "Track day 2024-05-14"         # optional, shown in the report
    vehicle_mass_kg: 1850                # optional: GVWR (FMVSS 126) / maximum mass (UN R140)
    channels:
      time:                 {column: "Time[ms]", unit: ms}       # s | ms | us (CSV only)
      handwheel:            {column: "SWA[deg]", unit: deg}      # deg | rad
      yaw_rate:             {column: "YawRate[deg/s]", unit: deg/s}   # deg/s | rad/s
      lateral_acceleration: {column: "AccY[g]", unit: g}         # g | m/s^2
      roll:                 {column: "Roll[deg]", unit: deg}     # optional: deg | rad
      speed:                {column: "Speed[km/h]", unit: km/h}  # optional: km/h | m/s
      lateral_position:     {column: "PosY[m]", unit: m}         # optional: m
      side_slip:            {column: "Beta[deg]", unit: deg}     # optional: deg | rad
    csv: {delimiter: ",", decimal: ".", skip_rows: 0, units_row: false}
    runs:                                # optional; by default kind, direction, amplitude are
      - {file: "sis_*.csv", kind: sis}   #   inferred from the handwheel signal
      - {file: "swd_cw_270.csv", kind: swd, direction: cw, amplitude_deg: 270}

A mapping may instead (or as well) describe several file layouts, each with its own channels,
units and CSV options; a file is read with the first layout whose ``file`` glob matches it (when
given) and whose mapped columns the file has (the top-level ``channels``, when given, is the last
layout tried)::

    layouts:
      - name: "logger A"
        file: "a_*.csv"                  # optional: only files matching this glob
        channels: {handwheel: {column: SWA, unit: deg}, ...}
      - name: "logger B"                 # matched by its column set: the file has every column
        channels: {handwheel: {column: Lenkwinkel, unit: rad}, ...}
        csv: {delimiter: ";", decimal: ","}

A ``runs`` entry may also give per-file ``units`` (channel -> unit, overriding the layout's),
the ``controller`` configuration the run was driven in (``on`` / ``off``: runs of different
configurations are judged as separate vehicles, "controlled" and "uncontrolled") and the
``vehicle_mass_kg`` of that run.

``column`` may be a list of names (e.g. ``["SWA[deg]", "SWA"]``: the CSV header and the MDF
channel name); the first one the file has is used. ``unit`` may be left out when the column
header carries it in brackets (``"SWA[deg]"``), when the CSV has a units row, or when the MDF
channel has a unit. ``invert: true`` flips a channel's sign (loggers on SAE J670 axes, y to the
right). ``lateral_acceleration.roll_corrected: true`` says the logger already removed the
gravity component of body roll (an inertial platform's level-frame acceleration), so a roll
channel is not applied again.

Each channel is one signal of the bench's signal table (:data:`CHANNEL_SIGNALS`,
:data:`ivdc_bench.sim.signals.SIGNALS`): its SI unit is the one the readers convert to, and its
name is the column of the bench's own time series. Mapping problems are reported as
:class:`ivdc_bench.errors.ConfigError` with the file and the key path.
"""

from __future__ import annotations

import fnmatch
import re
from pathlib import Path
from typing import Literal, Optional, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from .. import units
from ..errors import ConfigError
from ..regulation.rules import HANDWHEEL_CUTOFF_HZ, ZEROING_RATE_MIN_DURATION_S
from ..sim import signals

#: The channels a log maps, each the bench signal it is (a name of the signal table).
CHANNEL_SIGNALS = {"time": "time_s", "handwheel": "handwheel_rad", "yaw_rate": "yaw_rate_rad_s",
                   "lateral_acceleration": "ay_mps2", "roll": "roll_rad", "speed": "vx_mps",
                   "lateral_position": "y_m", "side_slip": "side_slip_rad"}
#: The SI unit of each channel: its signal's unit in the signal table.
SI_UNITS = {channel: signals.UNITS[name] for channel, name in CHANNEL_SIGNALS.items()}
#: Channels every run needs (time is also needed, from a column or the MDF master).
REQUIRED_CHANNELS = ("handwheel", "yaw_rate", "lateral_acceleration")
OPTIONAL_CHANNELS = ("roll", "speed", "lateral_position", "side_slip")

_IDENTITY = np.asarray


def _scale(k):
    return lambda x: np.asarray(x, dtype=float) * k


#: Accepted units per channel and their conversion to the channel's SI unit (through ivdc_bench.units).
UNITS = {
    "time": {SI_UNITS["time"]: _IDENTITY, "ms": _scale(1e-3), "us": _scale(1e-6)},
    "handwheel": {"deg": units.deg2rad, SI_UNITS["handwheel"]: _IDENTITY},
    "yaw_rate": {"deg/s": units.deg2rad, SI_UNITS["yaw_rate"]: _IDENTITY},
    "lateral_acceleration": {"g": units.g2mps2, SI_UNITS["lateral_acceleration"]: _IDENTITY},
    "roll": {"deg": units.deg2rad, SI_UNITS["roll"]: _IDENTITY},
    "speed": {"km/h": units.kph2mps, SI_UNITS["speed"]: _IDENTITY},
    "lateral_position": {SI_UNITS["lateral_position"]: _IDENTITY},
    "side_slip": {"deg": units.deg2rad, SI_UNITS["side_slip"]: _IDENTITY},
}
#: Spellings of the units above that loggers write.
UNIT_ALIASES = {
    "sec": "s", "second": "s", "seconds": "s", "msec": "ms", "µs": "us", "μs": "us",
    "°": "deg", "degree": "deg", "degrees": "deg", "grad": "deg",
    "°/s": "deg/s", "deg/sec": "deg/s", "dps": "deg/s", "rad/sec": "rad/s",
    "m/s2": "m/s^2", "m/s²": "m/s^2", "m/s/s": "m/s^2", "mps2": "m/s^2", "m/sec^2": "m/s^2",
    "kph": "km/h", "kmh": "km/h", "km/hr": "km/h", "mps": "m/s",
}


def normalise_unit(text):
    """A unit as the mapping spells it (``UNITS`` keys), or None if not recognised."""
    if text is None:
        return None
    u = str(text).strip()
    u = UNIT_ALIASES.get(u, UNIT_ALIASES.get(u.lower(), u))
    for table in UNITS.values():
        for k in table:
            if u == k or u.lower() == k.lower():
                return k
    return None


def unit_from_label(label):
    """The unit written in brackets at the end of a column name (``"SWA[deg]"`` -> ``"deg"``)."""
    m = re.search(r"[\[(]([^\[\]()]+)[\])]\s*$", str(label))
    return normalise_unit(m.group(1)) if m else None


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ChannelSpec(_Strict):
    """One signal: its column (CSV) or channel name (MDF), unit, and sign.

    ``column`` may list several names (e.g. the CSV header and the MDF channel name); the
    first one the file has is used.
    """

    column: Union[str, list[str]] = Field(description="Column header (CSV) or channel name (MDF), or a "
                                                      "list of candidate names.")
    unit: Optional[str] = Field(None, description="Unit of the logged values; see UNITS.")
    invert: bool = Field(False, description="Multiply by -1 (a logger on SAE axes).")

    @field_validator("column")
    @classmethod
    def _names(cls, value):
        names = [value] if isinstance(value, str) else list(value)
        if not names or any(not str(n).strip() for n in names):
            raise ValueError("column must be a non-empty name or a non-empty list of names")
        return value

    @property
    def names(self):
        return [self.column] if isinstance(self.column, str) else list(self.column)

    @property
    def label(self):
        return repr(self.column) if isinstance(self.column, str) else " / ".join(repr(n) for n in self.column)


class AccelChannelSpec(ChannelSpec):
    roll_corrected: bool = Field(
        False, description="The logger already removed the gravity part of body roll.")


class Channels(_Strict):
    time: Optional[ChannelSpec] = Field(None, description="Time column (CSV; MDF uses its master).")
    handwheel: ChannelSpec
    yaw_rate: ChannelSpec
    lateral_acceleration: AccelChannelSpec
    roll: Optional[ChannelSpec] = None
    speed: Optional[ChannelSpec] = None
    lateral_position: Optional[ChannelSpec] = None
    side_slip: Optional[ChannelSpec] = Field(None, description="Body side-slip angle (an optical sensor), ISO 8855: "
                                                               "positive when the CG moves to the left of the x axis; "
                                                               "used by validate-model (ISO 19364 cross plots).")

    @field_validator("*")
    @classmethod
    def _known_unit(cls, value, info):
        if value is not None and value.unit is not None:
            unit = normalise_unit(value.unit)
            allowed = UNITS[info.field_name]
            if unit not in allowed:
                raise PydanticCustomError("unit", "{reason}", {
                    "reason": f"unit {value.unit!r} is not one of {' | '.join(allowed)}"})
            value = value.model_copy(update={"unit": unit})
        return value


class CsvOptions(_Strict):
    delimiter: Optional[str] = Field(None, description="Field separator; null = detect.")
    decimal: str = Field(".", min_length=1, max_length=1, description="Decimal mark.")
    skip_rows: int = Field(0, ge=0, description="Lines before the header line.")
    units_row: bool = Field(False, description="A line of units follows the header line.")
    encoding: str = Field("utf-8", description="Text encoding.")


def _glob_matches(path, pattern) -> bool:
    p = Path(path)
    return fnmatch.fnmatch(p.name, pattern) or fnmatch.fnmatch(p.as_posix(), pattern)


#: The vehicle a run's ``controller`` configuration is judged as (None: one vehicle, "measured").
CONFIGURATION_VEHICLES = {True: "controlled", False: "uncontrolled", None: "measured"}


class RunSpec(_Strict):
    """What a file (matched by a glob on its name or path) holds; None = infer."""

    file: str = Field(min_length=1, description="Glob on the file name or path, e.g. 'swd_*.csv'.")
    kind: Optional[Literal["sis", "swd"]] = None
    direction: Optional[Literal["ccw", "cw"]] = None
    amplitude_deg: Optional[float] = Field(None, gt=0, description="Commanded SwD amplitude [deg].")
    units: dict[str, str] = Field(default_factory=dict,
                                  description="Per-file units: channel -> unit, overriding the layout's.")
    controller: Optional[bool] = Field(None, description="The ESC configuration of the run: on (controlled) or "
                                                         "off (uncontrolled); judged as separate vehicles.")
    vehicle_mass_kg: Optional[float] = Field(None, gt=0, description="The run's vehicle mass [kg].")

    @field_validator("units")
    @classmethod
    def _units(cls, value):
        out = {}
        for channel, unit in value.items():
            if channel not in UNITS:
                raise PydanticCustomError("unit", "{reason}", {
                    "reason": f"unknown channel {channel!r} in units: one of {', '.join(UNITS)}"})
            u = normalise_unit(unit)
            if u not in UNITS[channel]:
                raise PydanticCustomError("unit", "{reason}", {
                    "reason": f"unit {unit!r} of {channel} is not one of {' | '.join(UNITS[channel])}"})
            out[channel] = u
        return out

    @property
    def vehicle(self) -> str:
        """The vehicle the run is judged as: "controlled", "uncontrolled" or "measured"."""
        return CONFIGURATION_VEHICLES[self.controller]


class Layout(_Strict):
    """One file layout: its channels, units and CSV options, and which files it is for."""

    name: Optional[str] = Field(None, description="Shown in the files table.")
    file: Optional[str] = Field(None, min_length=1, description="Glob on the file name or path; null = any file "
                                                                 "that has the layout's columns.")
    channels: Channels
    csv: CsvOptions = CsvOptions()


#: Longest interval between two time stamps accepted by default [s]: half a period of the 10 Hz
#: handwheel filter (S7.11.1). A shorter gap (a dropout, the jitter of a logger's clock) is
#: bridged by the linear interpolation onto a uniform time base, and the filters pass nothing
#: that varies within it; a longer one is missing data.
MAX_GAP_S = 0.5 / HANDWHEEL_CUTOFF_HZ
#: The largest ``max_gap_s`` a mapping may set [s]: the 200 ms the handwheel rate must stay above
#: 75 deg/s (S7.11.5.1); a longer gap could hold the zeroing instant.
MAX_GAP_LIMIT_S = ZEROING_RATE_MIN_DURATION_S


class LogMapping(_Strict):
    name: Optional[str] = None
    description: Optional[str] = None
    max_gap_s: float = Field(MAX_GAP_S, gt=0, le=MAX_GAP_LIMIT_S,
                             description="Longest interval between two time stamps [s]; a shorter gap or jitter "
                                         "is resampled (noted), a longer one refuses the file.")
    vehicle_mass_kg: Optional[float] = Field(
        None, gt=0, description="GVWR (FMVSS 126) or maximum mass (UN R140) [kg].")
    channels: Optional[Channels] = None
    csv: CsvOptions = CsvOptions()
    layouts: list[Layout] = Field(default_factory=list)
    runs: list[RunSpec] = Field(default_factory=list)

    @model_validator(mode="after")
    def _some_channels(self):
        if self.channels is None and not self.layouts:
            raise ValueError("channels or layouts: a mapping needs at least one layout of channels")
        return self

    def run_spec(self, path):
        """The first ``runs`` entry whose glob matches ``path`` (its name or its path), or None."""
        for spec in self.runs:
            if _glob_matches(path, spec.file):
                return spec
        return None

    def candidates(self, path):
        """The single-layout mappings to read ``path`` with, in order: ``(layout name, mapping)``
        for each layout whose ``file`` glob matches (or has none), then the top-level channels;
        the run's per-file ``units`` applied. The file is read with the first that fits its
        columns."""
        spec = self.run_spec(path)
        found = [(lay.name or f"layouts[{i}]", lay.channels, lay.csv) for i, lay in enumerate(self.layouts)
                 if lay.file is None or _glob_matches(path, lay.file)]
        if self.channels is not None:
            found.append((None, self.channels, self.csv))
        out = []
        for name, channels, csv in found:
            if spec is not None and spec.units:
                channels = channels.model_copy(update={
                    ch: getattr(channels, ch).model_copy(update={"unit": unit})
                    for ch, unit in spec.units.items() if getattr(channels, ch) is not None})
            out.append((name, self.model_copy(update={"channels": channels, "csv": csv, "layouts": []})))
        return out


def mapping_from_dict(data, source="<mapping>"):
    """Validate a mapping given as a dict; ConfigError lists every problem with its key path."""
    if not isinstance(data, dict):
        raise ConfigError([(str(source), "", f"a mapping must be a YAML mapping, got {type(data).__name__}")])
    try:
        return LogMapping.model_validate(data)
    except ValidationError as exc:
        problems = []
        for err in exc.errors():
            loc = ".".join(str(x) for x in err["loc"])
            msg = err["msg"]
            if err["type"] == "extra_forbidden":
                msg = "unknown key"
            elif err["type"] == "missing":
                msg = "required key missing"
            elif err["type"] == "unit":
                loc += ".unit"
            problems.append((str(source), loc, msg.removeprefix("Value error, ")))
        raise ConfigError(problems) from None


def load_mapping(path):
    """Read and validate a mapping YAML file (ConfigError on any problem)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError([(str(path), "", f"cannot read the mapping: {exc.strerror or exc}")]) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError([(str(path), "", f"not valid YAML: {exc}")]) from None
    return mapping_from_dict(data, path)
