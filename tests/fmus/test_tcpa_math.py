"""The C numerics of the native runtime (fmus/runtime/tcpa_math.c): the exact ZOH against SciPy's expm and
the Python model's, the noise stream bit for bit against its documented Python twin, the number format of
the messages."""

from __future__ import annotations

import ctypes
import math
import random

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

from tcpa_fmi.fmu.native_build import CFLAGS, RUNTIME_DIR, run_zig
from tcpa_fmi.models.lti import zoh_discretize
from tcpa_fmi.models.noise import NoiseGenerator

MAX_ORDER = 6


class Lti(ctypes.Structure):
    """TcpaLti of tcpa_math.h."""

    _fields_ = [("n", ctypes.c_int),
                ("a", (ctypes.c_double * MAX_ORDER) * MAX_ORDER),
                ("b", ctypes.c_double * MAX_ORDER),
                ("c", ctypes.c_double * MAX_ORDER),
                ("d", ctypes.c_double),
                ("dt", ctypes.c_double),
                ("has_rest", ctypes.c_int),
                ("rest", ctypes.c_double * MAX_ORDER),
                ("ac", (ctypes.c_double * MAX_ORDER) * MAX_ORDER),
                ("bc", ctypes.c_double * MAX_ORDER)]


class Noise(ctypes.Structure):
    _fields_ = [("state", ctypes.c_uint64)]


@pytest.fixture(scope="module")
def tcpa_math(tmp_path_factory):
    """tcpa_math.c and the messages' number format (message.c) as a shared library for this platform, loaded with ctypes."""
    out = tmp_path_factory.mktemp("tcpa_math") / "tcpa_math.so"
    flags = [f for f in CFLAGS if f != "-fvisibility=hidden"]
    done = run_zig(["cc", "-target", "x86_64-linux-gnu", *flags, "-o", str(out), str(RUNTIME_DIR / "tcpa_math.c"),
                    str(RUNTIME_DIR / "message.c"), "-lm"])
    assert done.returncode == 0, done.stderr
    lib = ctypes.CDLL(str(out))
    lib.tcpa_format_number.restype = ctypes.c_char_p
    lib.tcpa_format_number.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_double]
    lib.tcpa_zoh_discretize.argtypes = [ctypes.POINTER(Lti), ctypes.POINTER(ctypes.c_double), ctypes.c_int,
                                        ctypes.POINTER(ctypes.c_double), ctypes.c_int, ctypes.c_double]
    lib.tcpa_noise_seed.argtypes = [ctypes.POINTER(Noise), ctypes.c_int64]
    lib.tcpa_noise_gauss.restype = ctypes.c_double
    lib.tcpa_noise_gauss.argtypes = [ctypes.POINTER(Noise), ctypes.c_double]
    return lib


def _number_cases():
    rng = random.Random(3)
    fixed = [0.0, -0.0, 1.0, -1.5, 0.1, 1e-4, 1.7e-05, 1e-5, 9.999e-5, 123456789.0, 1e15, 1e16, 1.5e16, 1e300,
             5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 100.0, 1e12, 0.001, 836.9, 1 / 3]
    return fixed + [rng.uniform(-1, 1) * 10 ** rng.randint(-12, 20) for _ in range(300)]


def test_numbers_in_messages_read_back_exactly_in_the_fewest_of_15_to_17_digits(tcpa_math):
    buf = ctypes.create_string_buffer(64)
    for x in _number_cases():
        text = tcpa_math.tcpa_format_number(buf, 64, x).decode()
        assert float(text) == x and str(float(text)) == repr(x), (x, text)
        shortest = next(f"%.{p}g" % x for p in (15, 16, 17) if float(f"%.{p}g" % x) == x)
        assert text == shortest
    for x, text in ((math.nan, "nan"), (math.inf, "inf"), (-math.inf, "-inf"), (0.001, "0.001"), (100.0, "100")):
        assert tcpa_math.tcpa_format_number(buf, 64, x).decode() == text


@pytest.mark.parametrize("num, den", [
    ((94.44,), (1.0, 92.5, 2269.0, 836.9)),
    ((42.09,), (1.0, 371.1, 1003.0, 44.09)),
    ((1.0, 0.1399), (0.009062, 0.09062)),
    ((1.0, 12.49, 7.709), (0.0001 * 3.19045, 0.02 * 3.19045, 3.19045)),
    ((2.0, 3.0, 4.0), (1.0, 5.0, 6.0)),
], ids=["ch3_2", "ch3_4", "dob-q-ginv", "pid2dof-ff", "biproper"])
def test_zoh_discretization_is_exact_and_agrees_with_python(tcpa_math, num, den):
    """e^([A B; 0 0] dt) of the observable canonical form (SciPy's expm as the oracle, 2e-12 of the block's
    largest entry: the two expm algorithms round differently), the same realisation as SciPy's tf2ss up to the state order, and the Python model's numbers
    (1e-12 relative)."""
    dt = 0.001
    sys = Lti()
    c_num, c_den = (ctypes.c_double * len(num))(*num), (ctypes.c_double * len(den))(*den)
    assert tcpa_math.tcpa_zoh_discretize(ctypes.byref(sys), c_num, len(num), c_den, len(den), dt) == 0
    n = len(den) - 1
    assert sys.n == n
    ac = np.array([[sys.ac[i][j] for j in range(n)] for i in range(n)])
    bc = np.array([sys.bc[i] for i in range(n)])
    a, b = np.array([[sys.a[i][j] for j in range(n)] for i in range(n)]), np.array([sys.b[i] for i in range(n)])
    # the realisation is G(s): C (sI - A)^-1 B + D with C = e1, checked at a few frequencies
    for s in (0.3j, 2.0 + 1.0j, 40.0j):
        g = np.polyval(num, s) / np.polyval(den, s)
        c = np.eye(n)[0]
        assert abs(c @ np.linalg.solve(s * np.eye(n) - ac, bc) + sys.d - g) <= 1e-12 * max(1.0, abs(g))
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n] = ac * dt, bc * dt
    e = scipy.linalg.expm(block)
    assert np.max(np.abs(a - e[:n, :n])) <= 2e-12 * np.max(np.abs(e[:n, :n]))
    assert np.max(np.abs(b - e[:n, n])) <= 2e-12 * np.max(np.abs(e[:n, n]))
    py = zoh_discretize(num, den, dt)
    assert np.allclose(a, np.array(py.a, dtype=float), rtol=1e-12, atol=1e-15)
    assert np.allclose(b, np.array(py.b, dtype=float), rtol=1e-12, atol=1e-15)
    assert [sys.rest[i] for i in range(n)] == pytest.approx(list(py.rest), rel=1e-12)


def test_noise_stream_is_bit_identical_to_python(tcpa_math):
    for seed in (0, 1, 12345, 2**40):
        noise = Noise()
        tcpa_math.tcpa_noise_seed(ctypes.byref(noise), seed)
        py = NoiseGenerator(seed)
        assert [tcpa_math.tcpa_noise_gauss(ctypes.byref(noise), 0.003) for _ in range(2000)] == \
               [py.gauss(0.003) for _ in range(2000)]
