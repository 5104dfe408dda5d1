"""A batch in a process that never called bmfcp.configure() says what that costs (issue 27)."""
import subprocess
import sys
import textwrap

import pytest

from bmfcp.boundary.config import cores

SCRIPT = textwrap.dedent("""
    import warnings, sys
    import bmfcp
    if sys.argv[1] == "configured":         # (what the batch's hook reads; no need to fly)
        bmfcp.configure(cache=False)
        from bmfcp.boundary.config import unconfigured_cost
        print("QUIET" if unconfigured_cost() is None else "WARNED")
        sys.exit(0)
    from bmfcp.boundary.batch import simulate_batch
    ac = bmfcp.load_aircraft("brick")
    from bmfcp.boundary.scenario import initial_condition, load_scenario
    tp, c0, u0 = initial_condition(load_scenario("brick-tumble"), ac, bmfcp.trim)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        simulate_batch(ac, c0[None].repeat(2, 0), controls=u0, duration=0.05, dt=0.01)
    print("WARNED" if any(x.category.__name__ == "PerformanceWarning" for x in w) else "QUIET")
    print([str(x.message) for x in w], file=sys.stderr)
""")


def _run(mode):
    r = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, timeout=300,
                       env={**__import__("os").environ, "BMFCP_JAX_CACHE": "off", "XLA_FLAGS": ""})
    assert r.returncode == 0, r.stderr
    return r.stdout.split()[-1], r.stderr


@pytest.mark.skipif(cores() < 2, reason="one core: an unconfigured process loses only the loop option")
def test_unconfigured_batch_warns_and_configured_does_not():
    said, err = _run("bare")
    assert said == "WARNED", err
    assert "bmfcp.configure()" in err and "of the" in err
    said, err = _run("configured")
    assert said == "QUIET", err
