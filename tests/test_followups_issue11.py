"""Follow-ups of issue 11: the DAVE-ML model's public breakpoint accessor, no dead
``Aircraft.fingerprint``, one file name per ``bmfcp verify daveml`` error, ``output_grid``
refusing a step that overflows its step count, and the carrier-approach controller's options
checked before the trim."""
import math
import re
from pathlib import Path

import equinox as eqx
import numpy as np
import pytest

import bmfcp
from bmfcp.boundary import assembly
from bmfcp.boundary.cli import main
from bmfcp.motion.aircraft import Aircraft
from bmfcp.motion.integrate import output_grid
from bmfcp.params import daveml
from bmfcp.params.errors import InputError
from bmfcp.params.schema import DATA_DIR
from test_cli_contract_props import quiet_helpers

SRC = Path(bmfcp.__file__).parent


def run_cli(argv, capsys):
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as e:
        rc = e.code
    cap = capsys.readouterr()
    return rc, cap.out + cap.err


# ----------------------------------------------------------------------------------------------
# DAVE-ML: which breakpoints each input indexes, without the private plan
# ----------------------------------------------------------------------------------------------

_HEAD = '<?xml version="1.0"?>\n<DAVEfunc xmlns="http://daveml.org/2010/DAVEML">\n<fileHeader name="t"/>\n'


def _var(vid, extra="", calc=None):
    math_ = (f'<calculation><math xmlns="http://www.w3.org/1998/Math/MathML">{calc}</math></calculation>'
             if calc else "")
    return f'<variableDef name="{vid}" varID="{vid}" units="nd">{math_}{extra}</variableDef>\n'


def _table(name, out, refs, bps, data):
    ivs = "".join(f'<independentVarRef varID="{v}"/>' for v in refs)
    bpr = "".join(f'<bpRef bpID="{b}"/>' for b in bps)
    return (f'<function name="{name}">{ivs}<dependentVarRef varID="{out}"/><functionDefn>'
            f'<griddedTableDef gtID="G{name}"><breakpointRefs>{bpr}</breakpointRefs>'
            f'<dataTable>{data}</dataTable></griddedTableDef></functionDefn></function>\n')


def _three_table_model(tmp_path) -> daveml.Model:
    """x indexes f1 (breakpoints 0..10) and f2 (2..8, with y on -1..1); z indexes f3 only
    through a calculation w = 2 z, so it indexes no table directly."""
    body = (_var("x", "<isInput/>") + _var("y", "<isInput/>") + _var("z", "<isInput/>")
            + _var("w", calc="<apply><times/><cn>2</cn><ci>z</ci></apply>")
            + _var("a", "<isOutput/>") + _var("b", "<isOutput/>") + _var("c", "<isOutput/>")
            + '<breakpointDef bpID="B1"><bpVals>0, 1, 10</bpVals></breakpointDef>'
            + '<breakpointDef bpID="B2"><bpVals>2, 5, 8</bpVals></breakpointDef>'
            + '<breakpointDef bpID="B3"><bpVals>-1, 1</bpVals></breakpointDef>'
            + _table("f1", "a", ["x"], ["B1"], "1, 2, 3")
            + _table("f2", "b", ["x", "y"], ["B2", "B3"], "1, 2, 3, 4, 5, 6")
            + _table("f3", "c", ["w"], ["B1"], "1, 2, 3"))
    p = tmp_path / "three.dml"
    p.write_text(_HEAD + body + "</DAVEfunc>\n")
    return daveml.load(p)


def test_input_breakpoints_are_public(tmp_path):
    m = _three_table_model(tmp_path)
    bps = m.input_breakpoints()
    assert set(bps) == {"x", "y"}                         # z reaches a table only through w
    assert [np.asarray(m.arrays[k]).tolist() for k in bps["x"]] == [[0, 1, 10], [2, 5, 8]]
    assert [np.asarray(m.arrays[k]).tolist() for k in bps["y"]] == [[-1, 1]]
    rng = {k: (float(lo), float(hi)) for k, (lo, hi) in m.input_breakpoint_ranges().items()}
    assert rng == {"x": (2.0, 8.0), "y": (-1.0, 1.0)}     # the range every table has data for
    # the breakpoints are pytree leaves: the ranges work on traced arrays too
    traced = eqx.filter_jit(lambda mm: mm.input_breakpoint_ranges())(m)
    assert {k: (float(a), float(b)) for k, (a, b) in traced.items()} == rng


def test_f16_input_ranges_are_its_breakpoints():
    """F16_aero.dml: alpha -10..45 deg, elevator -24..24 deg (file units); beta's tables take
    |beta| (a calculation) or BETA2 -30..30 deg."""
    m = daveml.load(DATA_DIR / "f16" / "F16_aero.dml")
    rng = {k: (float(lo), float(hi)) for k, (lo, hi) in m.input_breakpoint_ranges().items()}
    assert rng["angleOfAttack"] == (-10.0, 45.0)
    assert rng["elevatorDeflection"] == (-24.0, 24.0)
    assert rng["angleOfSideslip"] == (-30.0, 30.0)


def test_force_models_do_not_read_the_private_plan():
    for rel in ("forces/aero/daveml_aero.py", "forces/propulsion_daveml.py"):
        assert "_plan" not in (SRC / rel).read_text(), rel


# ----------------------------------------------------------------------------------------------
# Aircraft.fingerprint: dead state, removed
# ----------------------------------------------------------------------------------------------

def test_aircraft_has_no_fingerprint():
    """The program cache identifies programs by value (docs/program_cache.md); nothing reads
    a fingerprint any more."""
    assert "fingerprint" not in {f.name for f in __import__("dataclasses").fields(Aircraft)}
    assert not hasattr(bmfcp.load_aircraft("brick"), "fingerprint")
    assert not hasattr(assembly, "fingerprint")


# ----------------------------------------------------------------------------------------------
# bmfcp verify daveml: the file named once
# ----------------------------------------------------------------------------------------------

def _nan_prop(tmp_path) -> Path:
    text = (DATA_DIR / "f16" / "F16_prop.dml").read_text()
    i = text.index("<dataTable>") + len("<dataTable>")
    j = text.index(",", i)
    p = tmp_path / "nan_prop.dml"
    p.write_text(text[:i] + " NaN" + text[j:])
    return p


@pytest.mark.parametrize("make, pattern", [
    (_nan_prop, r"griddedTableDef 'T_IDLE table': value 1 is 'NaN'"),
    (lambda d: (d / "broken.dml", (d / "broken.dml").write_text("<DAVEfunc"))[0], r"not well-formed XML"),
])
def test_verify_daveml_names_the_file_once(tmp_path, capsys, make, pattern):
    p = make(tmp_path)
    rc, out = run_cli(["verify", "daveml", p], capsys)
    assert rc == 2 and "Traceback" not in out and "bmfcp: failed" not in out, out
    assert re.search(pattern, out), out
    assert out.count(p.name) == 1, out
    assert out.startswith(f"bmfcp: error: {p}: "), out


def test_daveml_error_keeps_its_file_apart():
    with pytest.raises(daveml.DaveMLError) as e:
        daveml.load(DATA_DIR / "f16" / "F16_aero.dml")(angleOfAttack=1.0)
    assert e.value.file == "F16_aero.dml" and str(e.value) == f"F16_aero.dml: {e.value.detail}"
    assert not e.value.detail.startswith("F16_aero.dml")


# ----------------------------------------------------------------------------------------------
# output_grid refuses what it cannot count
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("args, field", [
    ((1.0, 5e-324, 0.5), "dt"),               # output_dt / dt = inf (was an OverflowError)
    ((1.0, 5e-324, None), "dt"),              # duration / dt = inf
    ((1.0, 2.2250738585e-313, 0.5), "dt"),
    ((1e3, 1e-14, None), "dt"),               # 1e17 steps > 2^53
    ((1.0, 0.01, math.nan), "output_dt"),     # (was a ValueError)
    ((1.0, 0.01, math.inf), "output_dt"),
    ((1.0, 0.01, -0.01), "output_dt"),
    ((1.0, "&", None), "dt"),
])
def test_output_grid_refuses_uncountable_steps(args, field):
    with pytest.raises(InputError) as e:
        output_grid(*args)
    assert e.value.field == field


def test_output_grid_still_counts():
    assert output_grid(1.0, 0.01, 0.05) == (0.05, 5, 20)
    assert output_grid(10, 0.01) == (0.01, 1, 1000)
    assert output_grid(1.0, 2.0 ** -52, 2.0 ** -52)[1] == 1           # 2^52 steps: allowed


# ----------------------------------------------------------------------------------------------
# the built-in brick's inertia at full precision
# ----------------------------------------------------------------------------------------------

NESC_MODELS = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "nesc" / "models"
BRICK_DML = NESC_MODELS / "brick_inertia.dml"
SLUG_FT2 = 0.45359237 * 9.80665 * 0.3048          # kg m^2 per slug ft^2 (exact foot and pound)


def test_builtin_brick_inertia_is_the_exact_conversion():
    """brick.toml's inertia is the NESC slug-ft^2 values times 1.3558179483314003, to the last
    bit (it was rounded to 8 significant figures: 1.9e-6 deg/s over the NESC case-2 tumble)."""
    assert SLUG_FT2 == 1.3558179483314003
    slugft2 = {"XIXX": 0.00189422, "XIYY": 0.006211019, "XIZZ": 0.007194665}
    if BRICK_DML.is_file():       # the values as the NESC file gives them
        import xml.etree.ElementTree as ET
        iv = {e.get("varID"): e.get("initialValue") for e in ET.parse(BRICK_DML).getroot().iter()
              if isinstance(e.tag, str) and e.tag.endswith("variableDef")}
        assert {k: float(iv[k]) for k in slugft2} == slugft2
        assert float(iv["XIZX"]) == float(iv["XIXY"]) == float(iv["XIYZ"]) == 0.0
    J = np.asarray(bmfcp.load_aircraft("brick").inertia_b)
    expect = np.diag([slugft2[k] * SLUG_FT2 for k in ("XIXX", "XIYY", "XIZZ")])
    assert np.array_equal(J, expect)
    assert np.diag(expect).tolist() == [0.0025682174740883053, 0.008421011037627346, 0.009754655939231735]
    # the NESC case-2 file is the built-in brick: no inertia of its own
    case2 = Path(__file__).parent / "data" / "nesc" / "brick_case2.toml"
    assert "[inertia]" not in case2.read_text()
    assert np.array_equal(np.asarray(bmfcp.load_aircraft(case2).inertia_b), J)


# ----------------------------------------------------------------------------------------------
# controller options: every one checked before the trim
# ----------------------------------------------------------------------------------------------

SCEN = SRC / "boundary" / "scenarios"
CARRIER = (SCEN / "carrier-landing-nonlinear.toml").read_text()
OFFSET = "hook_height_offset_m = 50.0"
assert OFFSET in CARRIER and "glide_slope_deg = 4.0" in CARRIER


class WorkStarted(Exception):
    pass


def _boom(*a, **k):
    raise WorkStarted("a trim, simulation or batch program started")


@pytest.fixture
def no_work(monkeypatch):
    """Every trim solve, simulation and batch program raises: a refusal seen with it came first."""
    from bmfcp.boundary import api, batch
    from bmfcp.motion import integrate, linearize, trim
    # imported before the patches (as in test_cli_contract.py): a module first imported while
    # they are active would keep _boom under its own name for the rest of the session
    from bmfcp.boundary import linear_runner
    monkeypatch.setattr(trim.program_cache, "call", _boom)
    monkeypatch.setattr(api, "run_fixed_step_cached", _boom)
    monkeypatch.setattr(batch, "_batch_program", _boom)
    monkeypatch.setattr(linearize, "run_linear", _boom)
    monkeypatch.setattr(linear_runner, "run_linear", _boom)
    monkeypatch.setattr(integrate, "run_fixed_step", _boom)
    quiet_helpers(monkeypatch)       # nor a preload compiling in the background (its doc)


def _expect_2(rc, out, *patterns):
    assert rc == 2, out
    assert "bmfcp: failed" not in out and "Traceback" not in out and "WorkStarted" not in out, out
    for pat in patterns:
        assert re.search(pat, out, flags=re.S), (pat, out)


GAINS = "\n[controller.gains]\n"


@pytest.mark.parametrize("old,new,field,patterns", [
    # (the overflow of issue 11: -1e308 flew, then the plot failed with OverflowError, exit 1)
    (OFFSET, "hook_height_offset_m = -1e308", "hook_height_offset_m", [r"got -1e\+308", r"<= 1000 m"]),
    (OFFSET, "hook_height_offset_m = 1000.5", "hook_height_offset_m", [r"got 1000\.5", r"<= 1000 m"]),
    (OFFSET, "hook_height_offset_m = nan", "hook_height_offset_m", [r"must be finite"]),
    (OFFSET, "hook_height_offset_m = '50'", "hook_height_offset_m", [r"must be a number"]),
    ("glide_slope_deg = 4.0", "glide_slope_deg = 0.1", "glide_slope_deg", [r"got 0\.1", r"0\.5 \.\. 10 deg"]),
    ("glide_slope_deg = 4.0", "glide_slope_deg = -4.0", "glide_slope_deg", [r"got -4\.0", r"0\.5 \.\. 10 deg"]),
    ("glide_slope_deg = 4.0", "glide_slope_deg = 4.0" + GAINS + "K_h = -0.006", "gains.K_h",
     [r"got -0\.006", r"0 \.\. 1000", r"never negative"]),
    ("glide_slope_deg = 4.0", "glide_slope_deg = 4.0" + GAINS + "K_q = 1e308", "gains.K_q",
     [r"got 1e\+308", r"0 \.\. 1000"]),
    ("glide_slope_deg = 4.0", "glide_slope_deg = 4.0" + GAINS + "K_alpha = inf", "gains.K_alpha", [r"must be finite"]),
    ("glide_slope_deg = 4.0", "glide_slope_deg = 4.0" + GAINS + "K_nope = 1.0", "gains.K_nope",
     [r"unknown gain", r"K_theta"]),
    ("glide_slope_deg = 4.0", "glide_slope_deg = 4.0\nfoo = 1.0", "foo", [r"unknown key"]),
])
def test_carrier_options_refused_before_the_trim(no_work, capsys, tmp_path, old, new, field, patterns):
    assert old in CARRIER
    p = tmp_path / "sc.toml"
    p.write_text(CARRIER.replace(old, new, 1))
    where = re.escape(f"{p}: field 'controller.{field}'")
    _expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), where, *patterns)
    _expect_2(*run_cli(["batch", p, "--runs", "2", "--out", tmp_path / "b"], capsys), where, *patterns)
    p.write_text(CARRIER.replace(old, new, 1).replace('model = "nonlinear"', 'model = "linear"'))
    _expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), where, *patterns)


def test_carrier_needs_refused_before_the_trim(no_work, capsys, tmp_path):
    p = tmp_path / "sc.toml"
    p.write_text(CARRIER.replace('aircraft = "f18harv_pa"', 'aircraft = "f16"'))       # no tailhook
    _expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys), re.escape(f"{p}: field 'controller.type'"),
              r"no 'tailhook_m' point")
    p.write_text(CARRIER.replace("glide_slope_deg = 4.0\n", "").replace("gamma_deg = -4.0", "gamma_deg = 0.0"))
    _expect_2(*run_cli(["run", p, "--out", tmp_path / "o"], capsys),
              re.escape(f"{p}: field 'controller.glide_slope_deg'"), r"-initial\.gamma_deg", r"got 0\.0")


def test_carrier_options_in_range_reach_the_law():
    """Accepted options are the law's: the offset moves the hook command, the gains are set."""
    from bmfcp.boundary.scenario import load_scenario, load_scenario_aircraft
    from bmfcp.gnc.registry import build_controller
    sc_text = CARRIER.replace(OFFSET, "hook_height_offset_m = -1000.0").replace(
        "glide_slope_deg = 4.0", "glide_slope_deg = 4.0" + GAINS + "K_h = 0.0\nK_q = 1000.0")
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "sc.toml"
        p.write_text(sc_text)
        sc = load_scenario(p)
        ac = load_scenario_aircraft(sc)
    tp = bmfcp.trim(ac, speed=80.0, gamma=math.radians(-4.0), altitude=330.0)
    law = build_controller(sc.controller, ac, tp)
    ref = build_controller(load_scenario("carrier-landing-nonlinear").controller, ac, tp)
    assert float(law.K_h) == 0.0 and float(law.K_q) == 1000.0 and float(law.K_theta) == float(ref.K_theta)
    assert float(law.h_cmd0) == pytest.approx(float(ref.h_cmd0) - 1050.0, abs=1e-9)
    assert float(law.h_cmd_rate) == float(ref.h_cmd_rate)
