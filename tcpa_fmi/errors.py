"""The root of every user-facing error of tcpa-fmi, and the errors of the models, FMU bridge and presets.

Every error a user can meet derives from :class:`TcpaFmiError`, which carries the exit code the
``tcpa-fmi`` command line maps it to; each also subclasses the built-in that fits, so callers that
catch ``ValueError`` (a bad value) or ``RuntimeError`` (a failed computation) keep working.
"""

EXIT_FAILED = 1
"""Exit code of a command whose work failed (a simulation error, a target missed)."""

EXIT_BAD_INPUT = 2
"""Exit code of a command given input it cannot use (a malformed file, an unknown name, a bad option)."""


class TcpaFmiError(Exception):
    """Root of the tcpa-fmi errors; ``exit_code`` is what ``tcpa-fmi`` exits with when one reaches it.

    The message names what is wrong (the file, the field and the value, where there are such).
    """

    exit_code: int = EXIT_BAD_INPUT



class ParameterError(TcpaFmiError, ValueError):
    """A model or controller parameter is outside its valid range.

    Parameters
    ----------
    problems : list of str
        One message per invalid parameter, each naming the parameter and its value.
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


class PresetError(TcpaFmiError, ValueError):
    """A preset file is missing, malformed, or lacks a requested table or value."""
