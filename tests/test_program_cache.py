"""Compiled programs kept between processes (motion/program_cache.py): a program loaded from
disk gives the same numbers as the ordinary compiled call, is found again for other numbers,
never for other options or other aircraft data, and a damaged file or an aircraft built in
code falls back to the ordinary call."""
import dataclasses
import shutil

import jax.numpy as jnp
import numpy as np
import pytest

import bmfcp
from bmfcp.motion import program_cache, trim as trim_mod


@pytest.fixture()
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(program_cache, "directory", lambda: tmp_path)
    monkeypatch.setattr(program_cache, "_PROGRAMS", {})
    monkeypatch.setattr(program_cache, "_FAST", {})
    return tmp_path


def _never_traced(*a, **k):
    raise AssertionError("the trim was traced: the program should have come from the file")


def test_program_from_disk_gives_the_compiled_call_numbers(f18, cache_dir, monkeypatch):
    s0 = dict(program_cache.STATS)
    tp = bmfcp.trim(f18, speed=85.0, gamma=-0.03, altitude=300.0)
    assert program_cache.STATS["exported"] == s0["exported"] + 1
    assert len(list(cache_dir.glob("trim-*.jaxexport"))) == 1

    # the ordinary compiled call, with no cache
    ref = bmfcp.trim(dataclasses.replace(f18, fingerprint=None),
                     speed=85.0, gamma=-0.03, altitude=300.0)
    np.testing.assert_allclose(tp.state, ref.state, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(tp.controls, ref.controls, rtol=1e-12, atol=1e-14)

    # as a fresh process: nothing in memory, the Python code must not run again
    program_cache.forget()
    monkeypatch.setattr(trim_mod, "_solve_program", _never_traced)
    monkeypatch.setattr(trim_mod, "_solve", _never_traced)
    again = bmfcp.trim(f18, speed=85.0, gamma=-0.03, altitude=300.0)
    assert program_cache.STATS["loaded"] == s0["loaded"] + 1
    np.testing.assert_array_equal(again.state, tp.state)
    # other numbers: the same program, found in memory
    other = bmfcp.trim(f18, speed=95.0, gamma=0.0, altitude=900.0)
    assert program_cache.STATS["loaded"] == s0["loaded"] + 1 and program_cache.STATS["exported"] == s0["exported"] + 1
    assert other.converged and other.speed == 95.0
    (prog,) = program_cache._PROGRAMS.values()
    assert prog._cache_size() == 1                                     # and not recompiled


def test_keys_separate_options_and_aircraft_data(f18):
    args = lambda mode, speed: (f18, jnp.zeros(9), jnp.asarray(speed), mode, True)
    k = lambda a, fp="x": program_cache.program_key("trim", fp, a)[0]
    assert k(args("throttle", 80.0)) == k(args("throttle", 95.0))        # numbers are arguments
    assert k(args("throttle", 80.0)) != k(args("gamma", 80.0))          # options are not
    assert k(args("throttle", 80.0)) != k(args("throttle", 80.0), fp="y")
    assert k(args("throttle", 80.0)) != k((f18, jnp.zeros(10), jnp.asarray(80.0), "throttle", True))  # shapes


def test_fingerprint_follows_the_data_files(tmp_path):
    src = bmfcp.boundary.assembly.load_spec("f18harv").file
    (tmp_path / "aircraft").mkdir()
    shutil.copy(src, tmp_path / "aircraft" / "f18.toml")
    shutil.copytree(src.parent.parent / "data" / "fa18", tmp_path / "data" / "fa18")
    fp = lambda: bmfcp.load_aircraft(tmp_path / "aircraft" / "f18.toml").fingerprint
    a = fp()
    assert a == bmfcp.load_aircraft("f18harv").fingerprint and a == fp()
    csv = next((tmp_path / "data" / "fa18").glob("*.csv"))
    csv.write_text(csv.read_text() + "\n")
    assert fp() != a


def test_damaged_file_and_aircraft_built_in_code_fall_back(f18, cache_dir):
    bmfcp.trim(f18, speed=82.0, gamma=0.0, altitude=100.0)
    (path,) = cache_dir.glob("trim-*.jaxexport")
    path.write_bytes(b"not a program")
    program_cache.forget()
    s0 = dict(program_cache.STATS)
    tp = bmfcp.trim(f18, speed=82.0, gamma=0.0, altitude=100.0)
    assert tp.converged and program_cache.STATS["exported"] == s0["exported"] + 1
    assert path.read_bytes() != b"not a program"                          # written again

    in_code = dataclasses.replace(f18, fingerprint=None)
    bmfcp.trim(in_code, speed=82.0, gamma=0.0, altitude=100.0)
    assert program_cache.STATS["fallback"] == s0["fallback"] + 1


def test_simulation_from_disk_gives_the_compiled_call_numbers(f18, f18_level_trim, cache_dir, monkeypatch):
    from bmfcp.motion import integrate
    run = lambda ac: bmfcp.simulate(ac, f18_level_trim, duration=2.0, dt=0.01, output_dt=0.1,
                                    inputs={"aileron": bmfcp.motion.inputs.Step(0.5, 0.02)})
    s0 = dict(program_cache.STATS)
    first = run(f18)
    assert program_cache.STATS["exported"] == s0["exported"] + 1
    ref = run(dataclasses.replace(f18, fingerprint=None))
    for ch in ("altitude_m", "phi_rad", "p_radps", "alpha_rad"):
        np.testing.assert_allclose(first[ch], ref[ch], rtol=1e-12, atol=1e-13)
    program_cache.forget()
    monkeypatch.setattr(integrate, "_run_fixed_step", _never_traced)
    again = run(f18)
    assert program_cache.STATS["loaded"] == s0["loaded"] + 1
    np.testing.assert_array_equal(again["phi_rad"], first["phi_rad"])
