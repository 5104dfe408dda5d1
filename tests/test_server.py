"""``bmfcp serve`` (boundary/server.py, docs/server.md): a command served by a forked child of
the resident process is the command a fresh process runs: the same output to the byte, the
same exit status, the same files; a server that could be running other code than the caller's
(another environment, an imported file changed on disk) does not serve it, and the command runs
where it was called. Each test starts its servers on a socket in a fresh folder and stops them.
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from bmfcp.boundary import server

ROOT = Path(__file__).resolve().parents[1]
TRIM = ["trim", "f16", "--speed-mps", "172.42090992", "--altitude-m", "3051.9624", "--json"]


def _env(sock, **more):
    env = dict(os.environ)
    env["BMFCP_SERVER"] = str(sock)
    env.update(more)
    return env


def _bmfcp(args, env, timeout=300):
    return subprocess.run([sys.executable, "-m", "bmfcp.boundary.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _start(sock, log, idle_minutes=10.0):
    return server.spawn(sock, log, idle_minutes=idle_minutes, env=_env(sock), cwd=ROOT)


def _served(log) -> list:
    return [line for line in log.read_text().splitlines() if line.startswith("served pid")]


@pytest.fixture()
def place():
    folder = Path(tempfile.mkdtemp(prefix="bmfcp-srv-", dir="/tmp"))   # (a short path: Unix sockets)
    yield folder / "s.sock", folder / "server.log", folder


@pytest.fixture()
def running(place):
    sock, log, folder = place
    proc = _start(sock, log)
    yield sock, log, folder, proc
    if proc.poll() is None:
        proc.terminate()
        proc.wait(timeout=60)


def test_a_served_trim_prints_what_a_fresh_process_prints(running):
    sock, log, _, _ = running
    served = _bmfcp(TRIM, _env(sock))
    assert len(_served(log)) == 1 and "trim f16" in _served(log)[0]
    local = _bmfcp(TRIM, _env("off"))
    assert served.returncode == local.returncode == 0, served.stderr
    assert served.stdout == local.stdout and served.stderr == local.stderr
    bad = _bmfcp(["trim", "f16", "--speed-mps", "-5"], _env(sock))
    assert len(_served(log)) == 2
    bad_local = _bmfcp(["trim", "f16", "--speed-mps", "-5"], _env("off"))
    assert bad.returncode == bad_local.returncode == 2
    assert bad.stderr == bad_local.stderr and "--speed-mps" in bad.stderr and "> 0" in bad.stderr
    usage = _bmfcp(["run", "--no-such-flag", "x"], _env(sock))          # argparse's own exit 2
    assert usage.returncode == 2 and "unrecognized arguments" in usage.stderr


def test_a_served_run_writes_the_files_a_fresh_process_writes(running):
    sock, log, folder, _ = running
    a, b = folder / "served", folder / "local"
    served = _bmfcp(["run", "brick-tumble", "--out", str(a)], _env(sock))
    local = _bmfcp(["run", "brick-tumble", "--out", str(b)], _env("off"))
    assert served.returncode == local.returncode == 0, served.stderr
    assert any("run brick-tumble" in line for line in _served(log))
    assert served.stdout.replace(str(a), "OUT") == local.stdout.replace(str(b), "OUT")
    for name in ("timeseries.csv", "summary.json", "plots/brick-tumble.png"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    relative = subprocess.run([sys.executable, "-m", "bmfcp.boundary.cli", "run", "brick-tumble", "--out", "rel"],
                              cwd=folder, env=_env(sock), capture_output=True, text=True, timeout=300)
    # (another working folder: another sys.path[0] for `python -m`, so not served, but correct)
    assert relative.returncode == 0 and (folder / "rel" / "timeseries.csv").read_bytes() == \
        (b / "timeseries.csv").read_bytes()


def test_ctrl_c_reaches_the_served_process(running):
    sock, log, _, _ = running
    caller = subprocess.Popen([sys.executable, "-m", "bmfcp.boundary.cli", *TRIM], cwd=ROOT, env=_env(sock),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not _served(log) and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.1)                      # the child is importing or trimming (a served trim: >= 0.4 s)
    caller.send_signal(2)                # SIGINT, as Ctrl-C
    out, err = caller.communicate(timeout=60)
    assert caller.returncode == 1 and "interrupted" in err, (caller.returncode, out, err)
    pid = int(_served(log)[0].split()[2].rstrip(":"))
    deadline = time.monotonic() + 10
    while Path(f"/proc/{pid}").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not Path(f"/proc/{pid}").exists()                                # reaped


def test_another_environment_is_not_served(running):
    sock, log, _, _ = running
    other = _bmfcp(TRIM, _env(sock, JAX_PLATFORMS="cpu"))                  # read by JAX on import
    assert other.returncode == 0 and not _served(log)
    assert other.stdout == _bmfcp(TRIM, _env("off")).stdout
    assert _bmfcp(TRIM, _env(sock)).returncode == 0 and len(_served(log)) == 1   # still serving


def test_a_server_whose_imported_code_changed_stops(running):
    sock, log, _, proc = running
    target = Path(server.__file__)
    st = target.stat()
    try:
        os.utime(target, ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))   # as an edit or an upgrade would
        changed = _bmfcp(TRIM, _env(sock))
    finally:
        os.utime(target, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert changed.returncode == 0 and changed.stdout == _bmfcp(TRIM, _env("off")).stdout
    assert not _served(log)
    assert proc.wait(timeout=30) == 0 and "the code it imported changed" in log.read_text()
    assert not sock.exists()


def test_no_server_or_a_dead_socket_runs_where_called(place):
    sock, _, _ = place
    assert _bmfcp(TRIM, _env(sock)).returncode == 0                         # no socket
    sock.write_text("not a socket")
    dead = _bmfcp(TRIM, _env(sock))
    assert dead.returncode == 0 and '"converged": true' in dead.stdout


def test_one_socket_has_one_server_and_an_idle_server_stops(place):
    sock, log, folder = place
    proc = _start(sock, log)
    second = _bmfcp(["serve", "--socket", str(sock)], _env(sock))
    assert second.returncode == 1 and "already listening" in second.stderr
    status = _bmfcp(["serve", "--socket", str(sock), "--status"], _env(sock))
    assert status.returncode == 0 and "listening" in status.stdout
    stop = _bmfcp(["serve", "--socket", str(sock), "--stop"], _env(sock))
    assert stop.returncode == 0 and proc.wait(timeout=60) == 0 and not sock.exists()
    assert "(stop request)" in log.read_text()
    proc = _start(sock, log, idle_minutes=0.02)                            # 1.2 s
    assert proc.wait(timeout=60) == 0 and "(idle)" in log.read_text()
    assert not sock.exists()
    status = _bmfcp(["serve", "--socket", str(sock), "--status"], _env(sock))
    assert status.returncode == 1 and "not running" in status.stdout
    bad = _bmfcp(["serve", "--socket", str(sock), "--idle-minutes", "-1"], _env(sock))
    assert bad.returncode == 2 and "--idle-minutes" in bad.stderr


def test_a_server_refuses_to_fork_from_a_started_backend():
    """This test process has started JAX's backend (its threads): forking from it is refused."""
    import jax.numpy as jnp
    jnp.zeros(1).block_until_ready()
    with pytest.raises(server.ServerError, match="backend"):
        server._import_warm_modules()
