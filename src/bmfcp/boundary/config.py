"""Process-wide settings, made explicit: ``bmfcp.configure()``.

Importing bmfcp changes one global thing, documented and required: JAX's 64-bit mode
(``jax_enable_x64``; every model is float64). Everything else that is process-wide is set
only by :func:`configure`, which the command line calls first and Python users call once,
before their first JAX computation, to get the same speed:

* **XLA's CPU options** (``XLA_FLAGS``): ``xla_cpu_small_while_loop_byte_threshold`` makes XLA
  compile a whole integration loop into one kernel instead of launching ~120 kernels per RK4
  step (60 s of F-16 flight at 120 Hz: 0.058 s -> 0.009 s, benchmarks/RESULTS.md sec. 5);
* **CPU devices** (``xla_force_host_platform_device_count``): one per core, so that
  ``simulate_batch`` splits its runs over the cores (1,000 F-16 runs 7.0 s -> 3.9 s on 2 cores);
* **the compilation cache**: JAX's persistent compilation cache (every compilation, however
  short) and bmfcp's exported programs (``docs/program_cache.md``) in ``~/.cache/bmfcp/jax``.

The XLA options take effect only if JAX has not started its backend yet (they are read once,
at the first computation); :func:`configure` then says so with a warning and applies the rest.
An option already named in ``XLA_FLAGS`` is left as the user set it. The environment variables
``BMFCP_XLA_FLAGS=off`` (no XLA options, no extra devices) and ``BMFCP_JAX_CACHE=<folder>|off``
give the defaults, so a deployment can change them without touching code.
"""
from __future__ import annotations

import os
import warnings
from dataclasses import dataclass
from pathlib import Path

WHILE_LOOP_FLAG = "--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1000000000"
DEVICE_COUNT_FLAG = "--xla_force_host_platform_device_count"


@dataclass(frozen=True)
class Configuration:
    """What :func:`configure` set: the XLA options added (empty if none or too late), the CPU
    devices asked for (None: left alone), the cache folder (None: off), and whether the XLA
    options came too late (JAX had already started)."""
    xla_flags_added: tuple
    cpu_devices: int | None
    cache_dir: str | None
    too_late: bool


def cores() -> int:
    """The cores this process may use (its CPU affinity on Linux)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def default_cache_dir() -> str | None:
    """``$BMFCP_JAX_CACHE`` (``off``: None), else ``~/.cache/bmfcp/jax``."""
    env = os.environ.get("BMFCP_JAX_CACHE")
    if env is not None:
        return None if env.strip().lower() in ("", "off") else env
    return str(Path.home() / ".cache" / "bmfcp" / "jax")


def _backend_started() -> bool:
    try:
        from jax._src import xla_bridge
        return bool(xla_bridge.backends_are_initialized())
    except Exception:          # noqa: BLE001 - a JAX without this helper: assume not started
        return False


def configure(*, xla_flags: bool | None = None, cpu_devices: int | None | bool = None,
              cache: str | os.PathLike | bool | None = None) -> Configuration:
    """Set bmfcp's process-wide options (module doc); call it before the first computation.

    ``xla_flags``: add the while-loop option (default: yes, unless ``BMFCP_XLA_FLAGS=off``).
    ``cpu_devices``: number of CPU devices (default: one per core, unless ``BMFCP_XLA_FLAGS=off``;
    ``False``: leave JAX's default). ``cache``: a folder, ``False`` for none, default
    :func:`default_cache_dir`. Returns what was set. Calling it again is harmless.
    """
    import jax

    from bmfcp.params.arguments import check_flag, check_path
    if xla_flags is not None:
        check_flag("xla_flags", xla_flags)
    if not isinstance(cache, bool):
        check_path("cache", cache)          # a folder, True/False or None
    off = os.environ.get("BMFCP_XLA_FLAGS", "").strip().lower() == "off"
    if xla_flags is None:
        xla_flags = not off
    if cpu_devices is None:
        cpu_devices = None if off else cores()
    elif cpu_devices is False:
        cpu_devices = None
    elif isinstance(cpu_devices, bool) or not isinstance(cpu_devices, int) or cpu_devices < 1:
        from bmfcp.params.errors import InputError
        raise InputError("must be a whole number >= 1, or False", field="cpu_devices", value=cpu_devices)

    current = os.environ.get("XLA_FLAGS", "")
    extra = []
    if xla_flags and "xla_backend_extra_options" not in current:
        extra.append(WHILE_LOOP_FLAG)
    if cpu_devices is not None and "xla_force_host_platform_device_count" not in current:
        extra.append(f"{DEVICE_COUNT_FLAG}={cpu_devices}")
    too_late = bool(extra) and _backend_started()
    if too_late:
        warnings.warn("bmfcp.configure(): JAX has already started its backend, so the XLA options "
                      f"{extra} cannot take effect in this process; call bmfcp.configure() before the "
                      "first JAX computation", RuntimeWarning, stacklevel=2)
        extra = []
    elif extra:
        os.environ["XLA_FLAGS"] = " ".join([current] + extra).strip()

    if cache is None:
        folder = default_cache_dir()
    elif cache is False:
        folder = None
    elif cache is True:
        folder = str(Path.home() / ".cache" / "bmfcp" / "jax")
    else:
        folder = os.fspath(cache)
    if folder is not None:
        jax.config.update("jax_compilation_cache_dir", folder)
        # every compilation, however short: with JAX's floor, each process compiled the small
        # programs of host-side arithmetic afresh (some 15 ms each; docs/program_cache.md)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    else:
        jax.config.update("jax_compilation_cache_dir", None)
    added_devices = cpu_devices if any(f.startswith(DEVICE_COUNT_FLAG) for f in extra) else None
    return Configuration(tuple(extra), added_devices, folder, too_late)


class PerformanceWarning(UserWarning):
    """A computation that runs, correctly, slower than it could (filter it as any warning)."""


def unconfigured_cost() -> str | None:
    """What a batch loses in this process for want of :func:`configure` (None: nothing): fewer
    CPU devices than cores (the runs are split over the devices) and no one-kernel loop option.
    Read from the process's own settings (``XLA_FLAGS``, ``jax.devices()``), not from a flag of
    ours: a user who set the options by hand is configured too."""
    import jax

    devices = jax.devices()
    if not devices or devices[0].platform != "cpu":
        return None
    lost = []
    n = cores()
    if len(devices) < n:
        lost.append(f"its runs go to {len(devices)} of the {n} cores")
    if "xla_cpu_small_while_loop_byte_threshold" not in os.environ.get("XLA_FLAGS", ""):
        lost.append("each integration step launches its kernels one by one")
    if not lost:
        return None
    return ("bmfcp.configure() was not called before JAX started, so " + " and ".join(lost) + " (512 dispersed "
            "F-16 runs on 2 cores: 2.9x slower); call bmfcp.configure() "
            "first thing, before any JAX computation")


def warn_if_unconfigured(stacklevel: int = 3) -> None:
    """Warn (:class:`PerformanceWarning`, once per calling place) if :func:`unconfigured_cost`."""
    text = unconfigured_cost()
    if text is not None:
        warnings.warn(text, PerformanceWarning, stacklevel=stacklevel)


__all__ = ["configure", "Configuration", "cores", "default_cache_dir", "PerformanceWarning", "unconfigured_cost",
           "warn_if_unconfigured"]
