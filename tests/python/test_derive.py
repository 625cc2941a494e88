# derive() and check(): elgen's own answers as Python objects, the derivation against
# an independent SymPy derivation, a student's hand equation checked (and a wrong one caught).
import json

import pytest
import sympy

import elgen
from conftest import elgen_program, model_path


def test_derive_is_elgens_json_and_latex():
    path = model_path("seated_swing")
    d = elgen.Model(path).derive()
    _, out, _ = elgen_program("derive", path, "--format", "json")
    _, latex, _ = elgen_program("derive", path, "--format", "latex")
    assert dict(d) == json.loads(out)
    assert d.latex == latex and d.lagrangian == d["lagrangian"]
    shown = d._repr_latex_()
    assert "\\begin{align*}" in shown and not shown.startswith("%")


def seated_swing_by_hand():
    """The seated swing's acceleration from its two masses' positions (the paper's (3.1)), by SymPy."""
    t = sympy.Symbol("t")
    m, g, l, a = sympy.symbols("m g l a", positive=True)
    theta, phi = sympy.Function("theta")(t), sympy.Function("phi")(t)
    T = V = 0
    for sign in (1, -1):
        x = l * sympy.sin(theta) + sign * a * sympy.sin(phi - theta)
        y = -l * sympy.cos(theta) + sign * a * sympy.cos(phi - theta)
        T += m / 4 * (sympy.diff(x, t) ** 2 + sympy.diff(y, t) ** 2)
        V += m / 2 * g * y
    L = T - V
    el = sympy.diff(sympy.diff(L, sympy.diff(theta, t)), t) - sympy.diff(L, theta)
    # phi is constant between events: phi_dot = phi_ddot = 0
    el = el.subs(sympy.diff(phi, t, 2), 0).subs(sympy.diff(phi, t), 0)
    acceleration = sympy.solve(el, sympy.diff(theta, t, 2))[0]
    th = sympy.Symbol("theta")
    return acceleration.subs(theta, th), dict(m=m, g=g, l=l, a=a, theta=th)


def test_the_sympy_form_agrees_with_an_independent_derivation():
    s = elgen.Model(model_path("seated_swing")).derive().sympy()
    by_hand, symbols = seated_swing_by_hand()
    derived = s["accelerations"]["theta"].subs({sympy.Symbol(k): v for k, v in symbols.items()})
    assert sympy.simplify(derived - by_hand) == 0
    # and the comparison can fail: a wrong sign is told apart
    assert sympy.simplify(-derived - by_hand) != 0
    assert isinstance(s["lagrangian"], sympy.Expr)


def test_check_is_elgens_and_checks_a_hand_equation():
    path = model_path("seated_swing")
    m = elgen.Model(path)
    _, out, _ = elgen_program("check", path, "--format", "json")
    assert m.check() == json.loads(out)
    right = {"what": "equation.theta", "value": "(l^2+a^2)*theta_ddot + g*l*sin(theta) = 0", "source": "mine"}
    wrong = dict(right, value="(l^2+a^2)*theta_ddot - g*l*sin(theta) = 0", source="mine, wrong sign")
    results = m.check(expect=[right, wrong])
    assert results[:-2] == json.loads(out)  # the model's own entries unchanged
    mine, mine_wrong = results[-2:]
    assert mine["status"] == "agrees" and mine["source"] == "mine"
    assert mine_wrong["status"] == "differs" and mine_wrong["unexpected"]
    assert mine["location"].startswith(path + ":")  # located in the model file, after its lines


def test_a_hand_equations_text_stays_text():
    m = elgen.Model(model_path("seated_swing"))
    hostile = 'theta_ddot = 0"\n[parameters]\nevil = 1\n#'
    results = m.check(expect=[{"what": "equation.theta", "value": hostile, "source": "hostile"}])
    assert results[-1]["value"] == hostile and results[-1]["status"] != "agrees"
    assert len(results) == len(m.check()) + 1
    with pytest.raises(ValueError):
        m.check(expect=[{"what = 1\nx": "y"}])
