"""``bmfcp serve``: a resident process that has imported bmfcp and JAX, from which each command
forks a fresh process (docs/server.md).

A fresh ``bmfcp`` command spends most of a second importing JAX, Equinox, SciPy and bmfcp
before it computes anything: more than JAX's whole trim. ``bmfcp serve`` imports them once and
then waits on a Unix socket; a later ``bmfcp trim ...`` or ``bmfcp run ...`` in any terminal of
the same user finds the socket, and the server forks a child process that runs the command with
the caller's arguments, working directory, environment, umask and standard streams (passed over
the socket), while the caller waits for its exit status and forwards Ctrl-C to it.

What makes a forked child the process a fresh command would be:

- the server only imports modules: it never starts JAX's backend, compiles, reads a scenario
  or aircraft file, or runs a command itself (checked at start: it refuses to serve if the
  imports started the backend or a thread). Each child starts the backend, configures XLA and
  the caches from the caller's environment, and loads its programs, as a fresh process does;
- a command is served only by a server that would import what the caller would: the same
  Python, the same ``sys.path`` and the same environment variables that are read on import
  (``JAX_*``, ``XLA_*``, ``BMFCP_*``, ``PYTHON*``, ``TF_*``, thread-count variables); a caller
  with another one runs the command itself;
- before each command the server compares every file it has imported (bmfcp's and its
  libraries', size and modification time) with what it imported; if one changed (an edit, an
  upgrade) it refuses, the caller runs the command itself, and the server stops;
- the socket is the user's own (mode 0600, the peer's user id checked).

Anything that goes wrong on the way (no server, a stale socket, a refused request) and the
command runs in the calling process as before. ``BMFCP_SERVER=off`` never uses a server;
``BMFCP_SERVER=<path>`` names the socket (default: ``$XDG_RUNTIME_DIR/bmfcp-server.sock``, else
``~/.cache/bmfcp/server.sock``).
"""
from __future__ import annotations

import hashlib
import json
import os
import signal
import socket
import struct
import sys
from pathlib import Path

SOCKET_ENV = "BMFCP_SERVER"
#: subcommands that a server runs (the others import nothing heavy and run where they are called)
from bmfcp.boundary.cli import _SERVED as SERVED  # noqa: E402  (the cli names them; one list)
#: environment variables read on import by bmfcp, JAX, NumPy or their libraries
_IMPORT_ENV_PREFIXES = ("JAX_", "XLA_", "BMFCP_", "PYTHON", "TF_", "OMP_", "OPENBLAS_", "MKL_", "NUMPY_",
                        "LD_", "CUDA_", "TPU_")
_MAX_HEADER = 16 * 1024 * 1024
#: the longest --idle-minutes: a week (a server idle longer holds its memory for nothing)
MAX_IDLE_MINUTES = 7 * 24 * 60.0
#: Unix sockets, descriptor passing and fork (Linux, tested; not Windows)
_SUPPORTED = hasattr(socket, "AF_UNIX") and hasattr(socket, "send_fds") and hasattr(os, "fork")
_ROOT = Path(__file__).resolve().parents[1]          # the bmfcp package


def default_socket_path() -> Path:
    """The documented default socket: ``$XDG_RUNTIME_DIR/bmfcp-server.sock`` (a folder the
    system made private to the user), else ``~/.cache/bmfcp/server.sock``."""
    run_dir = os.environ.get("XDG_RUNTIME_DIR")
    if run_dir and os.path.isdir(run_dir):
        return Path(run_dir) / "bmfcp-server.sock"
    return Path.home() / ".cache" / "bmfcp" / "server.sock"


def socket_path() -> Path | None:
    """The server's socket: ``$BMFCP_SERVER``, else the default (module doc); None when off."""
    env = os.environ.get(SOCKET_ENV, "").strip()
    if env.lower() == "off":
        return None
    if env:
        return Path(env)
    return default_socket_path()


def check_socket_path(path, field="--socket") -> bool:
    """Check, before anything is imported or made, the path a server is to listen on; an
    InputError naming ``field`` otherwise. Returns whether the socket's folder is to be created
    (the default's only). The server creates the socket and nothing else:

    * something already at ``path`` must be a socket of this user's (a stale one, left by a
      server that died, is replaced; one a server listens on is refused by :func:`serve`);
      a file, a folder or a link there is never touched;
    * the folder must exist, be this user's and private (no access for the group or others,
      mode 0700), so no one else can reach or replace the socket; only the documented default
      folder (:func:`default_socket_path`) may be missing, and is then made, mode 0700."""
    import stat
    from bmfcp.params.errors import InputError
    text = os.fspath(path)
    allowed = ("a socket path in a folder of yours that exists and is private (mode 0700), or the default "
               f"({default_socket_path()}); at it nothing, or a stale socket of yours")
    if not text.strip() or "\0" in text:
        raise InputError("not a socket path", field=field, value=text, allowed=allowed)
    p = Path(os.path.abspath(text))
    if len(os.fsencode(str(p))) > 100:
        raise InputError("socket path too long for a Unix socket", field=field, value=text,
                         allowed="a path of at most 100 bytes")
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        st = None
    except OSError as e:                      # e.g. a path under a file (ENOTDIR)
        raise InputError(f"cannot use the path: {e.strerror or e}", field=field, value=text, allowed=allowed) from None
    if st is not None:
        if not stat.S_ISSOCK(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a link" if stat.S_ISLNK(st.st_mode) else "a file"
            raise InputError(f"{kind} is there, not a socket: bmfcp serve replaces only a stale socket of its own, "
                             "and never removes anything else", field=field, value=text, allowed=allowed)
        if st.st_uid != os.getuid():
            raise InputError("a socket of another user is there", field=field, value=text, allowed=allowed)
    default = Path(os.path.abspath(default_socket_path()))
    folder = p.parent
    try:
        fst = os.stat(folder)
    except FileNotFoundError:
        if p == default:
            return True
        raise InputError("its folder does not exist (bmfcp serve makes no folder but the default's)", field=field,
                         value=text, allowed=allowed) from None
    except OSError as e:
        raise InputError(f"cannot use its folder: {e.strerror or e}", field=field, value=text, allowed=allowed) from None
    if not stat.S_ISDIR(fst.st_mode):
        raise InputError(f"its folder {folder} is not a folder", field=field, value=text, allowed=allowed)
    if p == default:
        return False
    if fst.st_uid != os.getuid() or fst.st_mode & 0o077:
        raise InputError(f"its folder {folder} is not private to you (mode {stat.S_IMODE(fst.st_mode):04o}, owner uid "
                         f"{fst.st_uid}): others could reach or replace the socket", field=field, value=text,
                         allowed=allowed)
    return False


def caller_fingerprint(env) -> str:
    """What decides which code a fresh process would import: the interpreter, ``sys.path`` and
    the environment variables read on import (module doc), as one hash."""
    items = sorted((k, v) for k, v in env.items()
                   if k.startswith(_IMPORT_ENV_PREFIXES) and k not in (SOCKET_ENV, "BMFCP_IN_SERVER"))
    return hashlib.sha256(json.dumps([sys.executable, sys.version, list(sys.path), items]).encode()).hexdigest()


def imported_files() -> tuple:
    """Every imported module's file with its size and modification time: the server's code, as
    it is on disk now (compared with the snapshot taken after its imports)."""
    out = []
    for name, mod in list(sys.modules.items()):
        f = getattr(mod, "__file__", None)
        if not f:
            continue
        try:
            st = os.stat(f)
            out.append((name, f, st.st_size, st.st_mtime_ns))
        except OSError:
            out.append((name, f, -1, -1))
    return tuple(sorted(out))


def _served(argv) -> bool:
    from bmfcp.boundary.cli import _command
    return not any(a in ("-h", "--help") for a in argv) and _command(list(argv)) in SERVED


# ---------------------------------------------------------------------------------------------
# the calling side
# ---------------------------------------------------------------------------------------------

def _read_line(sock, buf: bytearray):
    while b"\n" not in buf:
        chunk = sock.recv(4096)
        if not chunk:
            return None
        buf.extend(chunk)
    i = buf.index(b"\n")
    line = bytes(buf[:i])
    del buf[:i + 1]
    return json.loads(line)


def forward(argv) -> int | None:
    """Run ``bmfcp argv`` in a forked child of a running server and return its exit status;
    None when there is no usable server (then the caller runs the command itself)."""
    if os.environ.get("BMFCP_IN_SERVER") == "1" or not _served(argv) or not _SUPPORTED:
        return None
    path = socket_path()
    if path is None or not path.exists():
        return None
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.connect(str(path))
        umask = os.umask(0o022)
        os.umask(umask)
        header = json.dumps({"argv": list(argv), "cwd": os.getcwd(), "env": dict(os.environ), "umask": umask,
                             "caller": caller_fingerprint(os.environ)}).encode()
        socket.send_fds(sock, [struct.pack("!Q", len(header)) + header], [0, 1, 2])
        buf = bytearray()
        reply = _read_line(sock, buf)
    except (OSError, ValueError):
        sock.close()
        return None
    if not reply or "pid" not in reply:
        sock.close()
        return None
    pid = int(reply["pid"])

    def relay(signum, _frame):
        try:
            os.kill(pid, signum)
        except OSError:
            pass

    old = {s: signal.signal(s, relay) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    try:
        while True:
            try:
                done = _read_line(sock, buf)
                break
            except InterruptedError:
                continue
    except (OSError, ValueError):
        done = None
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        sock.close()
    if not done or "exit" not in done:
        print("bmfcp: error: the server's process for this command ended without an exit status", file=sys.stderr)
        return 1
    return int(done["exit"])


# ---------------------------------------------------------------------------------------------
# the server
# ---------------------------------------------------------------------------------------------

#: what a command imports before it computes (imported once by the server)
WARM_MODULES = ("bmfcp.boundary.cli", "bmfcp.boundary.runner", "bmfcp.boundary.api", "bmfcp.boundary.scenario",
                "bmfcp.boundary.plotting", "bmfcp.boundary.results", "bmfcp.boundary.linear_runner",
                "bmfcp.motion.trim", "bmfcp.motion.linearize", "bmfcp.motion.integrate", "bmfcp.gnc.carrier_design",
                "scipy.linalg")


class ServerError(Exception):
    """The server cannot start (the message says why)."""


def _import_warm_modules():
    import importlib
    for name in WARM_MODULES:
        try:
            importlib.import_module(name)
        except ImportError:
            pass
    try:
        from jax._src import xla_bridge
        started = bool(xla_bridge.backends_are_initialized())
    except Exception:          # noqa: BLE001 - a JAX without this helper: cannot check, so refuse
        started = True
    if started:
        raise ServerError("importing bmfcp started JAX's backend (or it cannot be checked): a forked process "
                          "would share its threads; not serving")
    import threading
    if threading.active_count() != 1:
        raise ServerError(f"importing bmfcp started {threading.active_count() - 1} Python thread(s): a forked "
                          "process would not have them; not serving")


def _peer_uid(conn) -> int | None:
    opt = getattr(socket, "SO_PEERCRED", None)
    if opt is None:
        return None
    _pid, uid, _gid = struct.unpack("3i", conn.getsockopt(socket.SOL_SOCKET, opt, struct.calcsize("3i")))
    return uid


def _receive(conn):
    data, fds, _flags, _addr = socket.recv_fds(conn, 65536, 3)
    if len(data) < 8:
        for fd in fds:
            os.close(fd)
        return None, []
    n = struct.unpack("!Q", data[:8])[0]
    body = bytearray(data[8:])
    if n > _MAX_HEADER:
        for fd in fds:
            os.close(fd)
        return None, []
    while len(body) < n:
        chunk = conn.recv(min(65536, n - len(body)))
        if not chunk:
            break
        body.extend(chunk)
    return json.loads(bytes(body)), fds


_RELAYED = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def _child(listener, wake_r, wake_w, conn, request, fds, others=(), mask=None):
    """In the forked child: become the caller's process and run its command."""
    code = 1
    try:
        for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGCHLD):
            signal.signal(s, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.set_wakeup_fd(-1)
        if mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)     # a relayed signal held: now delivered
        listener.close()
        conn.close()
        for other in others:              # the connections of commands still running
            other.close()
        os.close(wake_r)
        os.close(wake_w)
        for target, fd in zip((0, 1, 2), fds):
            os.dup2(fd, target)
            os.close(fd)
        sys.stdin = open(0, "r", closefd=False)
        sys.stdout = open(1, "w", buffering=1 if os.isatty(1) else -1, closefd=False)
        sys.stderr = open(2, "w", buffering=1, closefd=False, errors="backslashreplace")
        os.chdir(request["cwd"])
        os.umask(int(request["umask"]))
        os.environ.clear()
        os.environ.update(request["env"])
        os.environ["BMFCP_IN_SERVER"] = "1"
        argv = list(request["argv"])
        sys.argv = ["bmfcp"] + argv
        from bmfcp.boundary import cli
        try:
            code = cli.main(argv)
        except SystemExit as e:           # argparse: --help, or a usage error (exit 2)
            code = e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
        import atexit
        atexit._run_exitfuncs()           # what the interpreter does on exit (the child leaves by _exit)
    except KeyboardInterrupt:             # (Ctrl-C before the command's own handler)
        print("bmfcp: interrupted", file=sys.stderr)
        code = 1
    except BaseException:  # noqa: BLE001 - a child never returns into the server's loop
        try:
            print("bmfcp: failed: the served process could not run the command", file=sys.stderr)
        except Exception:   # noqa: BLE001
            pass
        code = 1
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:   # noqa: BLE001
                pass
        os._exit(code if isinstance(code, int) else 1)


def serve(path: Path, idle_s: float = 1800.0, log=print, field="--socket") -> int:
    """Import bmfcp, listen on ``path`` and fork a child per command until ``idle_s`` pass
    without one, the code on disk changes, or SIGTERM / SIGINT. Returns the exit status. The
    path is checked first (:func:`check_socket_path`: an InputError naming ``field``)."""
    import select
    import stat
    import time
    if not _SUPPORTED:
        raise ServerError("this system has no Unix sockets with descriptor passing, or no fork")
    path = Path(path)
    make_folder = check_socket_path(path, field)
    caller = caller_fingerprint(os.environ)
    if _listening(path):
        raise ServerError(f"a server is already listening on {path}")
    _import_warm_modules()
    snapshot = imported_files()
    if make_folder:                      # the default folder only, private
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        os.chmod(path.parent, 0o700)
    if _listening(path):                 # (one that started while this one imported)
        raise ServerError(f"a server is already listening on {path}")
    try:
        st = os.lstat(path)
        if stat.S_ISSOCK(st.st_mode) and st.st_uid == os.getuid():
            path.unlink()                # a socket file left by a server that died: ours, not listening
    except FileNotFoundError:
        pass
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    old_umask = os.umask(0o177)
    try:
        listener.bind(str(path))
    finally:
        os.umask(old_umask)
    listener.listen(16)
    listener.setblocking(False)
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_r, False)
    os.set_blocking(wake_w, False)
    signal.set_wakeup_fd(wake_w)
    stop = []
    signal.signal(signal.SIGCHLD, lambda *_: None)
    signal.signal(signal.SIGTERM, lambda *_: stop.append("SIGTERM"))
    signal.signal(signal.SIGINT, lambda *_: stop.append("SIGINT"))
    children: dict = {}            # pid -> connection waiting for its exit status
    last = time.monotonic()
    log(f"bmfcp server ready on {path} (pid {os.getpid()}); stops after {idle_s:g} s idle, "
        f"on `bmfcp serve --stop` or when a file it imported changes", flush=True)
    reason = "idle"
    try:
        while True:
            while children:
                try:
                    pid, status = os.waitpid(-1, os.WNOHANG)
                except ChildProcessError:
                    break
                if pid == 0:
                    break
                conn = children.pop(pid, None)
                exit_code = os.waitstatus_to_exitcode(status)
                if exit_code < 0:
                    exit_code = 128 - exit_code          # killed by a signal, as a shell reports it
                if conn is not None:
                    try:
                        conn.sendall(json.dumps({"exit": exit_code}).encode() + b"\n")
                    except OSError:
                        pass
                    conn.close()
                last = time.monotonic()
            if stop:
                reason = stop[0]
                break
            timeout = None if children else max(0.0, idle_s - (time.monotonic() - last))
            if timeout == 0.0:
                break
            try:
                ready, _, _ = select.select([listener, wake_r], [], [], timeout)
            except InterruptedError:
                continue
            if wake_r in ready:
                try:
                    while os.read(wake_r, 512):
                        pass
                except BlockingIOError:
                    pass
            if listener not in ready:
                continue
            try:
                conn, _ = listener.accept()
            except BlockingIOError:
                continue
            conn.setblocking(True)
            conn.settimeout(10.0)
            try:
                if _peer_uid(conn) not in (None, os.getuid()):
                    conn.close()
                    continue
                request, fds = _receive(conn)
            except (OSError, ValueError):
                conn.close()
                continue
            if request is None:
                conn.close()
                continue
            if request.get("stop"):
                conn.sendall(b'{"stopped": true}\n')
                conn.close()
                reason = "stop request"
                break
            stale = imported_files() != snapshot
            if stale or request.get("caller") != caller:
                conn.sendall(json.dumps({"refused": "stale code" if stale else "another environment"}).encode() + b"\n")
                conn.close()
                for fd in fds:
                    os.close(fd)
                if stale:
                    reason = "the code it imported changed on disk"
                    break
                continue
            # the caller relays Ctrl-C as soon as it knows the child: held until the child has
            # its own handlers (delivered then), never taken by the server's inherited ones
            held = signal.pthread_sigmask(signal.SIG_BLOCK, _RELAYED)
            pid = os.fork()
            if pid == 0:
                _child(listener, wake_r, wake_w, conn, request, fds, tuple(children.values()), held)
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
            for fd in fds:
                os.close(fd)
            conn.settimeout(None)
            try:
                conn.sendall(json.dumps({"pid": pid}).encode() + b"\n")
            except OSError:
                pass
            children[pid] = conn
            log(f"served pid {pid}: bmfcp {' '.join(request['argv'])}", flush=True)
    finally:
        listener.close()
        try:
            if path.exists() and not _listening(path):
                path.unlink()
        except OSError:
            pass
        for pid, conn in children.items():
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
            conn.close()
        signal.set_wakeup_fd(-1)
        os.close(wake_r)
        os.close(wake_w)
    log(f"bmfcp server on {path} stopped ({reason})", flush=True)
    return 0


def _listening(path: Path) -> bool:
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.connect(str(path))
        return True
    except OSError:
        return False
    finally:
        s.close()


def request_stop(path: Path) -> bool:
    """Ask the server on ``path`` to stop; False when none is listening."""
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        s.connect(str(path))
        header = json.dumps({"stop": True}).encode()
        s.sendall(struct.pack("!Q", len(header)) + header)
        return bool(_read_line(s, bytearray()))
    except (OSError, ValueError):
        return False
    finally:
        s.close()


def spawn(path, log, *, idle_minutes: float = 30.0, env=None, cwd=None, timeout_s: float = 120.0):
    """Start ``bmfcp serve`` on socket ``path`` as a background process (its messages into the
    file ``log``) and return it (a ``subprocess.Popen``) once it listens; raises RuntimeError if
    it does not start within ``timeout_s``. Stop it with ``terminate()`` or :func:`request_stop`."""
    import subprocess
    import time
    log = Path(log)
    env = dict(os.environ if env is None else env)
    env[SOCKET_ENV] = str(path)
    with open(log, "w") as out:
        proc = subprocess.Popen([sys.executable, "-m", "bmfcp.boundary.cli", "serve", "--socket", str(path),
                                 "--idle-minutes", str(idle_minutes)], cwd=cwd, env=env, stdout=out,
                                stderr=subprocess.STDOUT)
    deadline = time.monotonic() + timeout_s
    while "ready on" not in log.read_text():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            proc.wait()
            raise RuntimeError(f"bmfcp serve did not start: {log.read_text()}")
        time.sleep(0.05)
    return proc


def main_serve(args) -> int:
    """``bmfcp serve [--socket PATH] [--idle-minutes M] [--stop | --status]``."""
    from bmfcp.params.errors import InputError
    if args.socket is not None and not str(args.socket).strip():
        raise InputError("empty: no path", field="--socket", value=args.socket,
                         allowed="a socket path (or leave the option out: the default)")
    path = Path(args.socket) if args.socket else socket_path()
    if path is None:
        raise InputError("no socket: BMFCP_SERVER is off", field="BMFCP_SERVER", value="off",
                         allowed="unset (the default socket), or a socket path")
    field = "--socket" if args.socket else SOCKET_ENV if os.environ.get(SOCKET_ENV, "").strip() else "the default socket"
    if len(os.fsencode(str(path))) > 100:
        raise InputError("socket path too long for a Unix socket", field=field, value=str(path),
                         allowed="a path of at most 100 bytes")
    if args.stop:
        if request_stop(path):
            print(f"bmfcp server on {path}: stopped")
            return 0
        print(f"bmfcp: no server listening on {path}")
        return 1
    if args.status:
        up = _listening(path)
        print(f"bmfcp server on {path}: {'listening' if up else 'not running'}")
        return 0 if up else 1
    if not (args.idle_minutes > 0 and args.idle_minutes <= MAX_IDLE_MINUTES):
        raise InputError("out of range", field="--idle-minutes", value=args.idle_minutes,
                         allowed=f"> 0 and <= {MAX_IDLE_MINUTES:g} minutes (a week)")
    check_socket_path(path, field)          # before the imports: nothing at the path is touched if refused
    try:
        return serve(path, idle_s=60.0 * args.idle_minutes, field=field)
    except ServerError as e:
        print(f"bmfcp: failed: {e}", file=sys.stderr)
        return 1


def configure_parser(p):
    """Add the ``bmfcp serve`` arguments to ``p`` (a subparser of the main CLI)."""
    p.add_argument("--socket", default=None, help="the Unix socket (default: $BMFCP_SERVER, else "
                                                  "$XDG_RUNTIME_DIR/bmfcp-server.sock or ~/.cache/bmfcp/server.sock)")
    p.add_argument("--idle-minutes", type=float, default=30.0, help="stop after this long without a command")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--stop", action="store_true", help="stop the running server")
    g.add_argument("--status", action="store_true", help="say whether a server is listening")


__all__ = ["forward", "serve", "spawn", "request_stop", "socket_path", "default_socket_path", "check_socket_path",
           "caller_fingerprint", "imported_files", "main_serve",
           "SERVED", "SOCKET_ENV"]
