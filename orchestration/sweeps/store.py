"""The sweep folder while a sweep runs: its configuration and one file per completed batch.

``DIR/<scenario>-sweep/sweep.json`` records what the sweep is (scenario,
``--vary``, samples, seed, cases, batch size, FMU hashes);
``parts/batch-NNNNN.json`` holds the rows of one completed batch, written
atomically as the batch arrives.  An interrupted sweep therefore keeps every
batch it completed, and ``--resume`` runs only the missing ones, after checking
that it is the same sweep.
"""

from __future__ import annotations

import json
import logging
import math
import shutil
from pathlib import Path
from typing import Any

from tcpa_fmi.orchestration.results import write_json
from tcpa_fmi.orchestration.sweeps.sampling import SweepOptionError

logger = logging.getLogger(__name__)

CONFIG = "sweep.json"
PARTS = "parts"


class SweepStore:
    """Configuration and completed batches of the sweep in ``folder``."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.parts = self.folder / PARTS

    def start(self, config: dict[str, Any], resume: bool) -> dict[int, list[dict[str, Any]]]:
        """Begin or resume the sweep described by ``config``; return the completed batches by index.

        Without ``resume`` any previous batches in the folder are removed.  With
        ``resume`` the folder's ``sweep.json`` must describe the same sweep.

        Raises
        ------
        SweepOptionError
            ``--resume`` of a folder holding a different sweep (names the fields that differ).
        """
        config = json.loads(json.dumps(config))
        path = self.folder / CONFIG
        if resume and path.is_file():
            previous = json.loads(path.read_text(encoding="utf-8"))
            differ = [f"{key} was {previous.get(key)!r}, now {config[key]!r}" for key in config
                      if previous.get(key) != config[key]]
            if differ:
                raise SweepOptionError("--resume", str(self.folder),
                                       f"holds a different sweep: {'; '.join(differ)} (run without --resume "
                                       "to start over)")
            return self.completed()
        if resume:
            logger.info("%s: no sweep to resume, starting one", self.folder)
        shutil.rmtree(self.parts, ignore_errors=True)
        write_json(path, config)
        return {}

    def previous_batch_size(self) -> int | None:
        """The batch size recorded in the folder's ``sweep.json``, if it holds one (what ``--resume`` keeps)."""
        try:
            size = json.loads((self.folder / CONFIG).read_text(encoding="utf-8")).get("batch_size")
        except (OSError, json.JSONDecodeError, AttributeError):
            return None
        return size if isinstance(size, int) and not isinstance(size, bool) and size >= 1 else None

    def completed(self) -> dict[int, list[dict[str, Any]]]:
        """Rows of every completed batch, by batch index (NaN metrics restored from JSON null)."""
        done = {}
        for path in sorted(self.parts.glob("batch-*.json")):
            try:
                part = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, json.JSONDecodeError) as exc:  # not written by this module: run it again
                logger.warning("%s: unreadable (%s), its batch runs again", path, exc)
                continue
            for row in part["rows"]:
                row["metrics"] = {k: math.nan if v is None else v for k, v in row["metrics"].items()}
                row["values"] = {k: math.nan if v is None else v for k, v in row["values"].items()}
            done[int(part["batch"])] = part["rows"]
        return done

    def write_batch(self, index: int, rows: list[dict[str, Any]]) -> None:
        """Write one completed batch atomically."""
        write_json(self.parts / f"batch-{index:05d}.json", {"batch": index, "rows": rows})
