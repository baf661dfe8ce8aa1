"""Write an identified plant as a preset TOML file (format of ``tcpa_fmi/presets/*.toml``).

The ``[plant]`` table holds ``order``, ``a0..a2``, ``b0..b2``, ``y0``, ``fit_pct``,
``data`` (the source record) and ``method`` (the identification path taken, its
source saying why when N4SID was not usable), each as ``{ value = ..., source = "..." }``, so the
file loads with ``tcpa_fmi.presets.load_preset(path, "plant")``.  The file is
written atomically and its literals are those of :mod:`tcpa_fmi.files`, so an
interrupted write never leaves a half-written preset.
"""

from __future__ import annotations

import json
from pathlib import Path

from tcpa_fmi.files import toml_value, write_atomic
from tcpa_fmi.models.hammerstein import HammersteinParams


def _entry(value, source: str) -> str:
    return f"{{ value = {toml_value(value)}, source = {json.dumps(source)} }}"


def preset_text(params: HammersteinParams, fit_pct: float, data: str, method: str = "N4SID + ZOH d2c",
                method_note: str | None = None) -> str:
    """TOML text of a preset with one ``[plant]`` table for ``params`` (arguments as :func:`write_plant_preset`)."""
    params = params.validated()
    n = params.order
    ident = f"identified from {data} ({method}, order {n})"
    lines = [
        f"# Plant identified by tcpa_fmi.identification from {data}.",
        f"# G(s) = ({' + '.join(f'{float(b)!r} s^{n - 1 - i}' for i, b in enumerate(params.numerator))}) / "
        f"(s^{n} + ...), fit {fit_pct:.2f} %.",
        "",
        "[plant]",
        f"order = {_entry(int(n), ident)}",
    ]
    for k, name in enumerate(("a0", "a1", "a2")):
        src = ident if k < n else f"unused for order {n}"
        lines.append(f"{name} = {_entry(float(getattr(params, name)) if k < n else 0.0, src)}")
    for k, name in enumerate(("b0", "b1", "b2")):
        src = ident if k < n else f"unused for order {n}"
        lines.append(f"{name} = {_entry(float(getattr(params, name)) if k < n else 0.0, src)}")
    lines.append(f"y0 = {_entry(float(params.y0), 'actuator starts at rest')}")
    lines.append(f"fit_pct = {_entry(float(fit_pct), 'fit ratio 100 (1 - |y - y_hat| / |y - mean y|) on ' + data)}")
    lines.append(f"data = {_entry(str(data), 'record the model was identified from')}")
    lines.append(f"method = {_entry(str(method), method_note or 'identification path of tcpa_fmi.identification')}")
    return "\n".join(lines) + "\n"


def write_plant_preset(path: str | Path, params: HammersteinParams, fit_pct: float, data: str | Path,
                       method: str = "N4SID + ZOH d2c", method_note: str | None = None) -> Path:
    """Write ``params`` as a preset TOML file at ``path``, atomically.

    Parameters
    ----------
    path : str or Path
        Target ``.toml`` file; its folder must exist.
    params : HammersteinParams
        Identified model.
    fit_pct : float
        Its fit ratio [%].
    data : str or Path
        The record it was identified from (stored as ``data``).
    method : str
        Identification method (``Identification.method``), stored as ``method``
        and in the sources.
    method_note : str, optional
        Why this method was used (``Identification.n4sid_problem``), stored as
        the source of ``method``.

    Returns
    -------
    Path
        The written file.
    """
    path = Path(path)
    return write_atomic(path, preset_text(params, fit_pct, str(data), method, method_note))
