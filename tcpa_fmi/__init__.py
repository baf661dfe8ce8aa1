"""tcpa-fmi: twisted and coiled polymer actuator models and controllers.

The subpackages hold plain-Python mathematics (``models``, ``controllers``,
``signals``, ``metrics``) that the FMU slaves in ``fmus/`` call, so the FMUs,
the tests and any in-process run share one implementation.  This module
imports nothing heavy: it is bundled inside every FMU.
"""

__version__ = "0.1.0"
