"""Reproducible FMU files: the same sources give the same bytes.

Two things in an FMU would otherwise change from one build to the next:

- the zip container: entry order, timestamps and permissions come from the
  staging folder; :func:`write_zip` writes the entries sorted by name, each
  with the fixed :data:`ZIP_DATE_TIME` (or the date of ``SOURCE_DATE_EPOCH``),
  regular-file permissions 0644 and deflate level 9;
- ``generationDateAndTime`` of modelDescription.xml: :func:`generation_date`
  gives the date of ``SOURCE_DATE_EPOCH`` (the convention of
  https://reproducible-builds.org/specs/source-date-epoch/) and ``None``
  without it, and the attribute is then left out (it is optional in FMI 2.0
  and 3.0).

The binaries themselves are made reproducible by the compiler flags of
:mod:`tcpa_fmi.fmu.native_build` (no debug information, which holds the
temporary build paths; a fixed Mach-O install name).
"""

from __future__ import annotations

import hashlib
import os
import re
import time
import uuid
import zipfile
from pathlib import Path
from tcpa_fmi.errors import TcpaFmiError

SOURCE_DATE_EPOCH = "SOURCE_DATE_EPOCH"
"""Environment variable: the build's date as seconds since 1970-01-01 UTC."""
ZIP_DATE_TIME = (1980, 1, 1, 0, 0, 0)
"""Timestamp of every zip entry without ``SOURCE_DATE_EPOCH``: the earliest a zip file can hold."""
FILE_MODE = 0o100644
"""Unix mode of every entry: a regular file, rw-r--r--."""


class SourceDateEpochError(TcpaFmiError, ValueError):
    """``SOURCE_DATE_EPOCH`` is set but is not a non-negative integer number of seconds."""


def source_date_epoch() -> int | None:
    """``SOURCE_DATE_EPOCH`` [s since 1970-01-01 UTC], or None if it is not set (or empty).

    Raises
    ------
    SourceDateEpochError
        If it is set to anything but a non-negative integer.
    """
    text = os.environ.get(SOURCE_DATE_EPOCH, "").strip()
    if not text:
        return None
    if not text.isdigit():
        raise SourceDateEpochError(f"environment variable {SOURCE_DATE_EPOCH} = {text!r}: must be a non-negative "
                                   f"integer number of seconds since 1970-01-01 UTC")
    return int(text)


def generation_date() -> str | None:
    """``generationDateAndTime`` (``YYYY-MM-DDThh:mm:ssZ``) of ``SOURCE_DATE_EPOCH``, None without it."""
    epoch = source_date_epoch()
    return None if epoch is None else time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(epoch))


def generation_date_attribute() -> dict[str, str]:
    """``{"generationDateAndTime": ...}`` of :func:`generation_date`, or ``{}`` (the attribute left out)."""
    date = generation_date()
    return {} if date is None else {"generationDateAndTime": date}


def zip_date_time() -> tuple[int, int, int, int, int, int]:
    """Timestamp of the zip entries: ``SOURCE_DATE_EPOCH`` (not before 1980, zip's first year) or 1980-01-01."""
    epoch = source_date_epoch()
    if epoch is None:
        return ZIP_DATE_TIME
    return max(ZIP_DATE_TIME, tuple(time.gmtime(epoch)[:6]))


def write_zip(entries: dict[str, bytes], target: Path) -> None:
    """Write ``entries`` (archive name -> content) into the zip file ``target``, reproducibly.

    Sorted by name, every entry deflated at level 9 with :func:`zip_date_time` and :data:`FILE_MODE`.
    """
    date_time = zip_date_time()
    with zipfile.ZipFile(target, "w") as zf:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=date_time)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = FILE_MODE << 16
            info.create_system = 3  # Unix, so that external_attr is read as a mode everywhere
            zf.writestr(info, entries[name], compresslevel=9)


def folder_entries(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder``, by its path relative to it (``/``-separated)."""
    return {path.relative_to(folder).as_posix(): path.read_bytes()
            for path in sorted(Path(folder).rglob("*")) if path.is_file()}


_GUID = re.compile(rb'\bguid="[^"]*"')
_DATE = re.compile(rb'\s+generationDateAndTime="[^"]*"')


def settle_model_description(description: bytes, others: dict[str, bytes]) -> bytes:
    """A pythonfmu model description made reproducible: its ``uuid1()`` GUID and build time replaced.

    The GUID becomes a name-based UUID of everything else in the FMU (``others``: archive name -> content)
    and of the description without its GUID and date, so it changes whenever any of them does;
    ``generationDateAndTime`` becomes :func:`generation_date` (left out without ``SOURCE_DATE_EPOCH``).
    pythonfmu's binary does not check the GUID an importer passes, so the description is the only place
    it lives.
    """
    date = generation_date()
    plain = _DATE.sub(b"", _GUID.sub(b'guid=""', description, count=1), count=1)
    digest = hashlib.sha256(plain)
    for name in sorted(others):
        digest.update(name.encode() + b"\0" + hashlib.sha256(others[name]).digest())
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "tcpa-fmi:python:" + digest.hexdigest())) + "}"
    settled = _GUID.sub(f'guid="{guid}"'.encode(), description, count=1)
    replacement = b"" if date is None else f' generationDateAndTime="{date}"'.encode()
    return _DATE.sub(replacement, settled, count=1)
