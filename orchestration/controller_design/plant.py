"""The plant a design is made for: a preset name or a ``.toml`` written by ``tcpa-fmi identify``.

Two table formats are read:

- ``[plant]`` (``TcpaPlant``: SPEC 1.1, ``tcpa-fmi identify``): ``order`` n in 1..3,
  ``a0..a2``, ``b0..b2`` (b1, b2 default to 0), G(s) = (b_{n-1} s^{n-1} + ... + b0)/(s^n + a_{n-1} s^{n-1} + ... + a0),
  input u = v^2 [V^2], output y [%]; optional ``noise_sigma`` [%] (the measurement noise
  the DOB's Q filter respects);
- ``[pid2dof]`` (the antagonistic pair's voltage model of preset ``ch4_2``, SPEC 2.6):
  ``b0``, ``a1``, ``a0``, G_OL(s) = b0/(s^2 + a1 s + a0), input u [V] in [-10, 10];
  for ``pid2dof`` a preset without it but with ``[force]`` and ``[mechanics]``
  (the pair's FMUs, as ``ch4_2_bench``) gives G_OL composed from them
  (:func:`tcpa_fmi.synthesis.pair.element_model`: G_VY b0_fy,m/(b0_fy elements) when
  the two G_FY cancel, else the method refuses the fourth-order model).

A missing table or parameter, or a value that is not a finite number, raises
:class:`~tcpa_fmi.errors.PresetError` naming the file, the field and the value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tcpa_fmi.errors import PresetError
from tcpa_fmi.presets import read_preset

THESIS_BENCH = {"ch3_2": "lab_ch3_2", "ch3_3_standing": "lab_ch3_3", "ch3_4": "lab_ch3_4"}
"""Thesis plant preset -> the virtual bench preset near it (SPEC 1.2)."""
PAIR_BENCH = {"ch4_2": "ch4_2_bench"}
"""Thesis antagonistic-pair preset -> its virtual bench (``[force]``, ``[mechanics]``; ``ch4_2_2dof``)."""


@dataclass(frozen=True)
class DesignPlant:
    """A plant model to design for.

    Attributes
    ----------
    source : str
        The preset name or file it was read from.
    table : str
        ``"plant"``, ``"pid2dof"`` or ``"pair"`` (composed from ``[force]`` and ``[mechanics]``).
    num, den : tuple of float
        G(s), descending powers of s, den monic.
    values : dict
        The table's parameters as read (written into ``[design]`` and compared by the mismatch warning).
    noise_sigma : float
        Measurement noise [%] recorded in the preset, 0 if none.
    """

    source: str
    table: str
    num: tuple[float, ...]
    den: tuple[float, ...]
    values: dict[str, Any] = field(default_factory=dict)
    noise_sigma: float = 0.0

    @property
    def order(self) -> int:
        """Order of the denominator."""
        return len(self.den) - 1

    @property
    def bench(self) -> str | None:
        """The virtual-bench preset matching a thesis plant, else None."""
        return THESIS_BENCH.get(self.source)


def _number(label: str, table: str, values: dict, key: str) -> float:
    if key not in values:
        raise PresetError(f"{label}: [{table}].{key} is missing (needed by the design)")
    value = values[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise PresetError(f"{label}: [{table}].{key} = {value!r} must be a finite number")
    return float(value)


def _values(data: dict, label: str, table: str) -> dict[str, Any]:
    return {k: (v["value"] if isinstance(v, dict) and "value" in v else v) for k, v in data[table].items()}


def load_plant(name_or_path: str | Path, kind: str) -> DesignPlant:
    """Read the model a controller of ``kind`` is designed on.

    Parameters
    ----------
    name_or_path : str or Path
        Shipped preset name or preset ``.toml`` path.
    kind : str
        Controller kind; ``"pid2dof"`` reads ``[pid2dof]`` (or a second-order ``[plant]``), the others ``[plant]``.

    Raises
    ------
    PresetError
        If the file, the table or a parameter is missing or malformed.
    """
    label, data = read_preset(name_or_path)
    source = str(name_or_path)
    if kind == "pid2dof" and isinstance(data.get("pid2dof"), dict):
        values = _values(data, label, "pid2dof")
        b0, a1, a0 = (_number(label, "pid2dof", values, k) for k in ("b0", "a1", "a0"))
        return DesignPlant(source, "pid2dof", (b0,), (1.0, a1, a0),
                           {k: values[k] for k in ("b0", "a1", "a0")})
    if kind == "pid2dof" and isinstance(data.get("force"), dict) and isinstance(data.get("mechanics"), dict):
        return _pair_plant(label, source, data)
    if not isinstance(data.get("plant"), dict):
        tables = ", ".join(sorted(k for k, v in data.items() if isinstance(v, dict))) or "none"
        wanted = "[pid2dof] or [plant]" if kind == "pid2dof" else "[plant]"
        raise PresetError(f"{label}: no table {wanted} (has: {tables})")
    values = _values(data, label, "plant")
    order = values.get("order")
    if isinstance(order, bool) or not isinstance(order, (int, float)) or order not in (1, 2, 3):
        raise PresetError(f"{label}: [plant].order = {order!r} must be 1, 2 or 3")
    n = int(order)
    a = [_number(label, "plant", values, f"a{i}") for i in range(n)]
    b = [_number(label, "plant", values, f"b{i}") if i == 0 or f"b{i}" in values else 0.0 for i in range(n)]
    while len(b) > 1 and b[-1] == 0.0:
        b.pop()
    if not any(b):
        raise PresetError(f"{label}: [plant].b0 = 0.0: the model has no input")
    sigma = values.get("noise_sigma", 0.0)
    if isinstance(sigma, bool) or not isinstance(sigma, (int, float)) or not sigma >= 0:
        raise PresetError(f"{label}: [plant].noise_sigma = {sigma!r} must be a number >= 0")
    kept = {"order": n, **{f"a{i}": a[i] for i in range(n)},
            **{f"b{i}": float(values.get(f"b{i}", 0.0)) for i in range(n)}}
    return DesignPlant(source, "plant", tuple(reversed(b)), (1.0, *reversed(a)), kept, float(sigma))


def _pair_plant(label: str, source: str, data: dict) -> DesignPlant:
    """The voltage model of the pair in ``[force]`` and ``[mechanics]`` (see the module docstring)."""
    from tcpa_fmi.synthesis.pair import FORCE_KEYS, MECHANICS_KEYS, element_model

    force, mechanics = _values(data, label, "force"), _values(data, label, "mechanics")
    f = {k: _number(label, "force", force, k) for k in FORCE_KEYS}
    m = {k: _number(label, "mechanics", mechanics, k) for k in MECHANICS_KEYS}
    elements = mechanics.get("elements", 2)
    if elements not in (1, 2) or isinstance(elements, bool):
        raise PresetError(f"{label}: [mechanics].elements = {elements!r} must be 1 or 2")
    model = element_model(f, m, int(elements))
    if not model.second_order:
        raise PresetError(f"{label}: [force] G_FY (a1_fy = {f['a1_fy']!r}, a0_fy = {f['a0_fy']!r}) is not the "
                          f"[mechanics] one (a1_fy = {m['a1_fy']!r}, a0_fy = {m['a0_fy']!r}): the pair's voltage "
                          f"model {model.text()} is of order {len(model.den) - 1}; pid2dof needs b0/(s^2 + a1 s + a0) "
                          "(give it as [pid2dof] b0, a1, a0)")
    return DesignPlant(source, "pair", model.num, model.den, model.coefficients())
