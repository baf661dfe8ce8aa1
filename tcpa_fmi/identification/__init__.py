"""System identification (N4SID on u = v^2), fit ratio and frequency response analysis (thesis chapter 2)."""
