"""Instructions per controller step on QEMU's emulated Cortex-M boards, and the headroom at 1 ms (an estimate).

Each of the six controllers is deployed (``tcpa-fmi deploy``, its thesis preset) for the Cortex-M7
(``mps2-an500``, double-precision FPU) and the Cortex-M4F (``mps2-an386``, single-precision FPU: doubles in
software), linked with a driver that steps it on its FMU's recorded input trace, and run under
``qemu-system-arm -icount shift=0``: one instruction per nanosecond of the board's clock, read through SysTick
(25 MHz: 40 instructions per tick; QEMU's MPS2 models have no DWT cycle counter).  The mean per step is exact to
40 instructions over the run, the largest step to 40; the stack is measured by painting it
(:mod:`tcpa_fmi.orchestration.deploy.cost`).

The headroom is ``1 - max / (f * 1 ms)`` at one cycle per instruction for a 100 MHz M4F and a 216 MHz M7: an
estimate, since QEMU is not cycle-accurate (a real M4 spends 1 to 14 cycles on an instruction and waits on its
flash; an M7 dual-issues or stalls on its caches).

Needs qemu-system-arm (Debian: apt-get install qemu-system-arm); about 3 s per controller and board.

Run:  python benchmarks/target_cost.py [--target cortex-m7|cortex-m4f ...] [--controller NAME ...]
"""

from __future__ import annotations

import argparse
import sys

from tcpa_fmi.orchestration.deploy.cost import cost_table, measure
from tcpa_fmi.orchestration.deploy.package import CONTROLLERS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", action="append", choices=("cortex-m7", "cortex-m4f"),
                        help="a board (repeatable; default both)")
    parser.add_argument("--controller", action="append", choices=CONTROLLERS,
                        help="a controller (repeatable; default all six)")
    args = parser.parse_args(argv)
    costs = []
    for name in args.controller or CONTROLLERS:
        for target in args.target or ("cortex-m7", "cortex-m4f"):
            cost = measure(name, target)
            print(f"{name} on {target}: {cost.steps} steps, mean {cost.mean:.1f}, max {cost.worst:.0f}, "
                  f"min {cost.best:.0f} instructions, stack {cost.stack} B (init {cost.stack_init} B)", file=sys.stderr)
            costs.append(cost)
    print(cost_table(costs))
    print("\nInstructions counted by QEMU (-icount shift=0, SysTick at 25 MHz: 40 instructions per tick); the "
          "headroom at one cycle per instruction is an estimate: QEMU is not cycle-accurate.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
