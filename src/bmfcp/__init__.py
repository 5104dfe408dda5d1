"""bmfcp: a flight-simulation dynamics core after the BMFCP architecture
(Zhang, Ji & Hong, SIMULTECH 2025).

The public Python API (SI units, radians) is re-exported from ``bmfcp.boundary.api``::

    import bmfcp
    ac = bmfcp.load_aircraft("f18harv")
    tp = bmfcp.trim(ac, speed=80.0, gamma=-math.radians(4), altitude=100.0)
    res = bmfcp.simulate(ac, tp, duration=60.0, dt=0.01)
    res.to_csv("timeseries.csv")
"""
import os as _os

# XLA's CPU runtime launches one kernel per fused operation, about 120 per RK4 step of the
# F-16, and their launch cost (not the arithmetic) dominated a single-aircraft run. Two flags,
# set before JAX starts its backend unless XLA_FLAGS already names them or BMFCP_XLA_FLAGS=off:
#  - compile a whole while loop (the integration loop) into one kernel: 60 s of F-16 flight at
#    120 Hz 0.058 s -> 0.009 s (benchmarks/RESULTS.md);
#  - one CPU device per core, so that simulate_batch can split its runs over the cores (one
#    loop per core): 1,000 runs 7.0 s -> 3.9 s on 2 cores.
# A program that JAX has already started (jax used before bmfcp was imported) keeps its flags.
def _ncpu() -> int:
    try:
        return max(1, len(_os.sched_getaffinity(0)))     # the cores this process may use (Linux)
    except AttributeError:
        return max(1, _os.cpu_count() or 1)


if _os.environ.get("BMFCP_XLA_FLAGS", "").lower() != "off":
    _flags = _os.environ.get("XLA_FLAGS", "")
    _extra = []
    if "xla_backend_extra_options" not in _flags:
        _extra.append("--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1000000000")
    if "xla_force_host_platform_device_count" not in _flags:
        _extra.append(f"--xla_force_host_platform_device_count={_ncpu()}")
    if _extra:
        _os.environ["XLA_FLAGS"] = " ".join([_flags] + _extra).strip()

import jax as _jax  # noqa: E402

_jax.config.update("jax_enable_x64", True)
_cache = _os.environ.get("BMFCP_JAX_CACHE", _os.path.join(_os.path.expanduser("~"), ".cache", "bmfcp", "jax"))
if _cache and _cache.lower() != "off":
    _jax.config.update("jax_compilation_cache_dir", _cache)
    _jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    _jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)

from bmfcp.boundary.api import (load_aircraft, list_aircraft, simulate, trim, trim_at_rest)  # noqa: E402
from bmfcp.motion.linearize import linearize  # noqa: E402

__all__ = ["load_aircraft", "list_aircraft", "simulate", "trim", "trim_at_rest", "linearize"]
