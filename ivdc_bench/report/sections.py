"""The report's sections in the page's order: each a :class:`Section` (its name in the template,
its anchor and the table of contents' words, the function that builds it from the
:class:`~ivdc_bench.report.building.Page`, its template, the runs it gives the run explorer).

A section whose builder returns nothing (None, an empty list) is not in the page; a procedure
added to the bench adds its section here (docs/developing.md, "Adding a procedure"). A section
without a template of its own only lists its runs in the run explorer (the replay).
"""

from __future__ import annotations

from typing import Any, Callable, NamedTuple, Optional

from . import explorer
from .building import Page
from .dlc_section import dlc_section
from .iso7401_section import FREQUENCY_GROUP, STEP_GROUP, iso7401_section
from .lane_change_section import lane_change_section
from .model_validation_section import model_validation_section
from .regulation_sections import measured_section, sis_section, swd_section, verdict_section
from .robustness_section import robustness_section
from .run_sections import model_card_section, provenance_section
from .study_sections import studies_section
from .verification_section import verification_section


class Section(NamedTuple):
    """One section of the report (see the module docstring)."""

    key: str                                  #: its value's name in the template's context
    id: str                                   #: its anchor in the page
    title: str                                #: its words in the table of contents
    build: Callable[[Page], Any]              #: its value from the results (None: not in the page)
    template: Optional[str]                   #: its template (``templates/sections/``), None: none
    explorer: tuple = ()                      #: its runs' groups in the run explorer (:class:`~.explorer.Group`)


def _explorer(page: Page):
    return explorer.explorer_section(page, tuple(g for s in SECTIONS for g in s.explorer))


def _part(key: str) -> str:
    return f"sections/{key}.html.j2"


#: The sections, in the page's order.
SECTIONS = (
    Section("verdict", "verdict", "Verdict", verdict_section, _part("verdict")),
    Section("model_validation", "model-validation", "Model validation", model_validation_section,
            _part("model_validation")),
    Section("sis", "sis", "Slowly increasing steer", sis_section, _part("sis"), (explorer.SIS,)),
    Section("swd", "swd", "Sine with dwell", swd_section, _part("swd"), (explorer.SWD,)),
    Section("dlc", "dlc", "Double lane change", dlc_section, _part("dlc"), (explorer.DLC,)),
    Section("iso7401", "iso7401", "ISO 7401", iso7401_section, _part("iso7401"), (STEP_GROUP, FREQUENCY_GROUP)),
    Section("verification", "verification", "Numerical verification", verification_section, _part("verification")),
    Section("lane_change", "lane-change", "Closed-loop lane change", lane_change_section, _part("lane_change")),
    Section("studies", "studies", "Studies", studies_section, _part("studies"), (explorer.STUDIES,)),
    Section("robustness", "robustness", "Robustness", robustness_section, _part("robustness")),
    Section("replay", "replay", "Replayed logs", lambda page: None, None, (explorer.REPLAY,)),
    Section("explorer", "explorer", "Run explorer", _explorer, _part("explorer")),
    Section("measured", "files", "Input files", measured_section, _part("measured")),
    Section("model_card", "model-card", "Model card", model_card_section, _part("model_card")),
    Section("provenance", "provenance", "Provenance", provenance_section, _part("provenance")),
)
