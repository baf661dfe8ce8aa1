"""The wheel and sdist: what they carry, and the tool installed from the wheel alone, run in an empty folder.

The wheel is built once per module (``python -m build --no-isolation``: the sdist, then the wheel
from the unpacked sdist, so both are exercised) from a copy of the checkout's sources in a temporary
folder, so the checkout gains no ``build/`` or ``*.egg-info``.

It is installed into a fresh venv that must not see this checkout: ``python -m venv --without-pip``,
then ``pip --python <venv> install --no-deps --no-index <wheel>``.  The wheel's dependencies (FMPy,
NumPy, zig, ...) come from the test venv through one ``.pth`` line naming its site-packages: a
``.pth`` line only appends that folder to ``sys.path``, it does not run the ``.pth`` files inside it,
so the test venv's editable install of tcpa-fmi (a finder hooked in by its own ``.pth``) stays out.
A ``--system-site-packages`` venv, or one installing the dependencies from an index, would either
leak the checkout or need the network.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import time
import tomllib
import zipfile
from pathlib import Path

import pytest
from setuptools import find_namespace_packages

import tcpa_fmi

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.cross_compiles  # the installed wheel builds FMUs for every platform
SOURCE_ITEMS = ("pyproject.toml", "README.md", "tcpa_fmi", "orchestration", "fmus")
IGNORED = shutil.ignore_patterns("__pycache__", "_build", "build", "*.egg-info", "*.pyc")


@pytest.fixture(scope="module")
def dist(tmp_path_factory) -> Path:
    """Folder holding the sdist and the wheel built from a copy of the checkout's sources."""
    root = tmp_path_factory.mktemp("dist")
    src = root / "src"
    src.mkdir()
    for item in SOURCE_ITEMS:
        path = REPO / item
        if path.is_dir():
            shutil.copytree(path, src / item, ignore=IGNORED)
        else:
            shutil.copy2(path, src / item)
    out = root / "out"
    result = subprocess.run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(src)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return out


@pytest.fixture(scope="module")
def wheel(dist) -> Path:
    (path,) = dist.glob("*.whl")
    return path


@pytest.fixture(scope="module")
def venv(tmp_path_factory, wheel) -> Path:
    """A fresh venv with only the wheel installed (its dependencies seen through the test venv's site-packages)."""
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                  capture_output=True, text=True, check=True).stdout.strip())
    (purelib / "_tcpa_fmi_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps", "--no-index",
                    str(wheel)], check=True)
    return venv


def test_sdist_and_wheel_pass_twine_check(dist):
    result = subprocess.run([sys.executable, "-m", "twine", "check", "--strict", *map(str, sorted(dist.iterdir()))],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.count("PASSED") == 2


def test_wheel_carries_the_fmu_sources_the_c_loops_and_the_data_but_no_builds(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    fmus = sorted(p.name for p in (REPO / "fmus").iterdir() if (p / f"{p.name}.py").is_file())
    sources, orchestration = "tcpa_fmi/fmu_sources", "tcpa_fmi/orchestration"
    expected = {f"{sources}/README.md", f"{sources}/common/controllers.h", f"{orchestration}/core/cosim.c",
                f"{orchestration}/core/cosim.h", f"{orchestration}/export_fmu/loop.c",
                f"{orchestration}/reference_inputs.toml"}
    expected |= {f"{sources}/runtime/{p.relative_to(REPO / 'fmus' / 'runtime').as_posix()}"
                 for p in (REPO / "fmus" / "runtime").rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    expected |= {f"{orchestration}/deploy/{n}" for n in ("startup.c", "semihost.h", "mps2.ld")}
    expected |= {f"{sources}/{n}/{f}" for n in fmus for f in (f"{n}.py", "model.c", "readme.md", f"{n}_ref.csv")}
    expected |= {f"{orchestration}/scenarios/{p.name}" for p in (REPO / "orchestration" / "scenarios").glob("*.toml")}
    expected |= {f"{orchestration}/{p.relative_to(REPO / 'orchestration').as_posix()}"
                 for p in (REPO / "orchestration" / "reference_results").rglob("*.csv")}
    expected |= {f"tcpa_fmi/presets/{p.name}" for p in (REPO / "tcpa_fmi" / "presets").glob("*.toml")}
    expected |= {f"tcpa_fmi/fmu/interfaces/{p.name}" for p in (REPO / "tcpa_fmi" / "fmu" / "interfaces").glob("*.toml")}
    assert sorted(expected - names) == []
    assert sorted({n.split("/")[0] for n in names if not n.startswith("tcpa_fmi-")}) == ["tcpa_fmi"]
    assert [n for n in names if "/build/" in n or "/_build/" in n or n.endswith((".fmu", ".so", ".pyc"))] == []


def test_pyproject_lists_every_package_of_the_source_tree():
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {p for p in find_namespace_packages(str(REPO), include=["tcpa_fmi*"])
             if (REPO / p.replace(".", "/") / "__init__.py").is_file()}
    found |= {f"tcpa_fmi.{p}" for p in find_namespace_packages(str(REPO), include=["orchestration*"])
              if (REPO / p.replace(".", "/") / "__init__.py").is_file()}
    assert sorted(found - listed) == []
    assert "tcpa_fmi.fmu_sources" in listed
    assert not [p for p in listed if not p.startswith("tcpa_fmi")]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="points the per-user cache at a temporary "
                    "folder through XDG_CACHE_HOME, which platformdirs reads on Linux")
def test_installed_wheel_builds_runs_and_validates_from_an_empty_folder(venv, tmp_path):
    bin_dir = venv / "bin"
    purelib = Path(subprocess.run([str(bin_dir / "python"), "-c", "import sysconfig; "
                                   "print(sysconfig.get_paths()['purelib'])"],
                                  capture_output=True, text=True, check=True).stdout.strip())
    installed_before = sorted(p for p in purelib.rglob("*"))
    work, cache = tmp_path / "work", tmp_path / "cache"
    work.mkdir()
    zig_cache = os.environ.get("ZIG_GLOBAL_CACHE_DIR") or str(
        Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "zig")
    env = {k: v for k, v in os.environ.items() if k not in ("TCPA_FMI_FMU_DIR", "PYTHONPATH")}
    env.update(XDG_CACHE_HOME=str(cache), ZIG_GLOBAL_CACHE_DIR=zig_cache, MPLBACKEND="Agg")

    def tcpa_fmi_cli(*args: str) -> str:
        start = time.perf_counter()
        result = subprocess.run([str(bin_dir / "tcpa-fmi"), *args], cwd=work, env=env, capture_output=True, text=True)
        assert result.returncode == 0, f"tcpa-fmi {' '.join(args)}:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
        print(f"tcpa-fmi {' '.join(args)}: {time.perf_counter() - start:.1f} s")
        return result.stdout + result.stderr

    fmu_names = ("PiController", "Reference", "TcpaPlant")  # what ch3_2_step co-simulates
    tcpa_fmi_cli("build", *fmu_names, "--flavor", "native", "--fmi", "2")
    built = sorted(cache.glob("tcpa-fmi/fmus/*/*.fmu"))
    assert [p.stem for p in built] == list(fmu_names)
    assert built[0].parent.name.startswith(f"{tcpa_fmi.__version__}-")
    listing = tcpa_fmi_cli("list")
    assert str(built[0].parent) in listing.replace("\n", "")
    assert str(purelib / "tcpa_fmi" / "fmu_sources") in listing.replace("\n", "")

    tcpa_fmi_cli("build", "Reference", "--flavor", "python", "--dest", str(tmp_path / "pythonfmu"))
    (bundle,) = (tmp_path / "pythonfmu").rglob("Reference.fmu")
    carried = zipfile.ZipFile(bundle).namelist()
    assert [n for n in carried if "/orchestration/" in n or "/fmu_sources/" in n or n.endswith(".csv")] == []
    assert any(n.endswith("/models/lti.py") for n in carried)  # the model layer is in it

    tcpa_fmi_cli("run", "ch3_2_step")
    csvs = sorted((work / "results" / "ch3_2_step").glob("*.csv"))
    assert len(csvs) == len(list((REPO / "orchestration" / "reference_results" / "ch3_2_step").glob("*.csv")))
    out = tcpa_fmi_cli("validate", "--flavor", "native", "--fmu", *fmu_names, "--scenario", "ch3_2_step")
    assert "checked 3 FMUs and 1 scenarios in native flavor: 0 problem(s)" in " ".join(out.split())
    assert sorted(p.name for p in (cache / "tcpa-fmi").iterdir()) == ["fmus", "native_loop"]
    assert sorted(p for p in purelib.rglob("*")) == installed_before


def test_wheel_installs_beside_pypi_orchestration_and_neither_overwrites_the_other(wheel, tmp_path):
    """PyPI's ``orchestration`` 1.1.3 (a cron scheduler) installs a top-level ``orchestration`` package:
    with tcpa-fmi under the one name ``tcpa_fmi`` both import, and no file belongs to both."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                  capture_output=True, text=True, check=True).stdout.strip())
    (purelib / "_tcpa_fmi_test_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    pip = [sys.executable, "-m", "pip", "--python", str(python), "install", "-q"]
    subprocess.run([*pip, "--no-deps", "--no-index", str(wheel)], check=True)
    result = subprocess.run([*pip, "--no-build-isolation", "orchestration==1.1.3"], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]

    def record(dist: str) -> set[str]:
        (info,) = purelib.glob(f"{dist}-*.dist-info")
        return {line.split(",")[0] for line in (info / "RECORD").read_text().splitlines()
                if not line.split(",")[0].endswith(".pyc")}

    ours, theirs = record("tcpa_fmi"), record("orchestration")
    assert any(name.startswith("orchestration/") for name in theirs)
    assert not any(name.startswith("orchestration/") for name in ours)
    assert sorted(ours & theirs) == []
    check = ("import orchestration, tcpa_fmi; "
             "print(orchestration.Orchestrator.__module__, tcpa_fmi.run.__module__, tcpa_fmi.orchestration.__name__)")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([str(python), "-c", check], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["orchestration.orchestrator", "tcpa_fmi.orchestration.api", "tcpa_fmi.orchestration"]
    cli = subprocess.run([str(venv / "bin" / "tcpa-fmi"), "list"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr[-2000:]
