"""One case of a scenario as a single co-simulation FMU: the *loop FMU* (``tcpa-fmi export-fmu``).

The loop FMU contains the case's component FMUs (extracted under
``resources/<Fmu>/``) and, as its binary, a small C co-simulation master with
its plan compiled in (:mod:`tcpa_fmi.orchestration.plan`: connections,
parameter values, events, as the C data of ``loop_plan.c``, generated for the
export): ``loop.c``, a model on the hooks of
``fmus/runtime`` (which gives it the FMI 2.0 and FMI 3.0 faces of the native
FMUs), loads the component FMUs with dlopen / LoadLibrary and runs the
communication step of :class:`tcpa_fmi.orchestration.master.Master` with the same C,
``orchestration/core/cosim.c``: events due, state-only outputs, then inputs and
feedthrough outputs per component in signal-flow order, then ``DoStep(t_k, h)``
of every component, with t_k = t0 + k h from the step count.  Its outputs are the scenario's
recorded signals (``component.variable``, the columns of the CSV ``tcpa-fmi run``
writes) and its results are those of ``tcpa-fmi run`` bit for bit; the
scenario's timed events are carried (set at their communication points inside
the FMU).  FMI 2.0 loop FMUs contain FMI 2.0 components, FMI 3.0 loop FMUs FMI
3.0 components (``fmus/build/fmi3``).

Why not FMPy's container FMU?  FMPy 0.3.32 ships one (``fmpy.container_fmu``:
a prebuilt binary, written in Rust, configured by ``resources/container.json``).
Its source (``container-fmu/src/lib.rs``, read, not measured) supports FMI 2.0
and 3.0 components and couples in a fixed step: ``DoStep`` of every component
(Jacobi), then its connections in the listed order, each a get from the source
and a set on the target.  Listed in signal-flow order, that would
be the master's Gauss-Seidel resolution of the feedthrough at the
communication point.  But it cannot carry scenario events (ch3_3_dob switches
the plant at 45 s), it resolves the connections at t0 in initialisation mode
rather than after it, and an input set on the container goes straight to its
component without being propagated downstream before the next ``DoStep`` (the
plant would step with a controller output computed from the previous
reference: one step of delay on the feedthrough path).  So the loop is our
own, one more model of ``fmus/runtime``.

Modules: :mod:`tcpa_fmi.orchestration.plan` (the master's calls as data, ``--input``
and the components it leaves out), :mod:`~.plan_source` (the plan as C data),
:mod:`~.build` (the variable table, from which :mod:`tcpa_fmi.fmu.fmi2` and
:mod:`tcpa_fmi.fmu.fmi3` write the model descriptions as for the native FMUs;
zig cc, cached per source), :mod:`~.export` (the zip).
"""

from tcpa_fmi.orchestration.export_fmu.export import ExportedFmu, export_fmu, find_case, model_identifier
from tcpa_fmi.orchestration.plan import ExportOptionError, LoopPlan, make_plan

__all__ = ["ExportOptionError", "ExportedFmu", "LoopPlan", "export_fmu", "find_case", "make_plan", "model_identifier"]
