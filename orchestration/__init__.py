"""The orchestration layer of tcpa-fmi: scenarios, master, results, figures, report, sweeps, design, CLI.

Its commands as Python functions are :mod:`tcpa_fmi.orchestration.api`, re-exported lazily as
``tcpa_fmi.run``, ``tcpa_fmi.sweep``, ... (see :mod:`tcpa_fmi`).  The implementations live in
subpackages named apart from these functions (:mod:`~tcpa_fmi.orchestration.sweeps`,
:mod:`~tcpa_fmi.orchestration.controller_design`), so importing them never replaces a function.
"""
