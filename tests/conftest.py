"""Session fixtures: each model is loaded and compiled once per test session.

``make test`` runs the suite in two processes (pytest-xdist, tests/README.md): each has its own
session, so these fixtures and the memory-map bound below hold per process; the compiled programs
are shared between them through the one cache folder."""
import math
import os
from pathlib import Path

os.environ.setdefault("BMFCP_JAX_CACHE", str(Path(__file__).resolve().parents[1] / ".jax_cache"))
# the commands the tests start run in their own processes, never in a `bmfcp serve` the developer
# may have running (tests/test_server.py starts its own servers and names their sockets)
os.environ["BMFCP_SERVER"] = "off"

import pytest  # noqa: E402

import bmfcp  # noqa: E402  (enables float64)

bmfcp.configure()   # the XLA options, CPU devices and cache the CLI uses (cache: .jax_cache above)

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"

#: Every compiled XLA CPU program holds memory maps of its own; one process that compiles the
#: whole suite's programs (hundreds: every model, scenario and test variant) passed Linux's
#: vm.max_map_count, 65,530 maps, and the next compilation died of a segmentation fault
#: (measured: 64,518 maps, 8.8 GB, in tests/test_plots.py after the NESC tests). After a module
#: that leaves more than this many maps, the compiled programs are dropped (the next use loads
#: them from the compilation cache).
MAX_MAPS_BETWEEN_MODULES = 30_000


def _memory_maps() -> int | None:
    try:
        with open("/proc/self/maps", "rb") as f:
            return sum(1 for _ in f)
    except OSError:                 # not Linux: no such limit to watch
        return None


@pytest.fixture(autouse=True, scope="module")
def _bounded_memory_maps():
    yield
    n = _memory_maps()
    if n is not None and n > MAX_MAPS_BETWEEN_MODULES:
        import gc

        import jax

        from bmfcp.motion import program_cache
        program_cache.forget()
        jax.clear_caches()
        gc.collect()


@pytest.fixture(scope="session")
def f18():
    return bmfcp.load_aircraft("f18harv")


@pytest.fixture(scope="session")
def f18pa():
    """The F-18 HARV in the powered-approach configuration (the carrier-landing aircraft)."""
    return bmfcp.load_aircraft("f18harv_pa")


@pytest.fixture(scope="session")
def approach(f18pa):
    """The carrier-landing trim (80 m/s, 4 deg glide, 300 m) and its linear model (the paper's
    9 states; the aircraft's controls and the winds)."""
    from bmfcp.motion.linearize import linearize
    tp = bmfcp.trim(f18pa, speed=80.0, gamma=math.radians(-4.0), altitude=300.0)
    return tp, linearize(f18pa, tp)


@pytest.fixture(scope="session")
def brick():
    return bmfcp.load_aircraft("brick")


@pytest.fixture(scope="session")
def f18_level_trim(f18):
    return bmfcp.trim(f18, speed=80.0, gamma=0.0, altitude=1000.0)
