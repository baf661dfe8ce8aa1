"""Exceptions of the orchestration layer."""

from typing import Any

from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError


def plain(value: Any) -> Any:
    """``value`` with NumPy scalars and arrays turned into Python numbers and lists, for messages.

    ``repr(np.float64(1.0))`` is ``np.float64(1.0)`` since NumPy 2; a user reads ``1.0``.
    Lists, tuples and dicts are converted element by element; anything else is returned as is.
    """
    if isinstance(value, dict):
        return {plain(k): plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [plain(v) for v in value]
    if isinstance(value, tuple):
        return tuple(plain(v) for v in value)
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # numpy.generic and numpy.ndarray
        return value.tolist()
    return value


class ScenarioError(TcpaFmiError, ValueError):
    """A scenario file is malformed; the message names the file, the field and the value."""

    def __init__(self, path, field: str, value, reason: str):
        self.path, self.field, self.value, self.reason = path, field, value, reason
        super().__init__(f"{path}: {field} = {plain(value)!r}: {reason}")


class SimulationError(TcpaFmiError, RuntimeError):
    """An FMU call failed during a co-simulation; the message carries the FMU's log."""

    exit_code = EXIT_FAILED


class MissingFmuError(TcpaFmiError, FileNotFoundError):
    """A scenario names an FMU that has not been built."""


class OverrideError(ScenarioError):
    """A ``--set COMPONENT.PARAM=VALUE`` (the API's ``set=``) the scenario's FMUs cannot take.

    The message names the option as given and why: ``--set controller.Kp=abc: 'abc' is not a Real
    (PiController.Kp)``.
    """

    def __init__(self, key: str, value: Any, reason: str):
        self.path, self.field, self.value, self.reason = "--set", key, value, reason
        ValueError.__init__(self, f"--set {key}={override_text(value)}: {reason}")


def override_text(value: Any) -> str:
    """An override's value as the user typed it, near enough: ``abc``, ``40.0``, ``true``."""
    value = plain(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    return value if isinstance(value, str) else repr(value)
