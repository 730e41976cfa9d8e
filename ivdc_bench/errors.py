"""The bench's exceptions: one base class, each subclassing the matching built-in."""


class IvdcBenchError(Exception):
    """Base class of every error the bench raises on purpose."""


class ConfigError(IvdcBenchError, ValueError):
    """A configuration file is unreadable or invalid.

    ``problems`` holds one ``(file, key_path, message)`` tuple per problem, so the CLI can list
    every problem at once.
    """

    def __init__(self, problems):
        self.problems = list(problems)
        lines = [f"{f}: {k}: {m}" if k else f"{f}: {m}" for f, k, m in self.problems]
        super().__init__("invalid configuration:\n  " + "\n  ".join(lines))


class DataError(IvdcBenchError, ValueError):
    """A time series cannot be evaluated (too short, missing channel, non-monotonic time...)."""


class ResultsError(IvdcBenchError, OSError):
    """A results directory is missing or incomplete."""


class ControllerError(IvdcBenchError, RuntimeError):
    """A controller under test (a Python class, an FMU) cannot be loaded or raised at a step."""
