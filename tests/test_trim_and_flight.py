"""Trim of the F-18 HARV and open-loop flight from trim."""
import math

import numpy as np
import pytest

import bmfcp
from bmfcp.motion.trim import TrimError


def test_trim_descent_converges(f18):
    tp = bmfcp.trim(f18, speed=80.0, gamma=math.radians(-4.0), altitude=100.0)
    assert tp.converged and tp.residual_norm < 1e-8
    assert tp.gamma == pytest.approx(math.radians(-4.0), abs=1e-12)
    assert tp.theta == pytest.approx(tp.alpha + tp.gamma, abs=1e-12)   # wings level, beta = 0
    assert abs(tp.beta) < 1e-10 and abs(tp.control("aileron")) < 1e-10 and abs(tp.control("rudder")) < 1e-10
    assert tp.control("elevator_left") == tp.control("elevator_right")
    assert 0.0 < tp.control("throttle") < 1.0


def test_trim_balances_forces_by_hand(f18, f18_level_trim):
    """At a level trim lift + thrust sin(alpha) carries the weight (a hand check of Eq. 8-12)."""
    tp = f18_level_trim
    from bmfcp.motion.equations import update_disc_states
    import jax.numpy as jnp
    fc = update_disc_states(f18, 0.0, jnp.asarray(tp.state), jnp.asarray(tp.controls), jnp.zeros(3))
    aero = [f for f in f18.forces.forces if type(f).__name__ == "Aerodynamics"][0]
    C = aero.coefficients_at(fc)
    engines = [f for f in f18.forces.forces if type(f).__name__ == "Engine"]
    T = sum(float(e.thrust(fc)) for e in engines)
    L = float(C.CL) * float(fc.qbar) * float(aero.wing_area)
    D = float(C.CD) * float(fc.qbar) * float(aero.wing_area)
    W = float(f18.mass) * 9.80665
    a = tp.alpha
    assert L + T * math.sin(a) == pytest.approx(W, rel=1e-9)
    assert T * math.cos(a) == pytest.approx(D, rel=1e-9)


def test_level_trim_holds_for_60s(f18, f18_level_trim):
    r = bmfcp.simulate(f18, f18_level_trim, duration=60.0, dt=0.01, output_dt=0.1)
    assert r.time[-1] == pytest.approx(60.0)
    assert np.max(np.abs(r["altitude_m"] - 1000.0)) < 0.5
    assert np.max(np.abs(np.degrees(r["theta_rad"] - f18_level_trim.theta))) < 0.05


def test_unreachable_trim_names_the_constraint(f18):
    with pytest.raises(TrimError, match=r"throttle .* exceeds its maximum 1 by"):
        bmfcp.trim(f18, speed=80.0, gamma=math.radians(60.0), altitude=100.0)
    with pytest.raises(TrimError):
        bmfcp.trim(f18, speed=25.0, gamma=0.0, altitude=100.0)


def test_throttle_fixed_trim_solves_gamma(f18):
    tp = bmfcp.trim(f18, speed=100.0, altitude=500.0, throttle=0.6)
    assert tp.converged and tp.mode == "gamma"
    assert tp.control("throttle") == 0.6
    tp2 = bmfcp.trim(f18, speed=100.0, gamma=tp.gamma, altitude=500.0)
    assert tp2.control("throttle") == pytest.approx(0.6, abs=1e-9)


def test_nonfinite_control_fails_clearly(f18, f18_level_trim):
    from bmfcp.params.errors import InputError
    with pytest.raises(InputError, match="finite"):
        bmfcp.simulate(f18, f18_level_trim, duration=1.0, inputs={"aileron": float("nan")})
    with pytest.raises(InputError, match="finite"):
        bmfcp.simulate(f18, f18_level_trim, duration=1.0, controls=[0, 0, 0, 0, float("inf")])
