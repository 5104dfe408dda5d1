"""Controls declared by the aircraft file (issue 12): units, limits, the mixer, trim axes, held
controls, aircraft without a thrust control, and the errors for bad declarations.

The proofs with new aircraft (four throttles, flaps, one elevator, the brick) are in
tests/test_declared_controls.py."""
from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

import bmfcp
from bmfcp.boundary.cli import main as cli_main
from bmfcp.motion.equations import outputs, update_disc_states
from bmfcp.motion.trim import trim
from bmfcp.params.errors import InputError


def _write(tmp_path, text, name="ac.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_the_mixer_gives_symmetric_and_differential_elevator(f18):
    """The F-18 file: elevator = (el + er)/2, elevator_differential = (el - er)/2, the other
    controls to inputs of their own name."""
    u = jnp.asarray([math.radians(-4.0), math.radians(2.0), 0.1, -0.2, 0.7])
    m = f18.force_inputs(u)
    assert set(m) == {"elevator", "elevator_differential", "aileron", "rudder", "throttle"}
    assert float(m["elevator"]) == pytest.approx(math.radians(-1.0), rel=1e-15)
    assert float(m["elevator_differential"]) == pytest.approx(math.radians(-3.0), rel=1e-15)
    assert float(m["aileron"]) == 0.1 and float(m["rudder"]) == -0.2 and float(m["throttle"]) == 0.7


def test_units_come_from_the_declaration(f18, f18_level_trim):
    """Angles are <name>_rad in the outputs and <name>_deg in reports; a setting keeps its name."""
    assert f18.control_units == ("rad", "rad", "rad", "rad", "1")
    c, u = jnp.asarray(f18_level_trim.state), jnp.asarray(f18_level_trim.controls)
    y = outputs(f18, update_disc_states(f18, 0.0, c, u, jnp.zeros(3)), c, u)
    assert {"elevator_left_rad", "elevator_right_rad", "aileron_rad", "rudder_rad", "throttle"} <= set(y)
    d = f18_level_trim.to_dict()
    assert "elevator_left_deg" in d and "throttle" in d and "throttle_deg" not in d


def test_a_setting_named_like_a_surface_is_a_setting(tmp_path):
    """Nothing is decided by a control's name: a 'throttle' declared in degrees is an angle, an
    'aileron' declared with min/max a setting (channels, reports and files follow)."""
    p = _write(tmp_path, 'extends = "f18harv"\nname = "odd"\nremove = ["controls.aileron"]\n'
                         '[controls]\naileron = { min = -1.0, max = 1.0, trim = "roll" }\n')
    ac = bmfcp.load_aircraft(p)
    k = ac.control_index("aileron")
    assert ac.control_units[k] == "1" and ac.controls.channel(k) == "aileron"


def test_a_held_elevator_leaves_pitch_to_the_other_and_roll_to_the_aileron(f18):
    """The right elevator held at -5 deg: the pitch axis has only the left elevator left, which
    takes the symmetric deflection the clean trim needs, (el + er)/2 = de_clean (the F-18 model's
    differential elevator moves the rolling moment only, Cl_differential_elevator; it reaches
    pitch only through the sideslip and aileron it calls for, 0.0001 deg here: 0.01 deg allowed);
    the aileron, on the roll axis, takes the differential's rolling moment: opposite in sign to
    the differential (el - er)/2 > 0 since both roll the same way per unit (Cl_da, Cl_dd > 0)."""
    er = math.radians(-5.0)
    tp = trim(f18, speed=120.0, altitude=1000.0, hold={"elevator_right": er})
    assert tp.converged and tp.control("elevator_right") == er
    el = tp.control("elevator_left")
    de_clean = trim(f18, speed=120.0, altitude=1000.0).control("elevator_left")
    assert abs(0.5 * (el + er) - de_clean) < math.radians(0.01)
    assert 0.5 * (el - er) > 0 and tp.control("aileron") < 0
    assert tp.extra["trim_axes"] == {"pitch": ["elevator_left"], "thrust": ["throttle"], "roll": ["aileron"],
                                     "yaw": ["rudder"]}
    assert tp.extra["held"] == {"elevator_right": pytest.approx(-5.0)}


def test_held_controls_are_checked(f18):
    with pytest.raises(InputError, match=r"no such control.*elevator_left"):
        trim(f18, speed=120.0, hold={"canard": 0.0})
    with pytest.raises(InputError, match=r"hold\.rudder.*outside the limits"):
        trim(f18, speed=120.0, hold={"rudder": math.radians(45.0)})


def test_a_glider_trims_on_its_glide_path(tmp_path):
    """The F-18 with neither throttle nor engines: no control trims thrust, so the trim solves
    the flight-path angle, and in a steady glide the aerodynamic force balances the weight
    alone: tan(gamma) = -D / L = -CD / CL (wings level, no sideslip)."""
    p = _write(tmp_path, 'extends = "f18harv"\nname = "f18_glider"\n'
                         'remove = ["controls.throttle", "forces.engine_left", "forces.engine_right"]\n')
    ac = bmfcp.load_aircraft(p)
    assert "throttle" not in ac.control_names and "thrust" not in ac.controls.trim_axis
    tp = trim(ac, speed=120.0, altitude=2000.0)
    assert tp.converged and tp.mode == "gamma" and tp.gamma < 0
    c, u = jnp.asarray(tp.state), jnp.asarray(tp.controls)
    y = outputs(ac, update_disc_states(ac, 0.0, c, u, jnp.zeros(3)), c, u)
    assert math.tan(tp.gamma) == pytest.approx(-float(y["CD"]) / float(y["CL"]), rel=1e-9)
    with pytest.raises(InputError, match="no control that trims thrust"):
        trim(ac, speed=120.0, throttle=0.5)


def test_four_throttles_on_one_axis_move_together(tmp_path):
    """One engine per throttle, each throttle on the thrust axis with gain 1: the trim sets all
    four equal, at the throttle of the two-engine aircraft, since the four are the F-18's two
    engines each split into two half engines at the same place (same total force and moment)."""
    half = ('[[forces]]\nlabel = "{lab}"\ntype = "engine"\nthrust_max_n = {tmax!r}\nthrust_idle_n = {tidle!r}\n'
            'lapse_exponent = {lapse!r}\nposition_m = {pos}\nthrottle_control = "{inp}"\n')
    base = bmfcp.load_aircraft("f18harv")
    text = ('extends = "f18harv"\nname = "f18_four"\nremove = ["controls.throttle", "forces.engine_left", '
            '"forces.engine_right"]\n[controls]\n')
    for k in range(1, 5):
        text += f'throttle_{k} = {{ min = 0.0, max = 1.0, trim = "thrust" }}\n'
    for k in range(1, 5):
        e = base.forces.by_label("engine_left" if k <= 2 else "engine_right")
        assert float(e.installation_angle) == 0.0
        text += half.format(lab=f"engine_{k}", tmax=float(e.thrust_max_n) / 2, tidle=float(e.thrust_idle_n) / 2,
                            lapse=float(e.lapse_exponent), pos=[float(x) for x in e.r_eng_b], inp=f"throttle_{k}")
    four = bmfcp.load_aircraft(_write(tmp_path, text))
    t2 = trim(base, speed=120.0, altitude=1000.0)
    t4 = trim(four, speed=120.0, altitude=1000.0)
    thr = [t4.control(f"throttle_{k}") for k in range(1, 5)]
    assert max(thr) == min(thr)
    assert thr[0] == pytest.approx(t2.control("throttle"), rel=1e-9)
    assert t4.alpha == pytest.approx(t2.alpha, rel=1e-9)


@pytest.mark.parametrize("controls,field,pattern", [
    ('elevator_left = { min_deg = -24.0, max_deg = 10.5, drives = { elevatr = 0.5 } }',
     "controls.elevator_left.drives.elevatr", "no force model of the aircraft reads"),
    ('canard = { min_deg = -10.0, max_deg = 10.0 }', "controls.canard", "drives no force-model input"),
    ('flap = { min_deg = 0.0, max_deg = 40.0, min = 0.0, max = 1.0 }', "controls.flap", "one pair"),
    ('aileron = { min_deg = -25.0, max_deg = 25.0, trim = "bank" }', "controls.aileron.trim", "bank"),
    ('spoiler = { min_deg = 0.0, max_deg = 40.0, drives = { aileron = 0.5 }, trim_gain = 2.0 }',
     "controls.spoiler.trim_gain",
     "trim_gain without trim"),
    # (within the settings' range, |x| <= 1, but outside this control's own limits)
    ('throttle = { min = 0.0, max = 0.5, default = 0.8 }', "controls.throttle.default", "outside the control"),
    ('throttle = { min = 0.0, max = 1.0, default = 1.5 }', "controls.throttle.default", "out of range"),
    ('aileron = { min_deg = -25.0, max_deg = 25.0, drives = { aileron = 0.0 } }',
     "controls.aileron.drives.aileron", "gain of 0"),
])
def test_bad_control_declarations_name_the_field(tmp_path, controls, field, pattern):
    p = _write(tmp_path, f'extends = "f18harv"\nname = "bad"\n[controls]\n{controls}\n')
    with pytest.raises(InputError) as e:
        bmfcp.load_aircraft(p)
    msg = str(e.value)
    assert str(p) in msg and f"'{field}'" in msg and pattern in msg, msg


def test_remove_names_something_of_the_base(tmp_path):
    p = _write(tmp_path, 'extends = "f18harv"\nname = "bad"\nremove = ["forces.engine_centre"]\n')
    with pytest.raises(InputError, match=r"remove\[0\].*no force table with this label.*forces\.engine_left"):
        bmfcp.load_aircraft(p)
    p = _write(tmp_path, 'extends = "f18harv"\nname = "bad"\nremove = ["controls.canard"]\n')
    with pytest.raises(InputError, match=r"remove\[0\].*names nothing"):
        bmfcp.load_aircraft(p)


def test_cli_trim_hold(capsys):
    """``bmfcp trim --hold``: an angle in degrees, with or without _deg; errors exit 2."""
    assert cli_main(["trim", "f18harv", "--speed-mps", "120", "--altitude-m", "1000", "--hold",
                     "elevator_right_deg=-5", "--json"]) == 0
    import json
    d = json.loads(capsys.readouterr().out)
    assert d["elevator_right_deg"] == pytest.approx(-5.0, abs=1e-12)
    assert d["held"] == {"elevator_right": pytest.approx(-5.0)}
    assert cli_main(["trim", "f18harv", "--speed-mps", "120", "--hold", "throttle_deg=0.5"]) == 2
    assert "is a setting" in capsys.readouterr().err
    assert cli_main(["trim", "f18harv", "--speed-mps", "120", "--hold", "canard=1"]) == 2
    assert "rudder_deg=VALUE" in capsys.readouterr().err


def test_trim_axes_default_to_what_the_driven_inputs_do(tmp_path, f18):
    """Without ``trim`` keys each control trims the axis the force models give the input it
    drives with the largest gain (elevator pitch, aileron roll, rudder yaw, throttle thrust):
    the F-18 file stripped of its trim keys trims exactly as the declared one; ``trim = "none"``
    opts out (the aileron then stays at 0 and the roll axis is not solved)."""
    import re
    from bmfcp.params.aircraft_file import BUILTIN_DIR
    text = re.sub(r', trim = "[a-z]+"', "", (BUILTIN_DIR / "f18harv.toml").read_text())
    assert not re.search(r"^[a-z_]+ = \{[^\n]*trim =", text, flags=re.M)
    ac = bmfcp.load_aircraft(_write(tmp_path, text.replace('name = "f18harv"', 'name = "f18_no_trim_keys"')))
    assert ac.controls.trim_axis == f18.controls.trim_axis == ("pitch", "pitch", "roll", "yaw", "thrust")
    a, b = trim(ac, speed=120.0, altitude=1000.0), trim(f18, speed=120.0, altitude=1000.0)
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(a.controls, b.controls)
    p = _write(tmp_path, 'extends = "f18harv"\nname = "no_roll_trim"\n[controls]\n'
                         'aileron = { min_deg = -25.0, max_deg = 25.0, trim = "none" }\n', "n.toml")
    ac2 = bmfcp.load_aircraft(p)
    assert ac2.controls.trim_axis[ac2.control_index("aileron")] == ""
    tp = trim(ac2, speed=120.0, altitude=1000.0)      # symmetric flight needs no aileron
    assert tp.converged and tp.control("aileron") == 0.0 and "roll" not in tp.extra["trim_axes"]
