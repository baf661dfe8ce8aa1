"""System identification (N4SID on u = v^2), fit ratio and frequency response analysis (thesis chapter 2).

Modules: :mod:`.data` (pulse-response CSV records, :class:`~.data.IdentificationDataError`),
:mod:`.fit` (fit ratio, exact ZOH simulation), :mod:`.n4sid` (N4SID + ZOH d2c +
output-error refinement, with a fallback when there is no ZOH equivalent),
:mod:`.srivc` (direct continuous-time estimate by refined instrumental variables),
:mod:`.fra` (correlation frequency response analysis),
:mod:`.preset_file` (identified model -> preset TOML, atomic).
"""
