"""Verification tests for the DAVE-ML (ANSI/AIAA S-119) reader, bmfcp.params.daveml."""

from __future__ import annotations

import csv
import functools
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from bmfcp.params import daveml  # noqa: E402

MODELS = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "nesc" / "models"
F16_DIR = MODELS / "F16_package" / "F16_S119_source"
F16_CSV = MODELS.parents[1] / "f16"
AERO = F16_DIR / "F16_aero.dml"
PROP = F16_DIR / "F16_prop.dml"

needs_models = pytest.mark.skipif(not MODELS.is_dir(), reason=f"reference models not found at {MODELS}")
needs_csv = pytest.mark.skipif(not F16_CSV.is_dir(), reason=f"F-16 CSV tables not found at {F16_CSV}")

# a file with a non-numeric initialValue ('(2/5)π'); no check cases in it
BAD_FILES = {"orbital_sphere_inertia.dml"}


def _dml_files() -> list[Path]:
    return sorted(MODELS.rglob("*.dml")) if MODELS.is_dir() else []


def _shot_ids() -> list[tuple[str, int, str]]:
    """(file relative to MODELS, shot index, shot name), read with plain ElementTree."""
    out = []
    for f in _dml_files():
        root = ET.parse(f).getroot()
        shots = [e for e in root.iter() if isinstance(e.tag, str) and e.tag.endswith("staticShot")]
        for i, s in enumerate(shots):
            out.append((str(f.relative_to(MODELS)), i, s.get("name", f"shot{i}")))
    return out


SHOTS = _shot_ids()


@functools.lru_cache(maxsize=None)
def _model(path: str) -> daveml.Model:
    return daveml.load(path)


def aero() -> daveml.Model:
    return _model(str(AERO))


def prop() -> daveml.Model:
    return _model(str(PROP))


AERO_NOMINAL = dict(
    trueAirspeed=300.0, angleOfAttack=7.3, angleOfSideslip=3.1, bodyAngularRate_Roll=0.2,
    bodyAngularRate_Pitch=0.1, bodyAngularRate_Yaw=-0.15, elevatorDeflection=-4.0,
    aileronDeflection=6.0, rudderDeflection=-8.0,
)


# ----------------------------------------------------------------------------
# every staticShot of every reference file
# ----------------------------------------------------------------------------


@needs_models
@pytest.mark.parametrize(("rel", "index", "name"), SHOTS, ids=[f"{r}::{n}" for r, _, n in SHOTS])
def test_static_shot(rel, index, name):
    model = _model(str(MODELS / rel))
    shot = model.check_cases[index]
    assert shot.name == name
    values = model.evaluate_all(**shot.inputs)
    out = model(**shot.inputs)
    assert shot.outputs, "a static shot with no checkOutputs"
    for sig in shot.outputs:
        assert sig.name in out, f"check output {sig.name} is not a model output"
        got = float(out[sig.name])
        assert abs(got - sig.value) <= sig.tol, f"{name}: {sig.name} = {got!r}, expected {sig.value!r} +- {sig.tol}"
    # internalValues carry no tolerance: hold them to the shot's tightest output tolerance
    tol = min(s.tol for s in shot.outputs)
    for sig in shot.internal:
        got = float(values[sig.name])
        assert abs(got - sig.value) <= tol, f"{name}: internal {sig.var_id} = {got!r}, expected {sig.value!r}"


@needs_models
def test_shot_counts_and_tolerances():
    a, p = aero().check_cases, prop().check_cases
    assert len(a) == 16 and len(p) == 9
    assert {s.tol for shot in a for s in shot.outputs} == {1e-6}
    assert all(len(shot.outputs) == 9 for shot in a)
    assert all(len(shot.inputs) == 9 for shot in a)
    assert len(SHOTS) == 25  # no other reference file carries checkData


@needs_models
def test_verify_rows():
    rows = daveml.verify(AERO)
    assert len(rows) == 16 * 9
    assert all(r.passed for r in rows)
    case, signal, expected, got, abs_error, tol, passed = rows[0]
    assert (case, signal, tol, passed) == ("Nominal", "referenceWingChord", 1e-6, True)
    assert abs_error == abs(got - expected)
    rows = daveml.verify(prop(), include_internal=True)
    assert len(rows) == 9 * 6 + 3 * 13 and all(r.passed for r in rows)


@needs_models
@pytest.mark.parametrize("path", _dml_files(), ids=lambda p: p.name)
def test_reference_files_load(path):
    if path.name in BAD_FILES:
        with pytest.raises(daveml.DaveMLError, match=r"orbital_sphere_inertia\.dml.*XIXX.*initialValue"):
            daveml.load(path)
        return
    model = daveml.load(path)
    assert model.outputs
    args = {k: (0.5 if v is None else v) for k, v in model.defaults.items()}
    out = model(**args)
    assert set(out) == set(model.outputs)
    assert all(np.isfinite(np.asarray(v)).all() for v in out.values())


@needs_models
def test_interfaces():
    m = aero()
    assert m.inputs["angleOfAttack"] == "deg" and m.inputs["trueAirspeed"] == "ft_s"
    assert list(m.outputs)[:3] == ["referenceWingChord", "referenceWingSpan", "referenceWingArea"]
    assert m.outputs["aeroBodyForceCoefficient_Z"] == "nd"
    assert m.var_ids["angleOfAttack"] == "alpha"
    info = m.variables["trueAirspeed"]
    assert info.is_input and info.min_value == 0.1 and info.kind == "input"
    assert m.variables["aeroBodyMomentCoefficient_Yaw"].var_id == "cn"
    assert m.variables["Cn"].var_id == "cn1"  # a name equal to another variable's varID
    assert m.variables["referenceWingChord"].kind == "constant"
    assert m.variables["CX0"].kind == "function"
    # defaults: F16 prop inputs all have initialValue 0
    assert prop().defaults == {"powerLeverAngle": 0.0, "altitudeMSL": 0.0, "mach": 0.0}
    assert float(prop()()["thrustBodyForce_X"]) == pytest.approx(1060.0)


@needs_models
def test_min_value_limits_input():
    m = aero()
    v = m.evaluate_all(**{**AERO_NOMINAL, "trueAirspeed": 0.0})
    assert float(v["trueAirspeed"]) == pytest.approx(0.1)
    assert np.isfinite(float(v["aeroBodyMomentCoefficient_Roll"]))


@needs_models
def test_varid_alias_for_inputs():
    m = aero()
    by_name = m(**AERO_NOMINAL)
    kw = dict(AERO_NOMINAL)
    kw["alpha"] = kw.pop("angleOfAttack")
    by_id = m(**kw)
    for k in by_name:
        assert float(by_id[k]) == float(by_name[k])


# ----------------------------------------------------------------------------
# cross-checks against the CSV extraction of the same tables
# ----------------------------------------------------------------------------


def _read_table_csv(path: Path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    if len(head) == 2 and head[1] == "value":  # 1-D
        x = np.array([float(r[0]) for r in rows[1:]])
        return (x,), np.array([float(r[1]) for r in rows[1:]])
    cols = np.array([float(c) for c in head[1:]])
    rws = np.array([float(r[0]) for r in rows[1:]])
    data = np.array([[float(c) for c in r[1:]] for r in rows[1:]])
    return (rws, cols), data


def _csv_tables():
    return sorted(F16_CSV.glob("*_table.csv")) if F16_CSV.is_dir() else []


def _table_key(model: daveml.Model, stem: str) -> str:
    for key in (f"gt:{stem}_def", f"gt:{stem}"):
        if key in model.arrays:
            return key
    raise KeyError(stem)


@needs_models
@needs_csv
@pytest.mark.parametrize("path", _csv_tables(), ids=lambda p: p.stem)
def test_tables_match_csv(path):
    prefix, stem = path.stem.split("_", 1)
    model = aero() if prefix == "aero" else prop()
    key = _table_key(model, stem)
    axes, data = _read_table_csv(path)
    table = np.asarray(model.arrays[key])
    np.testing.assert_array_equal(table, data)
    # breakpoints: find the function step using this table
    step = next(s for s in model._plan.steps if s.table_key == key)
    for ax, dim in zip(axes, step.dims):
        np.testing.assert_array_equal(np.asarray(model.arrays[dim.bp_key]), ax)


@needs_models
@needs_csv
def test_table_lookups_at_nodes_and_between():
    m = aero()
    (el, alpha), cx = _read_table_csv(F16_CSV / "aero_CX_table.csv")
    E, A = np.meshgrid(el, alpha, indexing="ij")
    v = m.evaluate_all(**{**AERO_NOMINAL, "elevatorDeflection": jnp.asarray(E), "angleOfAttack": jnp.asarray(A)})
    np.testing.assert_allclose(np.asarray(v["CX0"]), cx, rtol=0, atol=1e-15)
    # cell mid-point = mean of the four corners; beyond the table: held at the edge
    i, j = 1, 4
    mid = m.evaluate_all(**{**AERO_NOMINAL, "elevatorDeflection": (el[i] + el[i + 1]) / 2,
                            "angleOfAttack": (alpha[j] + alpha[j + 1]) / 2})
    assert float(mid["CX0"]) == pytest.approx(cx[i:i + 2, j:j + 2].mean(), abs=1e-15)
    edge = m.evaluate_all(**{**AERO_NOMINAL, "elevatorDeflection": 40.0, "angleOfAttack": 60.0})
    assert float(edge["CX0"]) == pytest.approx(cx[-1, -1], abs=1e-15)

    (beta, alpha2), cl0 = _read_table_csv(F16_CSV / "aero_Cl0_table.csv")
    B, A = np.meshgrid(beta, alpha2, indexing="ij")
    v = m.evaluate_all(**{**AERO_NOMINAL, "angleOfSideslip": jnp.asarray(B), "angleOfAttack": jnp.asarray(A)})
    np.testing.assert_allclose(np.asarray(v["absCl0"]), cl0, rtol=0, atol=1e-15)

    (a1,), cxq = _read_table_csv(F16_CSV / "aero_CXq_table.csv")
    v = m.evaluate_all(**{**AERO_NOMINAL, "angleOfAttack": jnp.asarray(a1)})
    np.testing.assert_allclose(np.asarray(v["CXq"]), cxq, rtol=0, atol=1e-15)

    p = prop()
    for var, stem in (("idleThrust", "T_IDLE"), ("militaryThrust", "T_MIL"), ("maxThrust", "T_MAX")):
        (mach, alt), t = _read_table_csv(F16_CSV / f"prop_{stem}_table.csv")
        M, H = np.meshgrid(mach, alt, indexing="ij")
        v = p.evaluate_all(powerLeverAngle=0.0, mach=jnp.asarray(M), altitudeMSL=jnp.asarray(H))
        np.testing.assert_allclose(np.asarray(v[var]), t, rtol=0, atol=1e-9)


@needs_models
@needs_csv
@pytest.mark.parametrize("which", ["aero", "prop"])
def test_checkcases_match_csv(which):
    model = aero() if which == "aero" else prop()
    with open(F16_CSV / f"{which}_checkcases.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(model.check_cases)
    for row, shot in zip(rows, model.check_cases):
        assert row["case_name"] == shot.name
        for k, v in shot.inputs.items():
            assert float(row[f"in:{k}"]) == v
        for s in shot.outputs:
            assert float(row[f"out:{s.name}"]) == pytest.approx(s.value, abs=1e-12)
            assert float(row[f"tol:{s.name}"]) == s.tol


# ----------------------------------------------------------------------------
# JAX behaviour
# ----------------------------------------------------------------------------


@needs_models
def test_jit_same_numbers_and_no_recompile():
    m = aero()

    def f(alpha, beta):
        return m(**{**AERO_NOMINAL, "angleOfAttack": alpha, "angleOfSideslip": beta})

    jf = jax.jit(f)
    for a, b in ((7.3, 3.1), (12.0, -4.0), (-3.0, 0.5)):
        eager, jitted = f(a, b), jf(a, b)
        for k in eager:
            assert float(jitted[k]) == pytest.approx(float(eager[k]), rel=1e-14, abs=1e-15)
    assert jf._cache_size() == 1
    # the model's own compiled evaluator: new values, no new trace
    m(**AERO_NOMINAL)
    n = m.n_compilations
    for a in (1.0, 2.0, 3.0):
        m(**{**AERO_NOMINAL, "angleOfAttack": a})
    assert m.n_compilations == n
    # jit over the model as a pytree (tables as leaves)
    g = jax.jit(lambda model, a: model(**{**AERO_NOMINAL, "angleOfAttack": a})["aeroBodyForceCoefficient_Z"])
    assert float(g(m, 7.3)) == pytest.approx(float(f(7.3, 3.1)["aeroBodyForceCoefficient_Z"]), abs=1e-15)


@needs_models
def test_vmap_matches_loop():
    m = aero()
    alphas = jnp.linspace(-15.0, 50.0, 14)
    out = jax.vmap(lambda a: m(**{**AERO_NOMINAL, "angleOfAttack": a}))(alphas)
    for i, a in enumerate(alphas):
        one = m(**{**AERO_NOMINAL, "angleOfAttack": float(a)})
        for k in one:
            assert float(out[k][i]) == pytest.approx(float(one[k]), abs=1e-14)


def _central_fd(fun, x, h):
    return (fun(x + h) - fun(x - h)) / (2 * h)


@needs_models
@pytest.mark.parametrize("out_name", ["aeroBodyForceCoefficient_Z", "aeroBodyMomentCoefficient_Pitch",
                                      "aeroBodyMomentCoefficient_Roll", "aeroBodyForceCoefficient_Y"])
@pytest.mark.parametrize("in_name", ["angleOfAttack", "angleOfSideslip", "bodyAngularRate_Pitch",
                                     "elevatorDeflection", "trueAirspeed"])
def test_jacfwd_matches_finite_difference(in_name, out_name):
    m = aero()

    def fun(x):
        return m(**{**AERO_NOMINAL, in_name: x})[out_name]

    x0 = AERO_NOMINAL[in_name]  # inside table cells: the model is smooth here
    d = float(jax.jacfwd(fun)(x0))
    fd = float(_central_fd(fun, x0, 1e-4))
    assert d == pytest.approx(fd, rel=1e-6, abs=1e-9)


@needs_models
def test_jacfwd_prop_vector_inputs():
    p = prop()

    def thrust(x):
        return p(powerLeverAngle=x[0], altitudeMSL=x[1], mach=x[2])["thrustBodyForce_X"]

    for x0 in (np.array([30.0, 12345.0, 0.33]), np.array([77.0, 31000.0, 0.71])):
        jac = np.asarray(jax.jacfwd(thrust)(jnp.asarray(x0)))
        for i, h in enumerate((1e-3, 1e-1, 1e-6)):
            e = np.zeros(3)
            e[i] = h
            fd = (float(thrust(jnp.asarray(x0 + e))) - float(thrust(jnp.asarray(x0 - e)))) / (2 * h)
            assert jac[i] == pytest.approx(fd, rel=1e-6)


# ----------------------------------------------------------------------------
# errors
# ----------------------------------------------------------------------------


@needs_models
def test_missing_and_unknown_input_errors():
    m = aero()
    kw = dict(AERO_NOMINAL)
    del kw["angleOfAttack"]
    with pytest.raises(daveml.DaveMLError, match=r"F16_aero\.dml: missing input 'angleOfAttack' \(varID 'alpha'"):
        m(**kw)
    with pytest.raises(daveml.DaveMLError, match=r"'machNumber' is not an input"):
        m(machNumber=0.5, **AERO_NOMINAL)


HEADER = '<?xml version="1.0"?>\n<DAVEfunc xmlns="http://daveml.org/2010/DAVEML">\n<fileHeader name="t"/>\n'
MATH = '<calculation><math xmlns="http://www.w3.org/1998/Math/MathML">{}</math></calculation>'


def _write(tmp_path: Path, body: str, name: str = "synthetic.dml") -> Path:
    p = tmp_path / name
    p.write_text(HEADER + body + "\n</DAVEfunc>\n")
    return p


def _var(vid, calc=None, extra="", attrs=""):
    inner = MATH.format(calc) if calc else ""
    return f'<variableDef name="{vid}" varID="{vid}" units="nd" {attrs}>{inner}{extra}</variableDef>\n'


def test_unsupported_mathml_element(tmp_path):
    p = _write(tmp_path, _var("x", extra="<isInput/>") +
               _var("y", "<apply><factorial/><ci>x</ci></apply>", "<isOutput/>"))
    with pytest.raises(daveml.DaveMLError, match=r"synthetic\.dml: calculation of variableDef 'y'.*<factorial/>"):
        daveml.load(p)


def test_unsupported_elements(tmp_path):
    cases = {
        "top": ("<dynamicShot/>", r"unsupported element <dynamicShot> in <DAVEfunc>"),
        "ungridded": ('<ungriddedTableDef name="u" utID="u"/>', r"<ungriddedTableDef> 'u' is not supported"),
        "varchild": (_var("x", extra="<isWeird/>"), r"unsupported element <isWeird> in variableDef 'x'"),
        "csymbol": (_var("x", extra="<isInput/>") + _var(
            "y", '<apply><csymbol definitionURL="http://x#hypot">hypot</csymbol><ci>x</ci><ci>x</ci></apply>'),
            r"variableDef 'y'.*unsupported <csymbol"),
        "spline": (_var("x", extra="<isInput/>") + _var("y") +
                   '<breakpointDef bpID="B"><bpVals>0,1,2</bpVals></breakpointDef>'
                   '<function name="f"><independentVarRef varID="x" interpolate="cubicSpline"/>'
                   '<dependentVarRef varID="y"/><functionDefn><griddedTableDef gtID="G"><breakpointRefs>'
                   '<bpRef bpID="B"/></breakpointRefs><dataTable>1 2 3</dataTable></griddedTableDef>'
                   '</functionDefn></function>', r"function 'f': unsupported interpolate='cubicSpline'"),
        "badsize": (_var("x", extra="<isInput/>") + _var("y") +
                    '<breakpointDef bpID="B"><bpVals>0,1,2</bpVals></breakpointDef>'
                    '<function name="f"><independentVarRef varID="x"/><dependentVarRef varID="y"/>'
                    '<functionDefn><griddedTableDef gtID="G"><breakpointRefs><bpRef bpID="B"/></breakpointRefs>'
                    '<dataTable>1 2</dataTable></griddedTableDef></functionDefn></function>',
                    r"dataTable has 2 values"),
        "unknown_ci": (_var("y", "<apply><plus/><ci>nope</ci><cn>1</cn></apply>"),
                       r"variableDef 'y' \(varID 'y'\): references unknown varID 'nope'"),
        "cycle": (_var("a", "<apply><plus/><ci>b</ci><cn>1</cn></apply>") +
                  _var("b", "<apply><times/><ci>c</ci><cn>2</cn></apply>") +
                  _var("c", "<apply><minus/><ci>a</ci></apply>", "<isOutput/>"),
                  r"circular dependency among variables: a -> b -> c -> a"),
    }
    for key, (body, pattern) in cases.items():
        with pytest.raises(daveml.DaveMLError, match=pattern):
            daveml.load(_write(tmp_path, body, f"{key}.dml"))
    with pytest.raises(daveml.DaveMLError, match="not well-formed"):
        daveml.load(_write(tmp_path, "<variableDef", "broken.dml"))
    with pytest.raises(daveml.DaveMLError, match="cannot read"):
        daveml.load(tmp_path / "does_not_exist.dml")


# ----------------------------------------------------------------------------
# synthetic files: MathML operators, interpolation modes, limits
# ----------------------------------------------------------------------------


def test_mathml_operators(tmp_path):
    ops = {
        "plus3": ("<apply><plus/><ci>x</ci><ci>y</ci><cn>1.5</cn></apply>", lambda x, y: x + y + 1.5),
        "neg": ("<apply><minus/><ci>x</ci></apply>", lambda x, y: -x),
        "sub": ("<apply><minus/><ci>x</ci><ci>y</ci></apply>", lambda x, y: x - y),
        "mul": ("<apply><times/><ci>x</ci><ci>y</ci><cn>2</cn></apply>", lambda x, y: 2 * x * y),
        "div": ("<apply><divide/><ci>x</ci><ci>y</ci></apply>", lambda x, y: x / y),
        "pow": ("<apply><power/><ci>y</ci><cn>3</cn></apply>", lambda x, y: y**3),
        "abs": ("<apply><abs/><ci>y</ci></apply>", lambda x, y: abs(y)),
        "sin": ("<apply><sin/><ci>x</ci></apply>", lambda x, y: math.sin(x)),
        "cos": ("<apply><cos/><ci>x</ci></apply>", lambda x, y: math.cos(x)),
        "tan": ("<apply><tan/><ci>x</ci></apply>", lambda x, y: math.tan(x)),
        "asin": ("<apply><arcsin/><cn>0.3</cn></apply>", lambda x, y: math.asin(0.3)),
        "acos": ("<apply><arccos/><cn>0.3</cn></apply>", lambda x, y: math.acos(0.3)),
        "atan": ("<apply><arctan/><ci>y</ci></apply>", lambda x, y: math.atan(y)),
        "exp": ("<apply><exp/><ci>x</ci></apply>", lambda x, y: math.exp(x)),
        "ln": ("<apply><ln/><ci>x</ci></apply>", lambda x, y: math.log(x)),
        "log10": ("<apply><log/><ci>x</ci></apply>", lambda x, y: math.log10(x)),
        "log2": ("<apply><log/><logbase><cn>2</cn></logbase><ci>x</ci></apply>", lambda x, y: math.log2(x)),
        "sqrt": ("<apply><root/><ci>x</ci></apply>", lambda x, y: math.sqrt(x)),
        "cbrt": ("<apply><root/><degree><cn>3</cn></degree><ci>x</ci></apply>", lambda x, y: x ** (1 / 3)),
        "min": ("<apply><min/><ci>x</ci><ci>y</ci><cn>0</cn></apply>", lambda x, y: min(x, y, 0)),
        "max": ("<apply><max/><ci>x</ci><ci>y</ci></apply>", lambda x, y: max(x, y)),
        "floor": ("<apply><floor/><ci>y</ci></apply>", lambda x, y: math.floor(y)),
        "ceil": ("<apply><ceiling/><ci>y</ci></apply>", lambda x, y: math.ceil(y)),
        "pi": ("<apply><times/><pi/><exponentiale/></apply>", lambda x, y: math.pi * math.e),
        "atan2": ('<apply><csymbol definitionURL="http://daveml.org/function_spaces.html#atan2" '
                  'encoding="text">atan2</csymbol><ci>y</ci><ci>x</ci></apply>', lambda x, y: math.atan2(y, x)),
        "enot": ('<cn type="e-notation">1.5<sep/>3</cn>', lambda x, y: 1500.0),
        "pw": ("<piecewise><piece><cn>1</cn><apply><lt/><ci>x</ci><cn>0</cn></apply></piece>"
               "<piece><cn>2</cn><apply><leq/><ci>x</ci><cn>1</cn></apply></piece>"
               "<otherwise><cn>3</cn></otherwise></piecewise>", lambda x, y: 1 if x < 0 else (2 if x <= 1 else 3)),
        "apw": ("<apply><piecewise><piece><ci>x</ci><apply><gt/><ci>x</ci><ci>y</ci></apply></piece>"
                "<otherwise><ci>y</ci></otherwise></piecewise></apply>", lambda x, y: x if x > y else y),
        "logic": ("<apply><times/><cn>10</cn><apply><and/><apply><geq/><ci>x</ci><cn>0.5</cn></apply>"
                  "<apply><or/><apply><eq/><ci>y</ci><cn>-2.25</cn></apply>"
                  "<apply><not/><apply><neq/><ci>x</ci><ci>x</ci></apply></apply></apply></apply></apply>",
                  lambda x, y: 10.0 * float(x >= 0.5)),
    }
    body = _var("x", extra="<isInput/>") + _var("y", extra="<isInput/>", attrs='initialValue="-2.25"')
    for k, (m, _) in ops.items():
        body += _var(k, m, "<isOutput/>")
    model = daveml.load(_write(tmp_path, body))
    assert set(model.inputs) == {"x", "y"} and model.defaults["y"] == -2.25
    for x, y in ((0.7, -2.25), (2.0, 1.3), (1.0, 0.4)):
        out = model(x=x, y=y)
        for k, (_, ref) in ops.items():
            assert float(out[k]) == pytest.approx(ref(x, y), rel=1e-13, abs=1e-13), k
    assert float(model(x=-0.5)["pw"]) == 1.0  # y from its initialValue


def _table_file(tmp_path, attrs: str, name: str, var_attrs: str = "") -> daveml.Model:
    body = (_var("x", extra="<isInput/>") + _var("y", extra="<isOutput/>", attrs=var_attrs) +
            '<breakpointDef bpID="B"><bpVals>0, 1, 3</bpVals></breakpointDef>'
            f'<function name="f"><independentVarRef varID="x" {attrs}/><dependentVarRef varID="y"/>'
            '<functionDefn><griddedTableDef gtID="G"><breakpointRefs><bpRef bpID="B"/></breakpointRefs>'
            '<dataTable>10, 20, 60</dataTable></griddedTableDef></functionDefn></function>')
    return daveml.load(_write(tmp_path, body, name))


@pytest.mark.parametrize(
    ("attrs", "expected"),
    [
        ("", {-1: 10, 0: 10, 0.5: 15, 2: 40, 3: 60, 5: 60}),
        ('extrapolate="neither"', {-1: 10, 0.5: 15, 5: 60}),
        ('extrapolate="min"', {-1: 0, 0.5: 15, 5: 60}),
        ('extrapolate="max"', {-1: 10, 0.5: 15, 5: 100}),
        ('extrapolate="both"', {-1: 0, 0.5: 15, 5: 100}),
        ('extrapolate="both" min="-0.5" max="4"', {-1: 5, 5: 80}),
        ('interpolate="discrete"', {-1: 10, 0.4: 10, 0.5: 20, 1.9: 20, 2.0: 60, 7: 60}),
        ('interpolate="floor"', {-1: 10, 0.99: 10, 1: 20, 2.9: 20, 3: 60, 7: 60}),
        ('interpolate="ceiling"', {-1: 10, 0: 10, 0.01: 20, 1: 20, 1.01: 60, 7: 60}),
    ],
)
def test_interpolation_modes(tmp_path, attrs, expected):
    model = _table_file(tmp_path, attrs, "t.dml")
    xs = jnp.asarray(list(expected), dtype=jnp.float64)
    got = np.asarray(model(x=xs)["y"])
    np.testing.assert_allclose(got, list(expected.values()), rtol=0, atol=1e-12)


@needs_models
def test_f16_thrust_beyond_its_last_mach_breakpoint_is_held_as_the_spec_says():
    """DAVE-ML 2.0, independentVarRef: "An optional extrapolate attribute describes how to
    extrapolate the output value when the input value exceeds specified values (default is
    'neither,' meaning the value of the table is held constant at the nearest defined value)"
    (daveml.org/DTDs/prod/Ref/independentVarRef.html; section 6.3: "The default value for
    extrapolate is neither"). F16_prop.dml's thrust tables end at Mach 1 and declare
    ``extrapolate="neither"`` with ``max="1.0"`` on Mach: at NESC case 12's Mach 2.01 the thrust
    is the Mach-1 row's, at every power and altitude. The numbers are read here from the file's
    own dataTable (ElementTree), not from the reader."""
    root = ET.parse(PROP).getroot()

    def local(e):
        return e.tag.rsplit("}", 1)[-1]

    def numbers(text):
        return [float(x) for x in text.replace(",", " ").split()]

    bps = {e.get("bpID"): numbers(next(c for c in e if local(c) == "bpVals").text)
           for e in root.iter() if local(e) == "breakpointDef"}
    refs = [e for e in root.iter() if local(e) == "independentVarRef" and e.get("varID") == "RMACH"]
    assert refs and all(e.get("extrapolate") == "neither" and float(e.get("max")) == 1.0 for e in refs)
    tmax = next(e for e in root.iter() if local(e) == "griddedTableDef" and e.get("gtID") == "T_MAX_table")
    data = np.reshape(numbers(next(c for c in tmax if local(c) == "dataTable").text),
                      (len(bps["MACH_PTS"]), len(bps["ALT_PTS"])))
    assert bps["MACH_PTS"][-1] == 1.0
    p = prop()

    def thrust(pla, alt, mach):
        return float(p(powerLeverAngle=pla, altitudeMSL=alt, mach=mach)["thrustBodyForce_X"])

    for j, alt in enumerate(bps["ALT_PTS"]):
        for mach in (1.0, 1.5, 2.0107, 5.0):
            assert thrust(100.0, alt, mach) == data[-1, j]          # the Mach-1 row, held
    for pla in (0.0, 13.9, 50.0, 91.1):
        for alt in (10013.0, 30013.0, 47000.0):
            assert thrust(pla, alt, 2.0107) == thrust(pla, alt, 1.0)
    # a reader that extrapolated the last Mach cell linearly instead (ignoring the attribute)
    # would give T_MAX(1) + (2.0107 - 1) / 0.2 x (T_MAX(1) - T_MAX(0.8)) at 30,000 ft: 25,455 lbf,
    # 89 % more than the spec's 13,484 lbf
    j = bps["ALT_PTS"].index(30000.0)
    linear = data[-1, j] + (2.0107 - 1.0) / 0.2 * (data[-1, j] - data[-2, j])
    assert thrust(100.0, 30000.0, 2.0107) == data[-1, j] and linear > 1.8 * data[-1, j]


def test_variable_limits_and_inline_simple_function(tmp_path):
    model = _table_file(tmp_path, 'extrapolate="both"', "lim.dml", var_attrs='minValue="12" maxValue="50"')
    np.testing.assert_allclose(np.asarray(model(x=jnp.array([-1.0, 0.5, 2.0, 9.0]))["y"]), [12, 15, 40, 50])
    body = (_var("x", extra="<isInput/>") + _var("y", extra="<isOutput/>") +
            '<function name="s"><independentVarPts varID="x">0 2</independentVarPts>'
            '<dependentVarPts varID="y">1 5</dependentVarPts></function>')
    m = daveml.load(_write(tmp_path, body, "simple.dml"))
    assert float(m(x=0.5)["y"]) == pytest.approx(2.0)
    assert float(m(x=3.0)["y"]) == pytest.approx(5.0)


# ----------------------------------------------------------------------------
# non-finite numbers are refused at load time, not only where a check case looks
# ----------------------------------------------------------------------------

_CHECK = ('<checkData><staticShot name="s1"><checkInputs><signal><signalName>x</signalName>'
          '<signalValue>0.5</signalValue></signal></checkInputs><checkOutputs><signal><signalName>y</signalName>'
          '<signalValue>{value}</signalValue><tol>{tol}</tol></signal></checkOutputs></staticShot></checkData>')


def _cell_file(tmp_path, bp="0, 1, 3", data="10, 20, 60", name="cell.dml", check="15", tol="1e-9", attrs=""):
    body = (_var("x", extra="<isInput/>") + _var("y", extra="<isOutput/>", attrs=attrs) +
            f'<breakpointDef bpID="B"><bpVals>{bp}</bpVals></breakpointDef>'
            '<function name="f"><independentVarRef varID="x"/><dependentVarRef varID="y"/>'
            '<functionDefn><griddedTableDef gtID="G" name="G"><breakpointRefs><bpRef bpID="B"/></breakpointRefs>'
            f'<dataTable>{data}</dataTable></griddedTableDef></functionDefn></function>'
            + _CHECK.format(value=check, tol=tol))
    return _write(tmp_path, body, name)


def test_the_synthetic_check_case_passes_on_good_data(tmp_path):
    rows = daveml.verify(_cell_file(tmp_path))
    assert len(rows) == 1 and rows[0].passed


@pytest.mark.parametrize("data, bad", [("10, 20, NaN", "'NaN'"), ("10, 20, 1e999", "'1e999'"),
                                       ("10, 20, -inf", "'-inf'"), ("10, 20, infinity", "'infinity'")])
def test_a_non_finite_table_cell_no_check_case_covers_is_refused(tmp_path, data, bad):
    """The check case at x = 0.5 reads only the first two nodes: the bad third cell passed
    verify (and trims) before; it is refused when the file is read, naming table and value."""
    p = _cell_file(tmp_path, data=data)
    with pytest.raises(daveml.DaveMLError, match=rf"cell\.dml: griddedTableDef 'G'.*value 3 is {bad}.*not a finite"):
        daveml.load(p)
    with pytest.raises(daveml.DaveMLError, match="not a finite"):
        daveml.verify(p)


@pytest.mark.parametrize("bp", ["0, 1, nan", "nan, 1, 3", "0, 1, 1e400"])
def test_a_non_finite_breakpoint_is_refused(tmp_path, bp):
    with pytest.raises(daveml.DaveMLError, match=r"breakpointDef 'B'.*not a finite"):
        daveml.load(_cell_file(tmp_path, bp=bp))


def test_non_finite_simple_function_points_are_refused(tmp_path):
    body = (_var("x", extra="<isInput/>") + _var("y", extra="<isOutput/>") +
            '<function name="s"><independentVarPts varID="x">0 2</independentVarPts>'
            '<dependentVarPts varID="y">1 nan</dependentVarPts></function>')
    with pytest.raises(daveml.DaveMLError, match=r"function 's'.*value 2 is 'nan'"):
        daveml.load(_write(tmp_path, body, "simple_nan.dml"))


@pytest.mark.parametrize("attrs, pattern", [
    ('initialValue="nan"', r"initialValue='nan' is not a finite number"),
    ('minValue="-inf"', r"minValue='-inf' is not a finite number"),
    ('maxValue="1e999"', r"maxValue='1e999' is not a finite number"),
])
def test_non_finite_attributes_are_refused(tmp_path, attrs, pattern):
    with pytest.raises(daveml.DaveMLError, match=pattern):
        daveml.load(_cell_file(tmp_path, attrs=attrs))


@pytest.mark.parametrize("check, tol, pattern", [("nan", "1e-9", r"signalValue 'nan' is not a finite"),
                                                 ("15", "inf", r"tol 'inf' is not a finite")])
def test_non_finite_check_values_are_refused(tmp_path, check, tol, pattern):
    """An infinite tolerance would pass any value; a NaN expected value can never pass."""
    with pytest.raises(daveml.DaveMLError, match=pattern):
        daveml.load(_cell_file(tmp_path, check=check, tol=tol))


@pytest.mark.parametrize("cn, pattern", [
    ('<cn type="rational">1<sep/>0</cn>', "cannot read number"),
    ('<cn type="e-notation">1<sep/>999</cn>', "not a finite number|cannot read number"),
    ("<cn>nan</cn>", "not a finite number"),
])
def test_mathml_numbers_are_finite(tmp_path, cn, pattern):
    p = _write(tmp_path, _var("x", extra="<isInput/>") + _var("y", f"<apply><plus/><ci>x</ci>{cn}</apply>",
                                                              "<isOutput/>"), "cn.dml")
    with pytest.raises(daveml.DaveMLError, match=pattern):
        daveml.load(p)


def test_a_corrupted_copy_of_the_f16_aero_file_is_refused(tmp_path):
    """A real file: one cell far from every check case made NaN."""
    text = (Path(daveml.__file__).parent / "data" / "f16" / "F16_aero.dml").read_text()
    i = text.index("<dataTable>") + len("<dataTable>")
    j = text.index(",", i)
    bad = text[:i] + " NaN" + text[j:]
    p = tmp_path / "F16_aero_bad.dml"
    p.write_text(bad)
    with pytest.raises(daveml.DaveMLError, match=r"F16_aero_bad\.dml: griddedTableDef .*value 1 is 'NaN'"):
        daveml.load(p)
