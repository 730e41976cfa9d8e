"""The search-space file of ``ivdc-bench tune``: schema, loading, the check against the config.

A space file (YAML) says which controller keys a trial sets (``parameters``: a range on a linear or
log scale, real or integer, or a list of choices), what a trial is scored by (``objective``: the
weights of the intervention effort), what it must meet (``constraints``: the margins to S5.2's
limits, the whole-window bound, chatter, convergence at dt/2, no marginal run), which runs it sees
(``training``) and on which plants (``plants``: the nominal car, Monte-Carlo samples, named
variants; scored on the worst case or a quantile). It is validated as every config is: every
problem names the file, the key and what is wrong (:class:`ivdc_bench.errors.ConfigError`, exit 2),
and each parameter's range is checked against the config's own schema (:func:`check_against_config`:
the lowest, the highest values and every choice must make a valid config).

A parameter's key is a dotted key of the bench config under ``controller.`` (the ``--set`` syntax),
optionally with a list index: ``controller.rho.chi[1]`` sets the second breakpoint of rho(chi) and
keeps the config's others. The file format is documented in docs/tuning.md.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import AfterValidator, Field, ValidationError, field_validator, model_validator

from ivdc_bench.config.schema_base import ConfigModel, invalid
from ivdc_bench.config.schema_studies import HeldOutVariant, RobustnessConfig, unique_variant_names
from ivdc_bench.errors import ConfigError

#: A parameter's key: a dotted controller key, optionally indexing a list (``controller.rho.chi[1]``).
KEY_PATTERN = re.compile(r"^controller(\.[A-Za-z_][A-Za-z0-9_]*)+(\[(\d+)\])?$")
#: The effort terms a trial's objective weighs (:mod:`ivdc_bench.tuning.objective`).
EFFORT_TERMS = ("brake_energy_kj", "afs_angle_deg_s", "afs_rate_deg", "speed_lost_kph")
#: Gains keys live in a gains file; the rest of a tuned set in a controller file.
GAINS_PREFIX = "controller.gains."

Choice = Union[bool, int, float, str]


class Parameter(ConfigModel):
    """One searched key: a range (``low``, ``high``, ``scale``, ``type``, ``step``) or ``choices``."""

    low: float | None = Field(None, description="Lowest value (a range).")
    high: float | None = Field(None, description="Highest value (a range).")
    scale: Literal["linear", "log"] = Field("linear", description="How the range is sampled: linear | log.")
    type: Literal["real", "int"] = Field("real", description="real | int (a whole number).")
    step: float | None = Field(None, gt=0, description="Sample only low + k step (linear scale only); null = any.")
    choices: list[Choice] | None = Field(None, min_length=2, max_length=50,
                                         description="The values to choose from (instead of a range).")
    description: str = Field("", max_length=300, description="What the key is, in words (the report shows it).")

    @model_validator(mode="after")
    def _range_or_choices(self):
        if self.choices is not None:
            if self.low is not None or self.high is not None:
                raise invalid("give either choices or low and high, not both", ("low", "high"))
            if len({json.dumps(c) for c in self.choices}) != len(self.choices):
                raise invalid("choices must not repeat")
            return self
        if self.low is None or self.high is None:
            raise invalid("a range needs low and high (or give choices)", ("low", "high"))
        if not self.low < self.high:
            raise invalid(f"low ({self.low:g}) must be below high ({self.high:g})", ("low", "high"))
        if self.scale == "log" and self.low <= 0:
            raise invalid(f"a log scale needs low > 0 (got {self.low:g})", ("low", "scale"))
        if self.step is not None and self.scale == "log":
            raise invalid("step needs the linear scale", ("scale",))
        if self.type == "int" and (self.low != int(self.low) or self.high != int(self.high)):
            raise invalid("an int range needs whole-number low and high", ("low", "high"))
        if self.type == "int" and self.step is not None and self.step != int(self.step):
            raise invalid("an int range needs a whole-number step", ("step",))
        return self

    @property
    def numeric(self) -> bool:
        return self.choices is None

    def position(self, value) -> float | None:
        """Where ``value`` lies in the range on its scale, 0 at ``low`` and 1 at ``high`` (None: choices)."""
        if not self.numeric:
            return None
        if self.scale == "log":
            return math.log(float(value) / self.low) / math.log(self.high / self.low)
        return (float(value) - self.low) / (self.high - self.low)

    def contains(self, value) -> bool:
        """Whether ``value`` is one the parameter can take."""
        if not self.numeric:
            return any(json.dumps(value) == json.dumps(c) for c in self.choices)
        try:
            v = float(value)
        except (TypeError, ValueError):
            return False
        return self.low <= v <= self.high and (self.type != "int" or v == int(v))


class EffortWeights(ConfigModel):
    """Weights of the intervention effort's terms, each relative to the starting set's value of it."""

    brake_energy_kj: float = Field(1.0, ge=0, description="Brake energy over the training series, sum of "
                                   "T_w |v_x| / R_w over the wheels, integrated [kJ].")
    afs_angle_deg_s: float = Field(0.0, ge=0, description="Integral of |AFS correction| over the series [deg s].")
    afs_rate_deg: float = Field(0.0, ge=0, description="Integral of |AFS correction rate| (its travel) [deg].")
    speed_lost_kph: float = Field(0.0, ge=0, description="Mean over the runs of the speed lost from entry to "
                                  "the run's end [km/h] (coasting's share is the same for every set).")


class Objective(ConfigModel):
    """What a trial is scored by (smaller is better)."""

    kind: Literal["effort", "least_regularisation"] = Field(
        "effort", description="effort: the weighted intervention (plus window_ratio x the worst whole-window "
        "ratio); least_regularisation: the mean position of the numeric parameters in their ranges (0 at low), "
        "for a regularisation whose least smoothing is wanted.")
    weights: EffortWeights = Field(default_factory=EffortWeights, description="The effort terms' weights.")
    window_ratio: float = Field(0.0, ge=0, description="Weight of the worst whole-window yaw rate over the "
                                "eq. 4.6 bound, added to the effort (0: the bound is a constraint only).")

    @model_validator(mode="after")
    def _something_weighed(self):
        if self.kind == "effort" and self.window_ratio == 0 and not any(
                getattr(self.weights, k) > 0 for k in EFFORT_TERMS):
            raise invalid("an effort objective needs a weight above 0 (weights or window_ratio)",
                          ("weights", "window_ratio"))
        return self


class Convergence(ConfigModel):
    """Largest changes of the training runs when the step is halved (the docs/model.md requirement)."""

    peak_pct: float = Field(1.0, gt=0, description="Peak yaw rate of a SwD run [%].")
    ratio_pct_points: float = Field(0.1, gt=0, description="A yaw-rate ratio [percentage points].")
    displacement_m: float = Field(0.005, gt=0, description="The lateral displacement [m].")
    dlc_pct: float = Field(1.0, gt=0, description="The training DLC's yaw-rate RMSE and largest side slip [%].")


class Constraints(ConfigModel):
    """What a feasible trial meets on every plant and run of the training set."""

    ratio_1_margin_pct: float = Field(0.0, ge=0, lt=35, description="Every run's ratio at COS + 1.00 s at most "
                                      "35 % less this [percentage points].")
    ratio_175_margin_pct: float = Field(0.0, ge=0, lt=20, description="Every run's ratio at COS + 1.75 s at most "
                                        "20 % less this [percentage points].")
    displacement_margin_m: float = Field(0.0, ge=0, le=2, description="Every run judged for responsiveness "
                                         "displaces at least its limit plus this [m].")
    max_window_ratio: float | None = Field(1.05, gt=0, le=100, description="Largest whole-window yaw rate over "
                                           "the eq. 4.6 bound, any run [-]; null = no bound.")
    max_chatter_share: float = Field(0.05, gt=0, le=1, description="Largest share of the AFS command's and the "
                                     "DYC yaw moment's spectral energy above 10 Hz, any run [-].")
    convergence: Convergence | None = Field(default_factory=Convergence, description="Halving the step moves "
                                            "no judged value beyond these (null: not checked).")
    not_marginal: bool = Field(True, description="No run within its numerical uncertainty (dt -> dt/2) of a limit "
                               "(the verification's MARGINAL); needs convergence.")

    @model_validator(mode="after")
    def _marginal_needs_convergence(self):
        if self.not_marginal and self.convergence is None:
            raise invalid("not_marginal needs the dt/2 runs of convergence (set convergence, or not_marginal: false)",
                          ("convergence",))
        return self


class TrainingDlc(ConfigModel):
    """The training double lane change (chatter and convergence only); not the thesis's Table 5.3 case."""

    amplitude_deg: float = Field(400.0, gt=0, le=1500, description="Handwheel amplitude [deg].")
    speed_kph: float = Field(100.0, gt=0, le=200, description="Speed held [km/h].")
    mu: float | None = Field(None, gt=0.05, le=1.5, description="Road mu; null = the config's road.mu [-].")
    cases: list[Literal["afs", "dyc", "afs_dyc"]] = Field(["dyc", "afs_dyc"], min_length=1,
                                                          description="The controller cases run.")
    must_settle: list[Literal["afs", "dyc", "afs_dyc"]] = Field(
        default_factory=list, description="Cases that must end settled (no spin-out, no other failure) at dt and "
        "at dt/2; empty: the DLC is judged for chatter and convergence only.")

    @model_validator(mode="after")
    def _settle_cases_run(self):
        missing = [c for c in self.must_settle if c not in self.cases]
        if missing:
            raise ValueError(f"must_settle names {', '.join(missing)}, not among the cases run "
                             f"({', '.join(self.cases)})")
        return self


class Training(ConfigModel):
    """The runs a trial sees: the config's SIS (controller on) for A, then its SwD series of the
    controlled car in ``directions`` (the config's amplitudes), at dt and dt/2; the same series with
    the DYC alone; the training DLC."""

    directions: list[Literal["ccw", "cw"]] = Field(["ccw"], min_length=1, max_length=2,
                                                   description="SwD series of the nominal car (ccw and cw mirror "
                                                   "each other; cw is then held out).")
    dyc_only: bool = Field(True, description="Also the series with the DYC alone (afs.enabled false, rho 0): "
                           "chatter and convergence.")
    dlc: TrainingDlc | None = Field(default_factory=TrainingDlc, description="The training double lane change "
                                    "(null: none).")


class Plants(ConfigModel):
    """The plants every trial is judged on: the nominal car, and the robustness study's Monte-Carlo
    samples and/or named variants (the controller keeps its nominal parameters and road mu)."""

    samples: RobustnessConfig | None = Field(None, description="Monte-Carlo vehicles (the robustness study's "
                                             "keys: samples, seed, ranges; its directions and SIS runs each).")
    variants: Annotated[list[HeldOutVariant], AfterValidator(unique_variant_names)] = Field(
        default_factory=list, max_length=50, description="Named variants "
                                           "(name, speed_kph, mu, payload_kg), each with its own SIS and series.")
    score: Literal["worst", "quantile"] = Field("worst", description="The objective over the plants: the worst "
                                                "plant's effort, or a quantile of the plants' efforts.")
    quantile: float = Field(0.9, gt=0, le=1, description="The quantile (score: quantile) [-].")


class SearchSpace(ConfigModel):
    """A search-space file of ``ivdc-bench tune``."""

    name: str = Field(min_length=1, max_length=120, description="Name of the space (the default study name).")
    description: str = Field("", max_length=2000, description="What is searched and why.")
    parameters: dict[str, Parameter] = Field(min_length=1, max_length=100, description="The searched keys.")
    objective: Objective = Field(default_factory=Objective, description="What a trial is scored by.")
    constraints: Constraints = Field(default_factory=Constraints, description="What a feasible trial meets.")
    training: Training = Field(default_factory=Training, description="The runs a trial sees.")
    plants: Plants = Field(default_factory=Plants, description="The plants a trial is judged on.")

    @field_validator("parameters")
    @classmethod
    def _keys(cls, value):
        bad = [k for k in value if not KEY_PATTERN.match(k)]
        if bad:
            raise invalid(f"a parameter key is a dotted controller key, optionally with a list index "
                          f"(controller.gains.afs_yaw.k1, controller.rho.chi[1]); got {', '.join(map(repr, bad))}")
        bases = [split_key(k)[0] for k in value]
        clash = sorted({b for b in bases if b in value and any(k != b and split_key(k)[0] == b for k in value)})
        if clash:
            raise invalid(f"a list is searched whole or by index, not both: {', '.join(clash)}")
        return value


def split_key(key: str) -> tuple[str, int | None]:
    """``"controller.rho.chi[1]"`` -> ``("controller.rho.chi", 1)``; an unindexed key -> ``(key, None)``."""
    m = KEY_PATTERN.match(key)
    if m is None or m.group(3) is None:
        return key, None
    return key[: key.rindex("[")], int(m.group(3))


def load_space(path) -> SearchSpace:
    """Read and validate a space file; :class:`ConfigError` names the file, the key and what is wrong."""
    from ivdc_bench.config.messages import show
    from ivdc_bench.config.safe_yaml import parse_yaml, read_bounded

    path = Path(path)
    try:
        data = parse_yaml(read_bounded(path))
    except OSError as exc:
        raise ConfigError([(str(path), "", f"cannot read the space file: {exc.strerror or exc}")]) from None
    except (ValueError, Exception) as exc:   # YAML syntax (yaml.YAMLError) or what the bench refuses
        raise ConfigError([(str(path), "", f"not a valid YAML file: {' '.join(str(exc).split())[:300]}")]) from None
    if not isinstance(data, dict):
        raise ConfigError([(str(path), "", f"a space file must be a YAML mapping (got {show(data)})")])
    try:
        return SearchSpace.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(_problems(path, exc)) from None


def _problems(path, exc: ValidationError) -> list:
    from ivdc_bench.config.messages import show

    problems = []
    for e in exc.errors(include_url=False):
        loc = list(e["loc"])
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        elif e["type"] == "missing":
            msg = "field required"
        elif e["type"] == "cross_field":
            msg = str((e.get("ctx") or {}).get("reason", msg))
        elif "input" in e and not isinstance(e["input"], dict):
            msg = f"{msg[:1].lower()}{msg[1:]} (got {show(e['input'])})"
        # a parameter's key contains dots: keep it whole, then the field
        text = ""
        for part in loc:
            text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
        problems.append((str(path), text, msg))
    return problems


def space_digest(space: SearchSpace) -> str:
    """SHA-256 of the space as validated (defaults filled): a resumed study must have the same."""
    return hashlib.sha256(json.dumps(space.model_dump(mode="json"), sort_keys=True).encode()).hexdigest()


# --- values, overrides and the check against the config --------------------------------------------


def value_at(tree, dotted: str):
    """The value at a dotted key of a plain dict (``KeyError`` when a part is missing)."""
    node = tree
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(dotted)
        node = node[part]
    return node


def overrides(values: dict, base: dict) -> list[str]:
    """The ``--set`` overrides of a trial's ``values`` (``{key: value}``); an indexed key replaces one
    entry of the list the ``base`` config (its ``model_dump(mode="json")``) has there."""
    lists: dict[str, list] = {}
    out = []
    for key, value in values.items():
        name, index = split_key(key)
        if index is None:
            out.append(f"{name}={json.dumps(value)}")
            continue
        if name not in lists:
            lists[name] = list(value_at(base, name))
        lists[name][index] = value
    out.extend(f"{name}={json.dumps(v)}" for name, v in lists.items())
    return out


def start_values(space: SearchSpace, base: dict) -> dict:
    """The starting set's value of every parameter (``base``: the config's ``model_dump(mode="json")``);
    a key the config does not have gives no value."""
    out = {}
    for key in space.parameters:
        name, index = split_key(key)
        try:
            v = value_at(base, name)
            out[key] = v if index is None else v[index]
        except (KeyError, IndexError, TypeError):
            continue
    return out


def check_against_config(space: SearchSpace, space_path, config_path, base_overrides=(), allow_outside=False):
    """Check every parameter against the config: its key exists, and its lowest and highest values and
    each of its choices make a valid config (the config's own schema and ranges). Returns the base
    config's :class:`~ivdc_bench.config.loader.LoadedConfig`; raises :class:`ConfigError` naming the
    space file and ``parameters.<key>`` for each problem."""
    from ivdc_bench.config import load_config

    loaded = load_config(config_path, list(base_overrides), allow_outside=allow_outside)
    base = loaded.config.model_dump(mode="json", by_alias=True)
    problems = []
    for key in space.parameters:
        name, index = split_key(key)
        try:
            v = value_at(base, name)
        except KeyError:
            problems.append((str(space_path), f"parameters.{key}", f"the config has no key {name}"))
            continue
        if index is not None and (not isinstance(v, list) or index >= len(v)):
            problems.append((str(space_path), f"parameters.{key}",
                             f"{name} is not a list with an entry {index} in the config (it is {json.dumps(v)})"))
    if problems:
        raise ConfigError(problems)
    levels = [{k: p.low if p.type == "real" else int(p.low) for k, p in space.parameters.items() if p.numeric},
              {k: p.high if p.type == "real" else int(p.high) for k, p in space.parameters.items() if p.numeric}]
    n_choices = max([len(p.choices) for p in space.parameters.values() if not p.numeric] or [0])
    for j in range(n_choices):
        levels.append({k: p.choices[min(j, len(p.choices) - 1)] for k, p in space.parameters.items()
                       if not p.numeric})
    what = ["low", "high"] + ["choices"] * n_choices
    for values, field in zip(levels, what):
        if not values:
            continue
        try:
            load_config(config_path, list(base_overrides) + overrides(values, base), allow_outside=allow_outside)
        except ConfigError as exc:
            for _, keypath, msg in exc.problems:
                key = _parameter_of(keypath, space)
                where = f"parameters.{key}.{field}" if key else f"parameters ({field})"
                problems.append((str(space_path), where, f"makes an invalid config: {keypath}: {msg}"))
    if problems:
        raise ConfigError(problems)
    return loaded


def _parameter_of(keypath, space: SearchSpace) -> str | None:
    """The parameter whose key the config problem at ``keypath`` (a tuple or text) is about."""
    from ivdc_bench.config.messages import dotted

    text = keypath if isinstance(keypath, str) else dotted(tuple(keypath))
    for key in space.parameters:
        name, _ = split_key(key)
        if text == name or text.startswith(name + ".") or text.startswith(name + "["):
            return key
    return None
