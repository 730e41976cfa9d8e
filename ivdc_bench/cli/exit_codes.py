"""The exit codes of every command, and the verdict's (the README's table)."""

from __future__ import annotations

EXIT_PASS, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3
#: Ctrl-C (SIGINT); another terminating signal exits 128 + its number (SIGTERM 143), as a shell does.
EXIT_INTERRUPTED = 130
#: The procedure is not the regulation's: PASS or FAIL on a reduced procedure (the verdict names why).
EXIT_NOT_COMPLIANT = 4
#: MARGINAL: no run fails beyond its numerical uncertainty, and a run is within it of a limit.
EXIT_MARGINAL = 5
#: The simulation could not be completed: a run diverged, a user's FMU failed, crashed or hung
#: (the summary's and the manifest's ``incomplete_runs`` name each); not a verdict of the car.
EXIT_INCOMPLETE = 6
#: ``report`` wrote the report, but some of it is missing: a time-series file is missing or damaged.
EXIT_REPORT_INCOMPLETE = 7


def verdict_exit_code(v: dict, no_gate: bool) -> int:
    """The exit code of a verdict dict (``state`` pass / fail / marginal / not-compliant / not-gated /
    incomplete: the simulation could not be completed, whatever ``--no-gate`` says)."""
    if v.get("state") == "incomplete":
        return EXIT_INCOMPLETE
    if not v.get("gated") or no_gate:
        return EXIT_PASS
    if v.get("compliant") is False or v.get("state") == "not-compliant":
        return EXIT_NOT_COMPLIANT
    if v.get("state") == "marginal":
        return EXIT_MARGINAL
    return EXIT_FAIL if v.get("passed") is False else EXIT_PASS
