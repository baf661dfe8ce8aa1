"""Where the FMU sources, the built FMUs and the results live by default."""

from __future__ import annotations

from pathlib import Path

import orchestration

REPO = Path(orchestration.__file__).resolve().parents[1]
FMU_SOURCES = REPO / "fmus"
FMU_BUILD = FMU_SOURCES / "build"
RESULTS = Path("results")
