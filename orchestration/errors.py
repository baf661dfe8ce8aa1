"""Exceptions of the orchestration layer."""


class ScenarioError(ValueError):
    """A scenario file is malformed; the message names the file, the field and the value."""

    def __init__(self, path, field: str, value, reason: str):
        self.path, self.field, self.value, self.reason = path, field, value, reason
        super().__init__(f"{path}: {field} = {value!r}: {reason}")


class SimulationError(RuntimeError):
    """An FMU call failed during a co-simulation; the message carries the FMU's log."""


class MissingFmuError(FileNotFoundError):
    """A scenario names an FMU that has not been built."""
