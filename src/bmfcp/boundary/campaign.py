"""Campaigns: ``bmfcp batch`` on Dask, resumable, with nothing lost (docs/campaigns.md).

A campaign is a batch (:mod:`bmfcp.boundary.batch`) split into chunks of a fixed number of
runs. Each chunk is one task: :func:`run_chunk` flies it with :func:`simulate_batch` (the last
chunk padded to the same size, so every task runs the same compiled program, compiled once per
worker process) and writes it straight into the campaign's Zarr store (``DIR/batch.zarr``, an
xarray region write, one chunk of the store along ``run``), its summary rows
(``DIR/chunks/<i>.summary.csv``), and then, once both are on disk (fsync), atomically its
completion marker (``DIR/chunks/<i>.done``). The tasks run on Dask (``dask.distributed``): a
local cluster of worker processes (``--workers K``), an existing scheduler (``--scheduler
ADDRESS``), or, with ``--workers 0``, one after the other in this process without Dask.

Nothing lost, nothing twice: a worker that dies has its chunk re-run elsewhere by the Dask
scheduler (a region write is idempotent: the same bytes to the same chunk files); a client
that dies leaves its complete chunks behind and ``bmfcp batch --resume DIR`` runs the others
only; a task whose marker exists returns at once. ``DIR/campaign.json`` (the manifest) holds
what defines the campaign (the scenario file's SHA-256, runs, seed, dispersions, chunk size,
bmfcp/JAX/NumPy versions, a digest of the trimmed initial state), so a resume cannot mix two
campaigns. Run k draws its dispersions from ``numpy.random.default_rng([seed, k])``, so the
store holds the same bits whatever the number of workers or a resume.
"""
from __future__ import annotations

import hashlib
import json
import os
import socket
import sys
import threading
import time
import uuid
from pathlib import Path

import numpy as np

from bmfcp.params.errors import InputError

MANIFEST = "campaign.json"
STORE = "batch.zarr"
CHUNKS = "chunks"
KIND = "bmfcp campaign"
FORMAT = 1
#: runs per chunk (one task) unless --chunk says otherwise
DEFAULT_CHUNK = 128
#: fault injection for the tests: seconds a task sleeps between flying its chunk and writing it
DELAY_ENV = "BMFCP_CAMPAIGN_TEST_DELAY_S"
#: what must agree for two manifests to be the same campaign
IDENTITY = ("format", "scenario_sha256", "aircraft", "aircraft_sha256", "overrides", "runs", "seed", "dispersions",
            "chunk_size", "bmfcp_version", "jax_version", "numpy_version")
#: the value of an identity field a manifest written before the field existed stands for
_IDENTITY_DEFAULTS = {"overrides": []}
#: Dask retries of a task that raised (a worker that died is rescheduled by the scheduler itself)
RETRIES = 2
#: the longest --connect-timeout [s]: an hour, ample for a scheduler still starting (a cluster's
#: job queue); a longer wait for an address that does not answer is a hang, not a campaign
MAX_CONNECT_TIMEOUT_S = 3600.0
#: the most chunks of a campaign: each has up to four small files in DIR/chunks/ (marker, summary
#: rows, attempts), and the client lists them (--status, --resume); a million chunks of the default
#: 128 runs is 128 million runs
MAX_CHUNKS = 1_000_000


# ----------------------------------------------------------------------------------------------
# files: the layout of DIR, durable writes
# ----------------------------------------------------------------------------------------------

class Layout:
    """The files of a campaign folder."""

    def __init__(self, root):
        self.root = Path(root)
        self.manifest = self.root / MANIFEST
        self.store = self.root / STORE
        self.chunks = self.root / CHUNKS
        self.store_ready = self.chunks / "store.ready"
        self.lock = self.root / ".campaign.lock"

    def marker(self, i: int) -> Path:
        return self.chunks / f"{i:06d}.done"

    def summary(self, i: int) -> Path:
        return self.chunks / f"{i:06d}.summary.csv"

    def attempts(self, i: int) -> Path:
        return self.chunks / f"{i:06d}.attempts"

    def complete(self, n_chunks: int) -> list[int]:
        return [i for i in range(n_chunks) if self.marker(i).exists()]


def _fsync_dir(d: Path):
    try:
        fd = os.open(d, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def write_atomic(path: Path, data: bytes | str):
    """Write ``path`` so that it exists whole or not at all: a temporary file in the same
    folder, flushed and fsynced, renamed over ``path``, the folder fsynced."""
    path = Path(path)
    if isinstance(data, str):
        data = data.encode()
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _fsync_file(p: Path):
    fd = os.open(p, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _tree(p: Path) -> tuple[list, list]:
    """(files, folders) of ``p``: a file, or everything below a folder."""
    if p.is_file():
        return [p], []
    files, dirs = [], []
    if p.is_dir():
        for root, _, names in os.walk(p):
            dirs.append(Path(root))
            files += [Path(root) / n for n in names]
    return files, dirs


def _fsync_all(files, dirs):
    """fsync files, then folders, many at once (one journal commit serves concurrent fsyncs:
    77 files of one F-16 chunk 0.03-0.05 s instead of 0.4-0.8 s one after the other, measured)."""
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(max_workers=16) as ex:
        list(ex.map(_fsync_file, files))
        list(ex.map(_fsync_dir, dirs))


def _fsync_tree(p: Path):
    """fsync a file, or every file and folder below ``p``."""
    _fsync_all(*_tree(p))


def _fsync_store_chunk(store: Path, i: int):
    """fsync the files of chunk ``i`` (along ``run``) of every array of the Zarr store (v3 keys
    ``<array>/c/<i>[/...]``) and their folders."""
    files, dirs = [], []
    for meta in store.rglob("zarr.json"):
        c = meta.parent / "c"
        if c.is_dir():
            f, d = _tree(c / str(i))
            files += f
            dirs += d + [c]
    _fsync_all(files, dirs)


def _append_line(path: Path, line: str):
    with open(path, "a") as f:
        f.write(line)
        f.flush()
        os.fsync(f.fileno())


def _sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_manifest(root, field="--resume") -> dict:
    """The manifest of the campaign in ``root``; InputError if ``root`` is not a campaign."""
    lay = Layout(root)
    allowed = "a folder made by bmfcp batch --workers K or --scheduler ADDRESS (it holds campaign.json)"
    if not lay.root.is_dir():
        raise InputError("no such folder", field=field, value=str(root), allowed=allowed)
    if not lay.manifest.is_file():
        raise InputError("not a campaign folder (no campaign.json)", file=str(lay.manifest), field=field,
                         value=str(root), allowed=allowed)
    try:
        m = json.loads(lay.manifest.read_text())
    except (OSError, ValueError) as e:
        raise InputError(f"cannot read the campaign's manifest: {e}", file=str(lay.manifest), field=field,
                         value=str(root), allowed=allowed) from None
    if not isinstance(m, dict) or m.get("kind") != KIND or m.get("format") != FORMAT:
        raise InputError("not a bmfcp campaign manifest (or of another format)", file=str(lay.manifest),
                         field=field, value=str(root), allowed=allowed + f", format {FORMAT}")
    return check_manifest(m, lay.manifest, field)


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


def _is_sha256(v) -> bool:
    return isinstance(v, str) and len(v) == 64 and all(c in "0123456789abcdef" for c in v)


def _is_texts(v) -> bool:
    return isinstance(v, list) and all(isinstance(x, str) for x in v)


def check_manifest(m: dict, path, option="--resume") -> dict:
    """Every field of a campaign manifest (``DIR/campaign.json``, as :func:`new_manifest` writes
    it) checked as any input file is: present, of its type and within its range; an InputError
    naming the file and the field otherwise (a folder edited by hand, or a file cut short).
    ``option``: the option that named the folder (for the message). Returns ``m``."""
    from bmfcp.boundary.batch import MAX_SEED

    def bad(key, what, allowed=None, missing=False):
        raise InputError(f"{'missing' if missing else what} (the campaign manifest {option} read)", file=str(path),
                         field=key, value=None if missing else m.get(key), allowed=allowed or what)

    required = {
        "scenario": (lambda v: isinstance(v, str) and v != "", "the scenario's name (text)"),
        "scenario_file": (lambda v: isinstance(v, str) and v.strip() != "", "the scenario file's path (text)"),
        "scenario_sha256": (_is_sha256, "the scenario file's SHA-256 (64 lower-case hex digits)"),
        "aircraft": (lambda v: isinstance(v, str) and v != "", "the scenario's aircraft (text)"),
        "aircraft_sha256": (lambda v: v is None or _is_sha256(v), "null or an aircraft file's SHA-256"),
        "runs": (lambda v: _is_int(v) and v >= 1, "a whole number of runs >= 1"),
        "seed": (lambda v: _is_int(v) and 0 <= v <= MAX_SEED, f"a whole number 0 .. {MAX_SEED}"),
        "dispersions": (lambda v: isinstance(v, list), "a list of [name, kind, a, b]"),
        "disperse": (_is_texts, "a list of the --disperse texts"),
        "chunk_size": (lambda v: _is_int(v) and v >= 1, "a whole number of runs per chunk >= 1"),
        "n_chunks": (_is_int, "a whole number of chunks"),
        "bmfcp_version": (lambda v: isinstance(v, str), "text"),
        "jax_version": (lambda v: isinstance(v, str), "text"),
        "numpy_version": (lambda v: isinstance(v, str), "text"),
    }
    optional = {
        "overrides": (_is_texts, "a list of --set PATH=VALUE texts"),
        "plots": (_is_texts, "a list of channel names"),
        "created_utc": (lambda v: isinstance(v, str), "text"),
        "inputs_sha256": (lambda v: v is None or _is_sha256(v), "the trimmed initial state's SHA-256"),
    }
    for key, (ok, what) in required.items():
        if key not in m:
            bad(key, what, missing=True)
        if not ok(m[key]):
            bad(key, f"not {what}")
    for key, (ok, what) in optional.items():
        if key in m and not ok(m[key]):
            bad(key, f"not {what}")
    runs, chunk = m["runs"], m["chunk_size"]
    if chunk > runs:
        bad("chunk_size", "more runs per chunk than the campaign has", allowed=f"1 .. runs ({runs})")
    n_chunks = -(-runs // chunk)
    if m["n_chunks"] != n_chunks:
        bad("n_chunks", "not the number of chunks of its runs", allowed=f"ceil(runs / chunk_size) = {n_chunks}")
    if n_chunks > MAX_CHUNKS:
        bad("n_chunks", "too many chunks", allowed=f"at most {MAX_CHUNKS}")
    kinds = ("normal", "uniform", "constant", "run")
    for i, d in enumerate(m["dispersions"]):
        key = f"dispersions[{i}]"
        if not (isinstance(d, list) and len(d) == 4 and isinstance(d[0], str) and d[0] != "" and d[1] in kinds
                and _is_number(d[2]) and _is_number(d[3])):
            raise InputError(f"not a dispersion (the campaign manifest {option} read)", file=str(path), field=key,
                             value=d, allowed=f"[name, kind ({', '.join(kinds)}), a, b] with finite numbers a, b")
        if (d[1] == "normal" and d[3] < 0) or (d[1] == "uniform" and d[3] < d[2]):
            raise InputError(f"a normal's standard deviation < 0 or a uniform's bounds reversed (the campaign manifest "
                             f"{option} read)", file=str(path), field=key, value=d,
                             allowed="normal: b >= 0; uniform: a <= b")
    if len(m["disperse"]) != len(m["dispersions"]):
        bad("disperse", "not one text per dispersion", allowed=f"{len(m['dispersions'])} texts, as dispersions")
    return m


def check_connect_timeout(value, field="--connect-timeout") -> float:
    """The seconds to wait for a Dask scheduler: finite, > 0, at most :data:`MAX_CONNECT_TIMEOUT_S`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value <= MAX_CONNECT_TIMEOUT_S:
        raise InputError("out of range", field=field, value=value,
                         allowed=f"> 0 and <= {MAX_CONNECT_TIMEOUT_S:g} s (an hour)")
    return float(value)


def _versions() -> dict:
    import importlib.metadata as md

    import jax
    try:
        v = md.version("bmfcp")
    except md.PackageNotFoundError:
        v = "unknown"
    return {"bmfcp_version": v, "jax_version": jax.__version__, "numpy_version": np.__version__}


def _dispersion_list(disp) -> list:
    return [[d.name, d.kind, float(d.a), float(d.b)] for d in disp]


def _dispersions_from(m: dict):
    from bmfcp.boundary.batch import Dispersion
    return [Dispersion(n, k, float(a), float(b)) for n, k, a, b in m["dispersions"]]


def new_manifest(sc, disp, disperse_texts, runs, seed, chunk, overrides=()) -> dict:
    """The manifest of a new campaign (without the digest of its initial state, added after the
    trim); ``overrides``: the ``--set PATH=VALUE`` texts, applied again on ``--resume``."""
    ac = Path(sc.aircraft)
    return {"kind": KIND, "format": FORMAT, "scenario": sc.name, "scenario_file": str(Path(sc.file).resolve()),
            "scenario_sha256": _sha256(sc.file), "aircraft": sc.aircraft,
            "aircraft_sha256": _sha256(ac) if sc.aircraft.endswith(".toml") and ac.is_file() else None,
            "overrides": list(overrides), "runs": int(runs), "seed": int(seed), "dispersions": _dispersion_list(disp),
            "disperse": list(disperse_texts), "chunk_size": int(chunk), "n_chunks": -(-int(runs) // int(chunk)),
            **_versions(), "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "plots": _plot_channels(sc)}


def _differences(a: dict, b: dict) -> dict:
    get = lambda m, k: m.get(k, _IDENTITY_DEFAULTS.get(k))        # noqa: E731
    return {k: {"this": get(a, k), "DIR's": get(b, k)} for k in IDENTITY if get(a, k) != get(b, k)}


def inputs_digest(setup) -> str:
    """SHA-256 of the campaign's trimmed initial state and base controls (what the trim made)."""
    h = hashlib.sha256()
    for a in (setup.c0, setup.u0):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def _plot_channels(sc) -> list:
    names = []
    for x in sc.plots or []:
        names += x if isinstance(x, list) else [x]
    return names or ["altitude_m", "airspeed_mps", "alpha_deg", "theta_deg", "phi_deg"]


# ----------------------------------------------------------------------------------------------
# the store: laid out once by the client, filled one chunk per task
# ----------------------------------------------------------------------------------------------

def _store_form(fds):
    """The file dataset (:func:`bmfcp.boundary.batch.file_dataset`) as the store holds it: text
    (the stop reason) as variable-length UTF-8 strings (Zarr v3 has a specification for these,
    not for numpy's fixed-width ``<U``)."""
    for k in list(fds.variables):
        if fds[k].dtype.kind == "U":
            fds[k] = fds[k].astype(object)
    return fds


def _COMPRESSOR():
    """The store's codec for numbers: lossless, Blosc LZ4 level 5 with byte shuffle. Measured on
    one 128-run F-16 chunk (77 arrays) at load 2: 0.14 - 0.15 s a region write and 65 MB for 512
    runs, against 0.16 - 0.19 s and 76 MB with zarr's default (Zstandard), 0.11 - 0.13 s and
    107 MB uncompressed."""
    from zarr.codecs import BloscCodec
    return BloscCodec(cname="lz4", clevel=5, shuffle="shuffle")


def _stored_values(v: np.ndarray, dtype):
    """``v`` as the store's array of ``dtype`` holds it (what xarray's encoding writes): numbers
    and booleans cast to the stored kind where that loses nothing (a boolean as int8, 0/1),
    text as it is; None for anything else (the caller then leaves it to xarray)."""
    if v.dtype.kind == "O" or v.dtype.kind in "UT":
        return v if not isinstance(dtype, np.dtype) or dtype.kind not in "biufc" else None
    if not isinstance(dtype, np.dtype) or dtype.kind not in "biuf":
        return None
    if v.dtype == dtype:
        return v
    if v.dtype.kind == "b" and dtype.kind in "iu":
        return v.astype(dtype)
    return v.astype(dtype) if np.can_cast(v.dtype, dtype, "safe") else None


def write_region(store: Path, region, start: int, stop: int):
    """Write ``region`` (the chunk's variables along ``run``) into runs ``start .. stop - 1`` of
    the store: every array at once through zarr's asynchronous API (one event loop, the arrays'
    chunks encoded and written concurrently: 0.14 - 0.19 s for a 128-run F-16 chunk of 81
    arrays, against 0.35 - 0.43 s one array after the other through ``Dataset.to_zarr(region=)``).
    The bytes are those of ``to_zarr`` (tests/test_campaign.py compares them); a variable whose
    stored form is not a plain cast sends the whole region through ``to_zarr``."""
    import asyncio
    try:
        from zarr.api import asynchronous as za
        from zarr.core.sync import sync
    except ImportError:                # another zarr layout: the same bytes, the slower way
        region.to_zarr(store, region={"run": slice(start, stop)}, consolidated=False)
        return

    async def open_all():
        g = await za.open_group(store=str(store), mode="r+")
        # (the index coordinate ``run`` was written with the layout; a region write leaves it, as
        # xarray's does)
        return g, {k: await g.getitem(k) for k in region.variables if k not in region.indexes}

    _, arrays = sync(open_all())
    values = {}
    for k, a in arrays.items():
        v = _stored_values(np.asarray(region[k].values), a.dtype)
        if v is None or v.shape[0] != stop - start:
            region.to_zarr(store, region={"run": slice(start, stop)}, consolidated=False)
            return
        values[k] = v

    async def write_all():
        await asyncio.gather(*(arrays[k].setitem(slice(start, stop), v) for k, v in values.items()))

    sync(write_all())


def _lazy(shape, dtype, chunks):
    import dask.array as da
    if dtype == object:
        return da.full(shape, "", dtype=object, chunks=chunks)
    return da.zeros(shape, dtype=dtype, chunks=chunks)


def _chunk_devices():
    """One device per task: the program is the same on every worker, whatever its cores (a run
    axis split over several devices is another program, whose last bits differ)."""
    import jax
    return [jax.devices()[0]]


def _padded_runs(setup, start: int, stop: int, chunk: int):
    """(drawn values of the chunk's runs, simulate_batch arguments of ``chunk`` runs: the chunk's
    runs, the last repeated to fill it)."""
    n = stop - start
    drawn = setup.drawn(start, n)
    idx = np.arange(chunk).clip(max=n - 1)
    return drawn, setup.runs(start, chunk, {k: np.asarray(v)[idx] for k, v in drawn.items()})


def init_store(setup, lay: Layout, chunk: int, manifest: dict):
    """Lay out the Zarr store of all runs (metadata, coordinates; no data) from the structure of
    one chunk (:func:`simulate_batch` ``shapes_only``: traced, not compiled)."""
    import xarray as xr

    from bmfcp.boundary.batch import file_dataset, simulate_batch
    n = setup.n_runs
    _, kw = _padded_runs(setup, 0, min(chunk, n), chunk)
    ds = simulate_batch(setup.aircraft, kw.pop("initials"), chunk_size=chunk, devices=_chunk_devices(),
                        shapes_only=True, **kw)
    fds = _store_form(file_dataset(setup.label(ds)))
    data, coords = {}, {}
    for name, var in fds.data_vars.items():
        assert var.dims[0] == "run", name
        shape = (n,) + var.shape[1:]
        data[name] = (var.dims, _lazy(shape, var.dtype, (chunk,) + var.shape[1:]), var.attrs)
    for name, c in fds.coords.items():
        if name == "run":
            coords[name] = ("run", np.arange(n), c.attrs)
        elif c.dims and c.dims[0] == "run":
            coords[name] = (c.dims, _lazy((n,) + c.shape[1:], c.dtype, (chunk,) + c.shape[1:]), c.attrs)
        else:
            coords[name] = (c.dims, c.values, c.attrs)
    attrs = dict(fds.attrs)
    attrs.update({"campaign_runs": n, "campaign_chunk_size": chunk, "campaign_scenario_sha256":
                  manifest["scenario_sha256"], "campaign_bmfcp_version": manifest["bmfcp_version"]})
    template = xr.Dataset(data, coords=coords, attrs=attrs)
    encoding = {k: {"chunks": (chunk,) + template[k].shape[1:]} for k in template.variables
                if template[k].dims and template[k].dims[0] == "run"}
    for k, enc in encoding.items():             # numbers: Blosc LZ4 with byte shuffle (a Zarr v3 core codec)
        if template[k].dtype != object:
            enc["compressors"] = [_COMPRESSOR()]
    import warnings
    with warnings.catch_warnings():      # the text variable's dtype is read from its (empty) template values
        warnings.filterwarnings("ignore", message=".*dask array with dtype=object.*")
        template.to_zarr(lay.store, mode="w", compute=False, consolidated=False, encoding=encoding)
    _fsync_tree(lay.store)
    write_atomic(lay.store_ready, "1\n")


def open_store(root):
    """The campaign's store as a lazy ``xarray.Dataset`` (dask arrays; nothing loaded)."""
    import xarray as xr
    return xr.open_zarr(Layout(root).store, consolidated=False)


# ----------------------------------------------------------------------------------------------
# the task
# ----------------------------------------------------------------------------------------------

class _AllCores:
    """``--workers`` given without a number: a local cluster of one worker per core (a sentinel
    that no number given on the command line can be, -1 included)."""

    def __repr__(self):
        return "one per core"


ALL_CORES = _AllCores()

_SETUPS: dict = {}
_CONFIGURED = {"done": False}
_PROCESS_LOCK = threading.Lock()       # the setup and the configuration, once per process
_FLIGHTS: dict = {}                    # "slots": the semaphore of the chunks flying at once here


def _configure_once():
    with _PROCESS_LOCK:
        if not _CONFIGURED["done"]:
            from bmfcp.boundary.config import configure
            configure()
            _CONFIGURED["done"] = True


def _setup_from(payload: bytes, digest: str):
    """The setup of the payload whose SHA-256 is ``digest``, unpickled once per worker process
    (so every chunk of the campaign reuses one aircraft object, and one compiled program)."""
    with _PROCESS_LOCK:
        setup = _SETUPS.get(digest)
        if setup is None:
            import cloudpickle
            setup = cloudpickle.loads(payload)
            _SETUPS.clear()            # one campaign at a time per worker
            _SETUPS[digest] = setup
        return setup


def flight_slots(nthreads: int) -> int:
    """How many chunks a worker process with ``nthreads`` task threads flies at once: all but
    one of its threads, at least one. With two threads (``--workers``' local cluster, or
    ``dask worker --nthreads 2``) one chunk flies while the chunk flown before it is written
    (the store's region, the summary rows, fsync, the marker), so the write costs no flying time;
    with one thread a task flies and then writes, as before."""
    return max(1, int(nthreads) - 1)


def _flight_semaphore():
    """This process's semaphore of :func:`flight_slots` (the Dask worker's thread count; one
    outside a worker)."""
    with _PROCESS_LOCK:
        sem = _FLIGHTS.get("slots")
        if sem is None:
            try:
                from distributed import get_worker
                nthreads = get_worker().state.nthreads
            except Exception:          # noqa: BLE001 - not in a Dask worker: one task at a time
                nthreads = 1
            sem = _FLIGHTS["slots"] = threading.BoundedSemaphore(flight_slots(nthreads))
        return sem


def setup_payload(setup) -> tuple[bytes, str]:
    """(the setup pickled for the workers, its SHA-256: the key of a worker's cached setup)."""
    import cloudpickle
    payload = cloudpickle.dumps(setup)
    return payload, hashlib.sha256(payload).hexdigest()


def _identity(x):
    return x


def run_chunk(payload: bytes, digest: str, root: str, i: int, start: int, stop: int, chunk: int) -> dict:
    """Fly chunk ``i`` (runs ``start .. stop - 1``) of the campaign in ``root`` and write it:
    the store's region, the summary rows, fsync, then the completion marker (atomically).
    Returns the marker's content; a chunk already complete is not flown again."""
    _configure_once()                          # before the first JAX computation of this process
    lay = Layout(root)
    marker = lay.marker(i)
    if marker.exists():
        return {**json.loads(marker.read_text()), "skipped": True}
    host, pid = socket.gethostname(), os.getpid()
    _append_line(lay.attempts(i), f"{time.time():.6f} {host} {pid} start\n")
    setup = _setup_from(payload, digest)
    from bmfcp.boundary.batch import file_dataset, simulate_batch, summary_table, trace_count
    from bmfcp.motion.system import Stop
    n = stop - start
    # the flight holds one of the process's flight slots, released as soon as the compiled program
    # has run: assembling and writing this chunk then overlaps the next chunk's flight
    slots, held = _flight_semaphore(), [True]

    def flown():
        if held[0]:
            held[0] = False
            slots.release()
    slots.acquire()
    try:
        t0 = time.perf_counter()
        drawn, kw = _padded_runs(setup, start, stop, chunk)
        ds = simulate_batch(setup.aircraft, kw.pop("initials"), chunk_size=chunk, devices=_chunk_devices(),
                            on_flown=flown, **kw)
        t1 = time.perf_counter()
    finally:
        flown()
    ds = ds.isel(run=slice(0, n))
    ds = ds.assign_coords(run=("run", np.arange(start, stop), ds["run"].attrs))
    setup.label(ds)
    delay = float(os.environ.get(DELAY_ENV, "0") or 0)
    if delay > 0:
        time.sleep(delay)
    t2 = time.perf_counter()
    fds = _store_form(file_dataset(ds))
    region = fds.drop_vars([k for k in fds.variables if not fds[k].dims or fds[k].dims[0] != "run"])
    write_region(lay.store, region, start, stop)
    _fsync_store_chunk(lay.store, i)
    table = summary_table(ds, drawn)
    table["run"] = np.arange(start, stop)
    write_atomic(lay.summary(i), table.to_csv(index=False, float_format="%.10g"))
    stops = np.asarray(ds["stop_code"].values)
    info = {"chunk": i, "start": start, "stop": stop, "host": host, "pid": pid, "finished_unix": time.time(),
            "diverged": int(np.sum(stops == Stop.DIVERGED)), "traces_in_process": trace_count(),
            "fly_s": t1 - t0, "write_s": time.perf_counter() - t2,
            "stops": {str(int(k)): int(np.sum(stops == k)) for k in np.unique(stops)}}
    write_atomic(marker, json.dumps(info) + "\n")
    _append_line(lay.attempts(i), f"{time.time():.6f} {host} {pid} done\n")
    return info


# ----------------------------------------------------------------------------------------------
# the client: progress, executors
# ----------------------------------------------------------------------------------------------

class Progress:
    """Runs done, runs/s, ETA on ``stream`` (stderr): one line rewritten on a terminal, a line
    every ``every`` seconds otherwise."""

    def __init__(self, total: int, done: int = 0, stream=None, every: float = 5.0):
        self.total, self.done, self.start_done = total, done, done
        self.stream = stream if stream is not None else sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.monotonic()
        self.every, self.last = every, -1e9
        self.show(force=True)

    def add(self, runs: int):
        self.done += runs
        self.show(force=self.done >= self.total)

    def text(self) -> str:
        el = time.monotonic() - self.t0
        rate = (self.done - self.start_done) / el if el > 0 else 0.0
        left = self.total - self.done
        eta = f"{int(left / rate // 3600)}:{int(left / rate % 3600 // 60):02d}:{int(left / rate % 60):02d}" \
            if rate > 0 else "--:--:--"
        return (f"campaign: {self.done}/{self.total} runs ({100 * self.done / max(self.total, 1):.0f} %), "
                f"{rate:.3g} runs/s, ETA {eta}")

    def show(self, force=False):
        now = time.monotonic()
        if self.tty:
            self.stream.write("\r" + self.text() + "\x1b[K")
            self.stream.flush()
        elif force or now - self.last >= self.every:
            self.stream.write(self.text() + "\n")
            self.stream.flush()
            self.last = now

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


class _Lock:
    """An exclusive lock on the campaign folder for one client (fcntl.flock; released by the
    system if the client dies)."""

    def __init__(self, lay: Layout):
        self.path = lay.lock
        self.fd = None

    def __enter__(self):
        import fcntl
        self.fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self.fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(self.fd)
            self.fd = None
            raise InputError("another bmfcp client is running this campaign", file=str(self.path),
                             field="--out/--resume", value=str(self.path.parent)) from None
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            os.close(self.fd)


def _connect(address: str, timeout: float):
    from distributed import Client
    try:
        client = Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        raise InputError(f"cannot reach the Dask scheduler within {timeout:g} s ({type(e).__name__}: {e})",
                         field="--scheduler", value=address,
                         allowed="the address of a running Dask scheduler, e.g. tcp://127.0.0.1:8786") from None
    return client


def _local_cluster(n_workers: int):
    import logging

    from distributed import Client, LocalCluster
    for name in ("distributed", "distributed.scheduler", "distributed.nanny", "distributed.core"):
        logging.getLogger(name).setLevel(logging.WARNING)      # the cluster's own INFO lines (start, close)
    cluster = LocalCluster(n_workers=n_workers, threads_per_worker=2, processes=True, memory_limit=0,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return cluster, Client(cluster)


def _dashboard(client) -> str | None:
    try:
        services = client.scheduler_info().get("services", {})
    except Exception:          # noqa: BLE001 - no dashboard to show
        return None
    return client.dashboard_link if "dashboard" in services else None


def _run_tasks(client, payload, digest, lay, todo, manifest, progress, say):
    """Run the chunks ``todo``; returns {chunk: error text} of those that failed."""
    n, chunk = manifest["runs"], manifest["chunk_size"]
    failed = {}
    bounds = {i: (i * chunk, min((i + 1) * chunk, n)) for i in todo}
    if client is None:                               # --workers 0: in this process, one after the other
        for i in todo:
            start, stop = bounds[i]
            try:
                run_chunk(payload, digest, str(lay.root), i, start, stop, chunk)
                progress.add(stop - start)
            except InputError:
                raise
            except Exception as e:  # noqa: BLE001 - reported, the other chunks go on
                failed[i] = f"{type(e).__name__}: {e}"
        return failed
    from distributed import as_completed
    tag = uuid.uuid4().hex[:8]
    pf = client.submit(_identity, payload, key=f"bmfcp-setup-{digest[:12]}-{tag}", pure=False)
    futures = {}
    for i in todo:
        start, stop = bounds[i]
        f = client.submit(run_chunk, pf, digest, str(lay.root.resolve()), i, start, stop, chunk,
                          key=f"bmfcp-chunk-{i:06d}-{tag}", retries=RETRIES, pure=False)
        futures[f] = i
    for f in as_completed(list(futures)):
        i = futures[f]
        start, stop = bounds[i]
        try:
            f.result()
            progress.add(stop - start)
        except Exception as e:  # noqa: BLE001 - reported, the other chunks go on
            failed[i] = f"{type(e).__name__}: {e}"
            say(f"bmfcp: chunk {i} (runs {start}..{stop - 1}) failed: {failed[i]}")
        f.release()
    pf.release()
    return failed


# ----------------------------------------------------------------------------------------------
# the end: summary.csv, summary.json, plots, from the store
# ----------------------------------------------------------------------------------------------

def _join_summaries(lay: Layout, n_chunks: int) -> str:
    parts = []
    for i in range(n_chunks):
        text = lay.summary(i).read_text()
        head, _, body = text.partition("\n")
        if not parts:
            parts.append(head + "\n")
        elif head + "\n" != parts[0]:
            raise RuntimeError(f"chunk {i}'s summary has other columns than chunk 0's")
        parts.append(body)
    return "".join(parts)


def _run_level_si(store):
    """The store's per-run variables back in SI names and units (for the printed summary)."""
    import xarray as xr

    from bmfcp.boundary.results import display_name
    data = {}
    for name, var in store.data_vars.items():
        if var.dims != ("run",) or name.startswith("final_state."):
            continue
        si = var.attrs.get("si_name", name)
        f = display_name(si)[1] if "si_name" in var.attrs else 1.0
        attrs = dict(var.attrs)
        for a in ("data_min", "data_max"):
            if a in attrs and f != 1.0:
                attrs[a] = float(attrs[a]) / f
        data[si] = (("run",), np.asarray(var.values) / f if f != 1.0 else np.asarray(var.values), attrs)
    return xr.Dataset(data, coords={"run": store["run"].values}, attrs=dict(store.attrs))


def envelopes(store, channels):
    """Per output sample, over all runs: mean, std, min, max of each ``(run, time)`` channel
    (dask reductions over the store's chunks: no time history is loaded whole)."""
    import dask
    lazy = {}
    for ch in channels:
        if ch in store and store[ch].dims == ("run", "time") and store[ch].dtype.kind == "f":
            v = store[ch].data
            lazy[ch] = (dask.array.nanmean(v, axis=0), dask.array.nanstd(v, axis=0),
                        dask.array.nanmin(v, axis=0), dask.array.nanmax(v, axis=0))
    (computed,) = dask.compute(lazy) if lazy else ({},)
    return {ch: dict(zip(("mean", "std", "min", "max"), (np.asarray(x) for x in vals)))
            for ch, vals in computed.items()}


def _plot_envelopes(env, time_s, path: Path, title: str):
    """Per plotted channel (display units), the runs' min..max band, mean +- std and mean."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bmfcp.boundary.plotting import unit_of
    if not env:
        return None
    fig, axes = plt.subplots(len(env), 1, figsize=(8, 2.2 * len(env)), sharex=True, squeeze=False)
    for ax, (ch, e) in zip(axes[:, 0], env.items()):
        ax.fill_between(time_s, e["min"], e["max"], color="0.85", label="min..max")
        ax.fill_between(time_s, e["mean"] - e["std"], e["mean"] + e["std"], color="tab:blue", alpha=0.35,
                        label="mean +- std")
        ax.plot(time_s, e["mean"], color="tab:blue", lw=1.0, label="mean")
        ax.set_ylabel(f"{ch}\n[{unit_of(ch)}]", fontsize=8)
        ax.ticklabel_format(axis="y", useOffset=False)       # (an altitude read as 2000, not +1e3 and 0.8)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8)
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def finish(root, manifest: dict, say=print, sc=None) -> int:
    """The end of a complete campaign: check every run is there once, write ``summary.csv`` (the
    chunks' rows in run order), ``summary.json`` (stop counts, statistics of the summary columns,
    the envelope of the plotted channels, from the store through dask) and
    ``plots/envelopes.png``; for a carrier landing (the scenario ``sc`` has ``[summary] kind =
    "touchdown"``) also the landing statistics, as ``bmfcp batch`` in one process writes them
    (``carrier_env.batch_landing_statistics``: the touchdown columns of ``summary.csv``,
    ``landing_summary.json``, ``plots/landing.png``). Returns 1 if a run diverged, else 0."""
    import io

    import pandas as pd

    from bmfcp.boundary.batch import format_summary
    lay = Layout(root)
    n, n_chunks = manifest["runs"], manifest["n_chunks"]
    text = _join_summaries(lay, n_chunks)
    table = pd.read_csv(io.StringIO(text))
    store = open_store(root)
    runs = np.asarray(store["run"].values)
    if not (np.array_equal(runs, np.arange(n)) and np.array_equal(table["run"].values, np.arange(n))):
        raise RuntimeError("the campaign's runs are not each there once (store or summary rows)")
    if not bool(store["valid"].isel(time=0).astype(bool).all().compute()):
        raise RuntimeError("a run's first sample is missing from the store although its chunk is complete")
    landing_text = None
    if sc is not None and sc.extra.get("kind") == "touchdown":
        from bmfcp.boundary.carrier_env import batch_landing_statistics
        table, landing_text = batch_landing_statistics(store, table, sc, lay.root)
        text = table.to_csv(index=False, float_format="%.10g")
    write_atomic(lay.root / "summary.csv", text)
    env = envelopes(store, manifest.get("plots") or [])
    plot = _plot_envelopes(env, np.asarray(store["time"].values), lay.root / "plots" / "envelopes.png",
                           f"{manifest['scenario']}: {n} runs")
    num = table.drop(columns=["run", "stop_code"]).select_dtypes("number")
    stats = num.describe().T[["mean", "std", "min", "max"]]
    counts = {str(k): int(v) for k, v in table["stop_reason"].value_counts().items()}
    summary = {"scenario": manifest["scenario"], "runs": n, "seed": manifest["seed"],
               "dispersions": manifest["disperse"], "overrides": manifest.get("overrides", []),
               "chunk_size": manifest["chunk_size"], "stops": counts,
               "diverged": int((table["stop_code"] == 2).sum()),
               "statistics": {c: {k: (None if not np.isfinite(v) else float(v)) for k, v in row.items()}
                              for c, row in stats.iterrows()},
               "envelopes": {ch: {k: [None if not np.isfinite(x) else float(x) for x in v] for k, v in e.items()}
                             for ch, e in env.items()},
               "time_s": [float(t) for t in store["time"].values] if env else [],
               "store": str(lay.store), "plots": [str(plot)] if plot else []}
    write_atomic(lay.root / "summary.json", json.dumps(summary, indent=1) + "\n")
    if say:
        say(format_summary(_run_level_si(store), table, manifest["scenario"]))
        if landing_text:
            say(landing_text)
        say(f"{manifest['scenario']}: {n} runs to {lay.store}, {lay.root / 'summary.csv'} and "
            f"{lay.root / 'summary.json'}")
    return 1 if summary["diverged"] else 0


# ----------------------------------------------------------------------------------------------
# bmfcp batch --workers / --scheduler / --resume / --status
# ----------------------------------------------------------------------------------------------

def status_text(root) -> str:
    m = read_manifest(root, field="--status")
    lay = Layout(root)
    done = lay.complete(m["n_chunks"])
    chunk, n = m["chunk_size"], m["runs"]
    runs_done = sum(min((i + 1) * chunk, n) - i * chunk for i in done)
    tried = [i for i in range(m["n_chunks"]) if lay.attempts(i).exists() and i not in set(done)]
    finished = (lay.root / "summary.csv").exists() and len(done) == m["n_chunks"]
    lines = [f"campaign {lay.root}: scenario {m['scenario']} ({m['scenario_file']}, sha256 {m['scenario_sha256'][:12]}), "
             f"{n} runs in {m['n_chunks']} chunks of {chunk}, seed {m['seed']}, dispersions: "
             f"{'; '.join(m['disperse']) or 'none'}"
             + (f", --set {'; '.join(m['overrides'])}" if m.get("overrides") else "") + f"; bmfcp {m['bmfcp_version']}",
             f"complete: {len(done)} of {m['n_chunks']} chunks, {runs_done} of {n} runs "
             f"({100 * runs_done / n:.1f} %)" + (f"; {len(tried)} chunks started but not complete" if tried else "")]
    if finished:
        lines.append(f"finished: summary in {lay.root / 'summary.csv'} and {lay.root / 'summary.json'}")
    else:
        lines.append(f"not finished: bmfcp batch --resume {lay.root} [--workers K | --scheduler ADDRESS]")
    return "\n".join(lines)


def _check_new_dir(out: Path, manifest: dict):
    lay = Layout(out)
    if lay.manifest.exists():
        try:
            old = json.loads(lay.manifest.read_text())
        except (OSError, ValueError):
            old = {}
        diff = _differences(manifest, old) if isinstance(old, dict) else {"manifest": "unreadable"}
        if diff:
            raise InputError("the folder holds another campaign; nothing was changed", file=str(lay.manifest),
                             field="--out", value=str(out), allowed=f"an empty or new folder (differs in: {diff})")
        raise InputError("the folder holds this campaign already; nothing was changed", file=str(lay.manifest),
                         field="--out", value=str(out), allowed=f"bmfcp batch --resume {out}")
    if lay.store.exists() or lay.chunks.exists():
        raise InputError("the folder holds a Zarr store or chunk files that are not a campaign's; nothing was "
                         "changed", file=str(lay.store), field="--out", value=str(out),
                         allowed="an empty or new folder")


def run_campaign_args(args, progress=print) -> int:
    """``bmfcp batch`` with ``--workers``, ``--scheduler``, ``--resume`` or ``--status``."""
    from bmfcp.boundary.batch import check_batch_arguments, load_batch_scenario, parse_overrides, prepare_batch
    from bmfcp.boundary.runner import prepare_out_dir
    say = progress or (lambda *_: None)
    if args.status is not None:
        for k in ("resume", "scenario", "workers", "scheduler"):
            if getattr(args, k) is not None:
                raise InputError("--status takes only the campaign folder", field=f"--status with {k}",
                                 value=getattr(args, k))
        say(status_text(args.status))
        return 0
    if args.workers is not None and args.scheduler is not None:
        raise InputError("give one of --workers and --scheduler", field="--workers/--scheduler",
                         value=f"{args.workers} / {args.scheduler}")
    if args.workers is not None and args.workers is not ALL_CORES and args.workers < 0:
        raise InputError("must be a whole number >= 0 (0: in this process, without Dask)", field="--workers",
                         value=args.workers)
    if args.format != "netcdf":
        raise InputError("a campaign writes a Zarr store (DIR/batch.zarr)", field="--format", value=args.format,
                         allowed="netcdf (the default; without --workers/--scheduler) or no --format")
    check_connect_timeout(args.connect_timeout)
    if args.resume is not None:
        for k, v in (("SCENARIO", args.scenario), ("--runs", args.runs), ("--chunk", args.chunk),
                     ("--out", args.out)):
            if v is not None:
                raise InputError("--resume takes the campaign's own settings from DIR/campaign.json", field=k,
                                 value=v, allowed="--resume DIR [--workers K | --scheduler ADDRESS]")
        if args.disperse or args.seed != 0:
            raise InputError("--resume takes the campaign's own settings from DIR/campaign.json",
                             field="--disperse/--seed", value=args.disperse or args.seed)
        if getattr(args, "overrides", None):
            raise InputError("--resume takes the campaign's own settings from DIR/campaign.json (its --set "
                             "values too)", field="--set", value=args.overrides,
                             allowed="--resume DIR [--workers K | --scheduler ADDRESS]")
        out = Path(args.resume)
        manifest = read_manifest(out)
        from bmfcp.boundary.output_paths import check_writable
        check_writable(out, field="--resume", kind="folder", what="the campaign folder")
        overrides = list(manifest.get("overrides", []))
        sc = load_batch_scenario(manifest["scenario_file"], parse_overrides(overrides))
        if _sha256(sc.file) != manifest["scenario_sha256"]:
            raise InputError("the scenario file has changed since the campaign started", file=str(sc.file),
                             field="scenario_sha256", value=_sha256(sc.file), allowed=manifest["scenario_sha256"])
        disp = _dispersions_from(manifest)
        now = {**manifest, **_versions()}
        diff = _differences(now, manifest)
        if diff:
            raise InputError("this installation differs from the campaign's (its results would not be the same "
                             "bits)", file=str(Layout(out).manifest), field="versions", value=diff)
        runs, seed, chunk = manifest["runs"], manifest["seed"], manifest["chunk_size"]
    else:
        if args.scenario is None:
            raise InputError("required (a built-in scenario name or a scenario TOML)", field="SCENARIO")
        disp = check_batch_arguments(args)
        overrides = list(getattr(args, "overrides", ()))
        sc = load_batch_scenario(args.scenario, parse_overrides(overrides))
        out = Path(args.out or Path("out") / f"{sc.name}-batch")
        runs, seed = args.runs, args.seed
        chunk = min(args.chunk or DEFAULT_CHUNK, runs)
        if -(-runs // chunk) > MAX_CHUNKS:
            raise InputError("too many chunks", field="--runs/--chunk", value=f"{runs} runs in chunks of {chunk}",
                             allowed=f"at most {MAX_CHUNKS} chunks (a larger --chunk)")
        from bmfcp.boundary.output_paths import check_writable
        check_writable(out, field="--out", kind="folder", what="the campaign folder")   # (before any connection)
        manifest = new_manifest(sc, disp, args.disperse, runs, seed, chunk, overrides)
        _check_new_dir(out, manifest)
    lay = Layout(out)
    client = cluster = None
    if args.scheduler is not None:
        client = _connect(args.scheduler, args.connect_timeout)         # before the trim: fail fast
    try:
        if args.resume is None:
            prepare_out_dir(out, field="--out", files=(out / MANIFEST, out / "summary.csv"))
        with _Lock(lay):
            if args.resume is None:
                _check_new_dir(out, manifest)          # again, holding the lock: no other client got here first
            setup = prepare_batch(sc, disp, runs, seed, memory_runs=chunk, overrides=overrides)
            digest = inputs_digest(setup)
            if args.resume is None:
                manifest["inputs_sha256"] = digest
                lay.chunks.mkdir(parents=True, exist_ok=True)
                write_atomic(lay.manifest, json.dumps(manifest, indent=1) + "\n")
            elif manifest.get("inputs_sha256") != digest:
                raise InputError("the trimmed initial state computed now differs from the campaign's (another "
                                 "aircraft file or model?)", file=str(lay.manifest), field="inputs_sha256",
                                 value=digest, allowed=manifest.get("inputs_sha256"))
            lay.chunks.mkdir(parents=True, exist_ok=True)
            if not lay.store_ready.exists():
                init_store(setup, lay, chunk, manifest)
            n_chunks = manifest["n_chunks"]
            done = lay.complete(n_chunks)
            todo = [i for i in range(n_chunks) if i not in set(done)]
            runs_done = sum(min((i + 1) * chunk, runs) - i * chunk for i in done)
            if args.resume is not None:
                say(f"resuming {out}: {len(done)} of {n_chunks} chunks complete, {len(todo)} to run")
            failed = {}
            if todo:
                if args.scheduler is None and args.workers != 0:
                    from bmfcp.boundary.config import cores
                    k = cores() if args.workers is None or args.workers is ALL_CORES else args.workers
                    cluster, client = _local_cluster(min(k, len(todo)))
                if client is not None:
                    nw = len(client.scheduler_info().get("workers", {}))
                    link = _dashboard(client)
                    say(f"campaign {manifest['scenario']}: {runs} runs in {n_chunks} chunks of {chunk} on Dask "
                        f"({client.scheduler.address}, {nw} workers)" + (f"; dashboard {link}" if link else ""))
                payload, key = setup_payload(setup)
                bar = Progress(runs, runs_done)
                try:
                    failed = _run_tasks(client, payload, key, lay, todo, manifest, bar, say)
                except KeyboardInterrupt:
                    bar.close()
                    say(f"bmfcp: interrupted; {len(lay.complete(n_chunks))} of {n_chunks} chunks complete and "
                        f"kept; bmfcp batch --resume {out}")
                    raise
                bar.close()
            if failed:
                say(f"bmfcp: {len(failed)} of {n_chunks} chunks failed (their runs are not in the store: "
                    f"chunks {sorted(failed)[:20]}); the complete ones are kept; after fixing the cause: "
                    f"bmfcp batch --resume {out}")
                return 1
            return finish(out, manifest, say=progress, sc=sc)
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


__all__ = ["run_campaign_args", "run_chunk", "finish", "status_text", "open_store", "envelopes", "read_manifest",
           "Layout", "Progress", "DEFAULT_CHUNK"]
