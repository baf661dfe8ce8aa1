"""Seeded Gaussian sensor noise, the same stream in Python and in the native FMUs.

The generator is deliberately small so that ``fmus/runtime/tcpa_math.c``
implements it operation for operation (SPEC 6: both flavors' sensor noise is
the same, bit for bit on one platform):

- state: one unsigned 64-bit integer, initialised to the seed;
- uniform numbers: SplitMix64 (Steele, Lea and Flood 2014; the seeding
  generator of Java's SplittableRandom and of xoshiro), the top 53 bits of
  each output scaled to (0, 1] or [0, 1);
- normal numbers: the cosine branch of the Box-Muller transform,
  ``z = sqrt(-2 ln u1) cos(2 pi u2)``, two uniforms per sample.

Python's :class:`random.Random` (Mersenne Twister, Kinderman-Monahan
``gauss``) is not used because a C implementation would have to copy its
seeding, caching and rejection loop exactly.
"""

from __future__ import annotations

import math

_MASK = (1 << 64) - 1
_GOLDEN = 0x9E3779B97F4A7C15
_TWO_PI = 6.283185307179586
_2_POW_53 = 1.0 / 9007199254740992.0


class NoiseGenerator:
    """SplitMix64 + Box-Muller normal generator.

    Parameters
    ----------
    seed : int
        Seed, >= 0 (taken modulo 2^64).
    """

    __slots__ = ("state",)

    def __init__(self, seed: int) -> None:
        self.state = int(seed) & _MASK

    def next_u64(self) -> int:
        """Next 64-bit output of SplitMix64."""
        self.state = (self.state + _GOLDEN) & _MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        return z ^ (z >> 31)

    def gauss(self, sigma: float) -> float:
        """One sample of N(0, sigma^2); ``sigma`` in the caller's unit (here %)."""
        u1 = ((self.next_u64() >> 11) + 1) * _2_POW_53
        u2 = (self.next_u64() >> 11) * _2_POW_53
        return sigma * (math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2))
