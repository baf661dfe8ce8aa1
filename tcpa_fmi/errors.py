"""Exception classes shared by the models, the FMU bridge and the presets."""


class ParameterError(ValueError):
    """A model or controller parameter is outside its valid range.

    Parameters
    ----------
    problems : list of str
        One message per invalid parameter, each naming the parameter and its value.
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


class PresetError(ValueError):
    """A preset file is missing, malformed, or lacks a requested table or value."""
