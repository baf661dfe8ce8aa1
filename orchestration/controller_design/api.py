"""``design(...)``: plant -> method's design -> (tuning) -> verification -> outputs."""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from tcpa_fmi.orchestration.controller_design.methods import FMU_OF, TUNED, ControllerDesign, Targets, design_controller
from tcpa_fmi.orchestration.controller_design.outputs import plain_json, preset_text, write_atomic
from tcpa_fmi.orchestration.controller_design.plant import load_plant
from tcpa_fmi.orchestration.controller_design.verification import Verification, default_amplitudes, stop_time_for, verify
from tcpa_fmi.errors import EXIT_FAILED, TcpaFmiError
from tcpa_fmi.presets import preset_sources

logger = logging.getLogger(__name__)


class InfeasibleTargetError(TcpaFmiError, RuntimeError):
    """A target the design (and the tuner, if asked) cannot meet; nothing is written.

    Attributes
    ----------
    failed : list of TargetCheck
        The targets not met, with the best value reached.
    """

    exit_code = EXIT_FAILED

    def __init__(self, failed, result: "DesignResult"):
        self.failed, self.result = list(failed), result
        text = "; ".join(getattr(c, "text", None) or f"target {c.name} <= {c.target:g} not met: best reached "
                         f"{c.measured:.4g}" + (f" ({c.note})" if c.note else "") for c in failed)
        super().__init__(f"{text}; nothing written (--best-effort, best_effort=True, writes the best design)")


@dataclass(frozen=True)
class DesignResult:
    """What :func:`design` returns.

    Attributes
    ----------
    design : ControllerDesign
        The final design (tuned if ``tune``).
    verification : Verification
        Its margins, per-amplitude figures of merit and target checks.
    amplitudes : tuple of float
        Step heights [%] verified.
    initial : ControllerDesign
        The method's design before tuning.
    initial_verification : Verification
    tuning : dict, optional
        Tuner report (evaluations, evaluations/s, optimizer message, robust statistics).
    """

    design: ControllerDesign
    verification: Verification
    amplitudes: tuple[float, ...]
    initial: ControllerDesign
    initial_verification: Verification
    tuning: dict[str, Any] | None = None
    files: list[Path] = field(default_factory=list)
    """What was written (:func:`tcpa_fmi.orchestration.api.design` with ``out`` or ``report``)."""

    @property
    def failed(self) -> list:
        """The targets not met: the verification's, then those of the robust validation
        (:class:`RobustCheck`)."""
        robust = (self.tuning or {}).get("robust")
        return list(self.verification.failed) + (robust_checks(robust) if robust else [])

    @property
    def gains(self) -> dict[str, Any]:
        """The designed parameters of the controller table."""
        return dict(self.design.params)

    def as_dict(self) -> dict[str, Any]:
        out = {"kind": self.design.kind, "fmu": self.design.fmu, "plant": self.design.plant.source,
               "method": self.design.method, "details": self.design.details, "parameters": self.design.params,
               "targets": self.design.targets.given(), "amplitudes": list(self.amplitudes),
               "verification": self.verification.as_dict()}
        if self.tuning is not None:
            out["tuning"] = self.tuning
            out["before_tuning"] = {"parameters": self.initial.params,
                                    "verification": self.initial_verification.as_dict()}
        return plain_json(out)


@dataclass(frozen=True)
class RobustCheck:
    """A target whose validated pass rate is too low to trust: its Clopper-Pearson lower bound over the
    validation draw below the pass rate asked for.

    Attributes
    ----------
    name : str
        Target (``overshoot_pct``, ``ms``, ``max_ks``, ``stable``, ``settling_time_2pct_s``).
    target : float
        The pass rate asked for (``--pass-rate``).
    measured : float
        The lower bound reached.
    text : str
        The message: target, bound, counts and the worst plant with its metric.
    """

    name: str
    target: float
    measured: float
    text: str
    note: str = ""
    passed: bool = False


def robust_checks(robust: dict[str, Any]) -> list[RobustCheck]:
    """The targets of a robust validation (:func:`~tcpa_fmi.orchestration.controller_design.tuning.validate_robust`)
    that fail its pass rate."""
    out = []
    for name in robust["failed"]:
        t = robust["targets"][name]
        plant = ", ".join(f"{k} = {v:.6g}" for k, v in t["worst_plant"].items())
        what = "largest |closed-loop pole|" if name == "stable" else name
        out.append(RobustCheck(name, robust["pass_rate"], t["lower_bound"],
                               f"target {name} (<= {t['bound']:g}) robust pass rate {t['passed']}/{t['count']}: lower "
                               f"bound {t['lower_bound']:.4f} < {robust['pass_rate']:g} (Clopper-Pearson at "
                               f"{robust['confidence']:g}); worst plant {plant}: {what} {t['worst']:.4g}"))
    return out


def check_design_options(tune: bool, robust: tuple[str, ...], samples: int, max_evaluations: int | None,
                         validate: int = 1000, confidence: float = 0.95, pass_rate: float = 0.95) -> None:
    """Check the tuning options of :func:`design` fit together, before any work.

    Raises
    ------
    ScenarioError
        ``robust`` (``--robust``) or ``max_evaluations`` (``--max-evaluations``) without ``tune``
        (``--tune``); ``samples`` (``--samples``) < 2; ``max_evaluations`` < 2; ``validate``
        (``--validate``) < 1; ``confidence`` or ``pass_rate`` outside (0, 1).  The message names the
        command-line option and the value.
    """
    from tcpa_fmi.orchestration.errors import ScenarioError

    if robust and not tune:
        raise ScenarioError("--robust", "--robust", list(robust), "needs --tune")
    if max_evaluations is not None and not tune:
        raise ScenarioError("--max-evaluations", "--max-evaluations", max_evaluations, "needs --tune")
    if max_evaluations is not None and max_evaluations < 2:
        raise ScenarioError("--max-evaluations", "--max-evaluations", max_evaluations, "must be >= 2")
    if samples < 2:
        raise ScenarioError("--samples", "--samples", samples, "must be >= 2")
    if validate < 1:
        raise ScenarioError("--validate", "--validate", validate, "must be >= 1")
    if not 0.0 < confidence < 1.0:
        raise ScenarioError("--confidence", "--confidence", confidence, "must lie in (0, 1)")
    if not 0.0 < pass_rate < 1.0:
        raise ScenarioError("--pass-rate", "--pass-rate", pass_rate, "must lie in (0, 1)")


def design(plant: str | Path, controller: str, targets: Targets | None = None,
           amplitudes: tuple[float, ...] | None = None, fmu_dir: Path | None = None, tune: bool = False,
           robust: tuple[str, ...] = (), samples: int = 16, percentile: float | None = None,
           scheduler: str | None = None, workers: int | None = None, seed: int = 1,
           best_effort: bool = False, bench: bool = True, on_progress=None,
           max_evaluations: int | None = None, corners: bool = True, validate: int = 1000,
           confidence: float = 0.95, pass_rate: float = 0.95) -> DesignResult:
    """Design, optionally tune, and verify a controller for ``plant``.

    Parameters
    ----------
    plant : str or Path
        Preset name or ``.toml`` written by ``tcpa-fmi identify`` (``[plant]``; ``[pid2dof]`` for pid2dof).
    controller : {"pi", "pi-aw", "dob", "imc", "pid2dof"}
    targets : Targets, optional
        Targets (:class:`~tcpa_fmi.orchestration.controller_design.methods.Targets`).
    amplitudes : tuple of float, optional
        Step heights [%] (default: :func:`~tcpa_fmi.orchestration.controller_design.verification.default_amplitudes`).
    fmu_dir : Path, optional
        Native FMUs (default: :func:`tcpa_fmi.locations.default_fmu_dir`, ``fmus/build`` in a checkout).
    tune : bool
        Minimise the summed ITAE on the FMU co-simulation under the constraints
        (:mod:`~tcpa_fmi.orchestration.controller_design.tuning`).
    robust : tuple of str
        ``plant.a0=pct:20``-style distributions (as ``tcpa-fmi sweep --vary``): tune the worst case
        (or ``percentile``) over ``samples`` plants (and, with ``corners``, the corners of the parameter
        box), evaluated on Dask (``scheduler`` or a LocalCluster of ``workers``), then validate on a fresh
        draw of ``validate`` plants (seed + 1): every target's pass rate, its one-sided Clopper-Pearson
        lower bound at ``confidence`` and the worst plant; a bound below ``pass_rate`` fails the design.
    best_effort : bool
        Return a design that misses targets (marked failed) instead of raising.
    bench : bool
        Also verify on the virtual bench when the plant is a thesis preset.
    on_progress : callable, optional
        Called with (evaluations, best ITAE) during tuning.
    max_evaluations : int, optional
        The tuner's budget (default :data:`~tcpa_fmi.orchestration.controller_design.tuning.MAX_EVALUATIONS`).

    Returns
    -------
    DesignResult
        Gains, margins and the verification table.

    Raises
    ------
    PresetError, ParameterError
        Unusable plant or malformed targets (the CLI exits 2).
    ScenarioError
        ``robust`` or ``max_evaluations`` without ``tune``, ``samples`` < 2, ``max_evaluations`` < 2
        (:func:`check_design_options`).
    InfeasibleTargetError
        A target is not met, or (robust) a target's validated lower bound is below ``pass_rate``, and
        ``best_effort`` is false (the CLI exits 1).
    """
    from tcpa_fmi.locations import default_fmu_dir

    check_design_options(tune, robust, samples, max_evaluations, validate, confidence, pass_rate)
    targets = targets or Targets()
    fmu_dir = Path(fmu_dir) if fmu_dir is not None else default_fmu_dir()
    model = load_plant(plant, controller)
    first = design_controller(controller, model, targets, amplitudes or (1.0, 2.0, 3.0, 4.0, 5.0, 6.0))
    amplitudes = tuple(amplitudes) if amplitudes else default_amplitudes(first)
    if amplitudes != (1.0, 2.0, 3.0, 4.0, 5.0, 6.0) and controller == "imc" and targets.lam is None \
            and targets.rise_time is None:
        first = design_controller(controller, model, targets, amplitudes)
    initial_verification = verify(first, amplitudes, fmu_dir, bench=bench)
    final, verification, tuning = first, initial_verification, None
    if tune:
        from tcpa_fmi.orchestration.controller_design.tuning import tune_design

        max_ks = targets.max_ks if targets.max_ks is not None else 2.0 * initial_verification.margins.max_ks
        max_ms = targets.max_ms if targets.max_ms is not None else 2.0
        tuned_targets = replace(targets, max_ks=max_ks, max_ms=max_ms)
        first = replace(first, targets=tuned_targets)
        initial_verification = replace(initial_verification,
                                       checks=verify_checks(first, initial_verification))
        final, tuning = tune_design(first, amplitudes, fmu_dir, stop_time_for(targets), robust=robust,
                                    samples=samples, percentile=percentile, scheduler=scheduler, workers=workers,
                                    seed=seed, on_progress=on_progress,
                                    max_evaluations=max_evaluations, corners=corners, validate=validate,
                                    confidence=confidence, pass_rate=pass_rate)
        final = refresh_details(final)
        verification = verify(final, amplitudes, fmu_dir, bench=bench)
    result = DesignResult(final, verification, amplitudes, first, initial_verification, tuning)
    failed = result.failed
    if failed and not best_effort:
        raise InfeasibleTargetError(failed, result)
    return result


def refresh_details(design: ControllerDesign) -> ControllerDesign:
    """``design`` with the derived details (placed poles, the FMU's PID gains) recomputed from its parameters."""
    from tcpa_fmi.synthesis import pole_placement
    from tcpa_fmi.synthesis.pi_placement import PiGains, poles_from_gains

    details = dict(design.details)
    p = design.params
    if "first_order_a" in details and "Kp" in p:
        poles = poles_from_gains(details["first_order_a"], details["first_order_b"], PiGains(p["Kp"], p["Ki"]))
        details["poles"] = [[z.real, z.imag] for z in poles]
    if design.kind == "pid2dof":
        poles = [complex(p[f"p{i}_re"], p[f"p{i}_im"]) for i in (1, 2, 3)]
        g = pole_placement.pid_gains(pole_placement.OpenLoopModel(p["b0"], p["a1"], p["a0"]), poles)
        details.update(Kp=g.Kp, Ki=g.Ki, Kd=g.Kd, poles=[[z.real, z.imag] for z in poles])
    return replace(design, details=details)


def verify_checks(design: ControllerDesign, verification: Verification):
    """The target checks of ``verification`` redone for ``design``'s targets."""
    from tcpa_fmi.orchestration.controller_design.verification import check_targets

    return check_targets(design.targets, verification.margins, verification.rows)


DESIGNED = {"pi": ("Kp", "Ki", "anti_windup"), "pi-aw": ("Kp", "Ki", "anti_windup"),
            "dob": ("a", "b", "Tc", "Kp", "Ki", "observer"), "imc": ("lambda", "a0", "a1", "a2", "b0"),
            "pid2dof": ("b0", "a1", "a0", "p1_re", "p1_im", "p2_re", "p2_im", "p3_re", "p3_im", "Ts_r", "Tf")}
"""Parameters the method sets, per kind (the others come from the thesis preset)."""


def _sources(result: DesignResult) -> dict[str, str]:
    d = result.design
    _, table, preset = FMU_OF[d.kind]
    thesis = preset_sources(preset, table)
    tuned = "; then tuned by --tune (summed ITAE minimised on the FMU co-simulation)" if result.tuning else ""
    def source(key: str) -> str:
        if key in ("anti_windup", "observer"):
            return f"tcpa-fmi design --controller {d.kind}"
        if key in DESIGNED[d.kind]:
            return f"tcpa-fmi design: see [design].method{tuned if key in TUNED[d.kind] else ''}"
        return f"as preset {preset} [{table}]: {thesis.get(key, '')}"

    return {key: source(key) for key in d.params}


def design_table(result: DesignResult, command: str) -> dict[str, Any]:
    """The ``[design]`` table of the written preset."""
    d = result.design
    table: dict[str, Any] = {"kind": d.kind, "fmu": d.fmu, "method": d.method, "command": command,
                             "plant_source": d.plant.source, "plant_table": d.plant.table,
                             "tuned": result.tuning is not None,
                             "itae_sum": result.verification.itae}
    failed = [c.name if not isinstance(c, RobustCheck) else f"robust {c.name}" for c in result.failed]
    if failed:
        table["failed"] = failed
    targets = d.targets.given()
    if "poles" in targets:
        targets["poles_re"] = [p[0] for p in targets["poles"]]
        targets["poles_im"] = [p[1] for p in targets["poles"]]
        del targets["poles"]
    if targets:
        table["targets"] = targets
    from tcpa_fmi.orchestration.controller_design.plant import PAIR_BENCH

    if d.kind == "pid2dof" and d.plant.source in PAIR_BENCH:  # meant to be tried there: no mismatch warning
        table["benches"] = [PAIR_BENCH[d.plant.source]]
    table["plant"] = dict(d.plant.values)
    robust = (result.tuning or {}).get("robust")
    if robust:
        training = robust["training"]
        validation: dict[str, Any] = {
            "draws": robust["draws"], "statistic": robust["statistic"], "training_seed": training["seed"],
            "training_drawn": training["drawn"], "training_corners": training["corners"],
            "scenario_samples": robust["scenario_samples"], "seed": robust["validation_seed"],
            "samples": robust["validation_samples"], "confidence": robust["confidence"],
            "pass_rate_required": robust["pass_rate"]}
        for name, t in robust["targets"].items():
            validation[name] = {"bound": t["bound"], "passed": t["passed"], "count": t["count"],
                                "pass_rate": t["pass_rate"], "lower_bound": t["lower_bound"], "worst": t["worst"],
                                "worst_plant": t["worst_plant"]}
        table["validation"] = validation
    return table


def markdown(result: DesignResult, command: str) -> str:
    """``design.md``: method, margins, the verification table, targets, before/after tuning."""
    d, v = result.design, result.verification
    m = v.margins
    lines = [f"# Design: {d.kind} ({d.fmu}) for {d.plant.source}", "", f"`{command}`", "", f"Method: {d.method}.", "",
             "## Parameters", "", "| parameter | value |", "|---|---|"]
    lines += [f"| {k} | {_fmt(val)} |" for k, val in d.params.items()]
    lines += ["", "## Margins of the sampled loop", "", "| key | value |", "|---|---|"]
    lines += [f"| {k} | {_fmt(val)} |" for k, val in m.as_dict().items() if k != "closed_loop_poles"]
    lines += [f"| closed_loop_poles | {', '.join(f'{p[0]:.4g}{p[1]:+.4g}j' for p in m.closed_loop_poles)} |"]
    lines += ["", "## Step responses (FMU co-simulation, native loop)", ""] + table_lines(v.rows)
    if v.bench_rows is not None:
        lines += ["", f"## On the virtual bench ({v.bench})", ""] + table_lines(v.bench_rows)
    lines += ["", "## Targets", "", "| target | bound | measured | |", "|---|---|---|---|"]
    lines += [f"| {c.name} | {_fmt(c.target)} | {_fmt(c.measured)} | {'pass' if c.passed else 'FAIL'} |"
              for c in v.checks]
    from tcpa_fmi.orchestration.controller_design.thesis import thesis_claims

    claims = thesis_claims(d)
    if claims:
        lines += ["", "## The thesis's design statements", "", "| thesis | computed | |", "|---|---|---|"]
        lines += [f"| {c.thesis} | {c.measured} | {'agrees' if c.agrees else 'differs'} |" for c in claims]
    if result.tuning is not None:
        t = result.tuning
        lines += ["", "## Tuning", "", f"{t['evaluations']} evaluations in {t['seconds']:.1f} s "
                  f"({t['evaluations_per_s']:.2f}/s), {t['message']}.", "",
                  "| | ITAE sum [% s^2] | max overshoot [%] | Ms | max KS |", "|---|---|---|---|---|",
                  _summary("before", result.initial_verification), _summary("after", v)]
        if "robust" in t:
            lines += ["", "## Robust validation", ""] + validation_lines(t["robust"])
    lines += ["", "Figures: bode.png, sensitivity.png, steps.png."]
    return "\n".join(lines) + "\n"


def validation_lines(robust: dict[str, Any]) -> list[str]:
    """Markdown of a robust validation: the training and validation draws, then one row per target."""
    tr = robust["training"]
    lines = [f"Trained on {tr['drawn']} drawn plants (seed {tr['seed']}) + {tr['corners']} corners of the box "
             f"({', '.join(robust['draws'])}); the scenario approach asks for N >= {robust['scenario_samples']} "
             f"(pass rate {robust['pass_rate']:g}, confidence {robust['confidence']:g}, "
             f"{robust['design_variables']} design variables; an indication, the tuning is not convex).  "
             f"Validated on {robust['validation_samples']} fresh plants (seed {robust['validation_seed']}).", "",
             f"| target | bound | passed | pass rate | lower bound ({robust['confidence']:g}) | worst | worst plant |",
             "|---|---|---|---|---|---|---|"]
    for name, t in robust["targets"].items():
        plant = ", ".join(f"{k} = {v:.5g}" for k, v in t["worst_plant"].items())
        lines.append(f"| {name} | {t['bound']:g} | {t['passed']}/{t['count']} | {100 * t['pass_rate']:.1f} % | "
                     f"{t['lower_bound']:.4f} | {t['worst']:.4g} | {plant} |")
    return lines


def _summary(label: str, v: Verification) -> str:
    over = max(r["overshoot_pct"] for r in v.rows)
    return f"| {label} | {v.itae:.4g} | {over:.3g} | {v.margins.ms:.3f} | {v.margins.max_ks:.4g} |"


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


COLUMNS = ("amplitude", "overshoot_pct", "rise_time_s", "settling_time_2pct_s", "steady_state_error",
           "saturation_time_s", "itae")


def table_lines(rows: list[dict[str, float]]) -> list[str]:
    """Markdown table of the per-amplitude figures of merit."""
    out = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    out += ["| " + " | ".join(f"{r[c]:.4g}" for c in COLUMNS) + " |" for r in rows]
    return out


def write_design(result: DesignResult, out: Path | None, report_dir: Path | None, command: str,
                 fmu_dir: Path | None = None) -> list[Path]:
    """Write the preset (``out``) and, with ``report_dir``, ``design.json``, ``design.md`` and the figures.

    Everything is prepared before the first file is written, and each file is written atomically.
    """
    d = result.design
    header = (f"Controller {d.kind} ({d.fmu}) designed by tcpa-fmi for the plant {d.plant.source}.\n"
              f"{command}\nUse: tcpa-fmi run SCENARIO --preset controller=THIS_FILE (or build/sweep/export-fmu).")
    text = preset_text(d.table, d.params, _sources(result), design_table(result, command), header)
    written = []
    report = None
    if report_dir is not None:
        report = (json.dumps(result.as_dict(), indent=2) + "\n", markdown(result, command))
    if out is not None:
        written.append(write_atomic(Path(out), text))
    if report is not None:
        from tcpa_fmi.orchestration.controller_design.figures import design_figures
        from tcpa_fmi.orchestration.controller_design.simulation import StepEvaluator
        from tcpa_fmi.locations import default_fmu_dir

        report_dir = Path(report_dir)
        written.append(write_atomic(report_dir / "design.json", report[0]))
        written.append(write_atomic(report_dir / "design.md", report[1]))
        with StepEvaluator(d, result.amplitudes, Path(fmu_dir or default_fmu_dir()), stop_time_for(d.targets)) as ev:
            responses = ev.responses(d.params)
        written += design_figures(d, result.verification, responses, report_dir)
    return written
