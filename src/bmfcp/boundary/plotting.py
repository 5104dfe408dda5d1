"""Stacked time-history plots, and a plotting process that works beside the run.

:func:`stacked_figure` draws what :meth:`bmfcp.boundary.results.SimulationResult.plot` saves:
one panel per channel (or group of channels), in display units, from a result's file columns.
This module imports neither JAX nor bmfcp's core, so that a second process can import it with
matplotlib while the first imports JAX and flies: :class:`PlotWorker`.

Why a second process: on the 2-core development machine importing matplotlib takes 0.45 s and
drawing a scenario's figure another 0.4 - 0.5 s, both in the interpreter that also traces and
loads the compiled programs (a thread would share its interpreter lock: tried, slower). A
:class:`PlotWorker` started when the command starts imports matplotlib on the other core; the
figure's data go to it through a pipe when the run has ended (pickled NumPy arrays, a job per
figure) and it draws while the command writes its CSV and summary. The command then waits for
the worker's answer, so a figure is on disk when the command ends, as before; if the worker
cannot start, dies, or reports an error, the command draws the figure itself
(:meth:`PlotWorker.wait` returns False): a figure is never lost. The figure is the same: the
worker calls the same :func:`save_stacked` on the same columns.
"""
from __future__ import annotations

import math
import os
import pickle
import select
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

FIG_WIDTH_IN = 8.0
TITLE_CHARS = 92            # characters of a 10 pt title line across the figure's 8 in
DPI = 110


#: display-name unit suffixes, the one table of them (files, plots, the batch's NetCDF units;
#: the FMU's FMI unit names are its own): ``accel_cm_g`` is in g (9.80665 m/s^2), ``_pct`` percent
UNIT_SUFFIXES = (("_deg", "deg"), ("_dps", "deg/s"), ("_mps", "m/s"), ("_m3", "m3"), ("_m", "m"), ("_s", "s"),
                 ("_n", "N"), ("_pa", "Pa"), ("_nm", "N m"), ("_g", "g"), ("_w", "W"), ("_kg", "kg"),
                 ("_pct", "%"))


def unit_of(name: str) -> str:
    """The unit of a display channel name (``theta_deg`` -> ``deg``; no suffix: ``1``)."""
    for suf, unit in UNIT_SUFFIXES:
        if name.endswith(suf):
            return unit
    return "1"


def continuous(name: str, y):
    """``(values, unwrapped?)``: an angle channel in degrees with jumps of more than 180 deg
    between samples (a wrap at +-180 deg) made continuous (``np.unwrap``, period 360 deg)."""
    y = np.asarray(y, dtype=float)
    if not name.endswith("_deg") or y.size < 2 or not np.all(np.isfinite(y)):
        return y, False
    if not np.any(np.abs(np.diff(y)) > 180.0):
        return y, False
    u = np.unwrap(y, period=360.0)
    changed = bool(np.max(np.abs(u - y)) > 1e-9)
    return (u, True) if changed else (y, False)


def stacked_figure(columns: dict, channels, title="", marks: dict | None = None, overlay: dict | None = None):
    """Stacked panels (matplotlib, Agg) of the display ``columns`` (name -> array, with
    ``time_s``): one panel per entry of ``channels`` (a name, or a list of names drawn together).
    Every panel names all its channels (its y label lists them, a legend tells them apart), the
    title is wrapped to the figure's width, and an angle in degrees that wraps at +-180 deg is
    drawn unwrapped (the label says so). ``marks``: label -> time of a vertical line on every
    panel, named on the first; ``overlay``: first channel of a panel -> list of (label, time,
    values) drawn dashed on it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    marks = dict(marks or {})
    lines = textwrap.wrap(title, width=TITLE_CHARS) if title else []
    height = 1.9 * len(channels) + 0.6 + 0.18 * len(lines)
    fig, axes = plt.subplots(len(channels), 1, figsize=(FIG_WIDTH_IN, height), sharex=True, layout="constrained")
    axes = np.atleast_1d(axes)
    t = columns["time_s"]
    for ax, ch in zip(axes, channels):
        names = list(ch) if isinstance(ch, (list, tuple)) else [ch]
        unwrapped = False
        for nm in names:
            y, u = continuous(nm, columns[nm])
            unwrapped |= u
            ax.plot(t, y, label=nm)
        extra = (overlay or {}).get(names[0], [])
        for (lab, tt, v) in extra:
            y, u = continuous(names[0], np.asarray(v, dtype=float))
            unwrapped |= u
            ax.plot(tt, y, "--", label=lab)
        units = sorted({unit_of(nm) for nm in names})
        text = ", ".join(names) if len(units) == 1 else ", ".join(f"{nm} [{unit_of(nm)}]" for nm in names)
        label = "\n".join(textwrap.wrap(text, width=24))
        if unwrapped:
            label += "\n(unwrapped)"
        if len(units) == 1:
            label += f"\n[{units[0]}]"
        ax.set_ylabel(label, fontsize=8)
        if len(names) > 1 or extra:
            ax.legend(fontsize=7, loc="best")
        for lab, tm in marks.items():
            if tm is not None and math.isfinite(tm):
                ax.axvline(tm, color="gray", lw=0.8, ls=":")
        ax.grid(True, alpha=0.3)
    for lab, tm in marks.items():
        if tm is not None and math.isfinite(tm):
            axes[0].annotate(lab, (tm, 1.0), xycoords=("data", "axes fraction"), fontsize=7, rotation=90,
                             va="top", ha="right")
    axes[-1].set_xlabel("time [s]")
    if lines:
        fig.suptitle("\n".join(lines), fontsize=10)
    return fig


def save_stacked(path, columns: dict, channels, title="", marks=None, overlay=None):
    """:func:`stacked_figure` saved as a PNG at ``path`` (its folder made)."""
    import matplotlib.pyplot as plt
    fig = stacked_figure(columns, channels, title=title, marks=marks, overlay=overlay)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


# ----------------------------------------------------------------------------------------------
# the plotting process
# ----------------------------------------------------------------------------------------------

def _spare_cores() -> int:
    try:
        return len(os.sched_getaffinity(0)) - 1
    except (AttributeError, OSError):
        return (os.cpu_count() or 1) - 1


class PlotWorker:
    """A process that draws :func:`save_stacked` figures beside the run (see the module doc).

    ``PlotWorker.start()`` gives a worker, or None where there is no second core or the process
    cannot be started; :meth:`submit` sends a figure (a job number, or None if the worker is
    gone), :meth:`wait` waits for that figure (True: it is saved; False: draw it yourself),
    :meth:`close` ends the process. A context manager closes it."""

    TIMEOUT_S = 120.0

    def __init__(self, proc: subprocess.Popen):
        self._proc = proc
        self._jobs = 0
        self._open: set[int] = set()       # submitted, not yet answered
        self._done: dict[int, bool] = {}
        self._buf = b""

    @classmethod
    def start(cls) -> "PlotWorker | None":
        if _spare_cores() < 1 or os.environ.get("BMFCP_PLOT_WORKER", "").strip().lower() == "off":
            return None
        try:
            proc = subprocess.Popen([sys.executable, "-m", "bmfcp.boundary.plotting"], stdin=subprocess.PIPE,
                                    stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        except OSError:
            return None
        return cls(proc)

    def submit(self, path, columns, channels, title="", marks=None, overlay=None) -> int | None:
        if self._proc.poll() is not None:
            return None
        self._jobs += 1
        job = self._jobs
        try:
            pickle.dump((job, str(path), columns, channels, title, marks, overlay), self._proc.stdin,
                        protocol=pickle.HIGHEST_PROTOCOL)
            self._proc.stdin.flush()
        except (OSError, ValueError, pickle.PicklingError):
            return None
        self._open.add(job)
        return job

    def wait(self, job: int | None) -> bool:
        """Whether figure ``job`` was saved (waits up to :attr:`TIMEOUT_S` for it)."""
        import time
        if job is None:
            return False
        deadline = time.monotonic() + self.TIMEOUT_S
        fd = self._proc.stdout.fileno()
        while job not in self._done:
            if b"\n" in self._buf:
                line, self._buf = self._buf.split(b"\n", 1)
                parts = line.split(b" ", 1)
                try:
                    self._done[int(parts[0])] = len(parts) > 1 and parts[1] == b"ok"
                    self._open.discard(int(parts[0]))
                except ValueError:
                    pass
                continue
            left = deadline - time.monotonic()
            try:
                if left <= 0 or not select.select([fd], [], [], left)[0]:
                    return False
                chunk = os.read(fd, 65536)
            except (OSError, ValueError):          # (no select on pipes here, or a closed pipe)
                return False
            if not chunk:                      # the worker ended
                return False
            self._buf += chunk
        return self._done.pop(job)

    def close(self):
        """End the worker: at once where no figure is outstanding (a command that failed before
        its figure does not wait for matplotlib's import: 0.47 s measured), else after it has
        drawn the figures it was sent (at most 10 s)."""
        if not self._open and self._proc.poll() is None:
            self._proc.kill()
        try:
            self._proc.stdin.close()
        except OSError:
            pass
        try:
            self._proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _serve():
    """The worker: import matplotlib at once, then draw each job read from stdin, answering
    ``<job> ok`` or ``<job> error <text>`` on stdout, until stdin ends."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401  (the import is the point: done before the first job)
    src, out = sys.stdin.buffer, sys.stdout.buffer
    while True:
        try:
            job, path, columns, channels, title, marks, overlay = pickle.load(src)
        except EOFError:
            return
        try:
            save_stacked(path, columns, channels, title=title, marks=marks, overlay=overlay)
            answer = f"{job} ok\n"
        except Exception as e:     # noqa: BLE001 - reported; the command then draws it itself
            answer = f"{job} error {type(e).__name__}: {e}".replace("\n", " ") + "\n"
        out.write(answer.encode())
        out.flush()


if __name__ == "__main__":
    _serve()
