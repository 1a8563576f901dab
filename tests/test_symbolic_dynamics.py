"""The symbolic dynamics (SymPy, Euler-Lagrange) against the compiled core (recursive algorithms),
against closed forms, and the report's reduced "2D case" of the PRRR arm.

Tolerance against the core: 1e-10 relative (``max |sym - core| / max(1, max |core|)``); observed
~1e-15 (both double precision; the symbolic side is evaluated from exact rationals, or floats with
``exact=False``). Symbolic identities (``Mdot - 2C`` skew, the hand-derived reduced PRRR model) are
checked exactly: their difference simplifies to 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import armlab
from armlab.report.examples import REDUCED_SYMBOLS
from armlab.symbolic.dynamics import SymbolicDynamics

TOL = 1e-10

# The report's symbols for its reduced model (the map the HTML report uses): its link 1 is armlab's
# link 3 (the forearm, CoM at lg1 along y3), its link 2 is armlab's link 4 (the end effector, CoM at lg2
# along x4).
REPORT_SYMBOLS = REDUCED_SYMBOLS
REPORT_VALUES = dict(
    l3=0.5, d4=0.5, m1=2.8, m2=4.1, lg1=0.3, lg2=0.35,
    I11=0.06, I12=0.01, I13=0.06, I21=0.02, I22=0.07, I23=0.06,
)  # fmt: skip


def relative_error(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))


def check_against_core(robot, dyn, count=15, seed=0):
    f_m, f_c, f_g = (dyn.lambdify(x) for x in ("mass_matrix", "coriolis", "gravity"))
    f_b = dyn.lambdify("bias")
    rng = np.random.default_rng(seed)
    qs = robot.random_q(count, seed=seed)
    qds = rng.uniform(-2, 2, (count, robot.n))
    # The generated functions take batches too.
    np.testing.assert_allclose(f_m(qs), robot.mass_matrix(qs), rtol=0, atol=TOL * 1e3)
    for q, qd in zip(qs, qds):
        assert relative_error(f_m(q), robot.mass_matrix(q)) <= TOL
        assert relative_error(f_c(q, qd), robot.coriolis(q, qd)) <= TOL
        assert relative_error(f_g(q)[:, 0], robot.gravity(q)) <= TOL
        assert relative_error(f_b(q, qd)[:, 0], robot.bias(q, qd)) <= TOL
        t = dyn.lambdify("kinetic_energy")(q, qd)[0, 0]
        assert relative_error(t, robot.kinetic_energy(q, qd)) <= TOL


@pytest.mark.slow
def test_prrr_matches_the_core():
    robot = armlab.load("prrr")
    check_against_core(robot, SymbolicDynamics.from_robot(robot, simplify=False))


def random_robot(seed: int, convention: str, n: int = 3):
    rng = np.random.default_rng(seed)
    rows, inertias = [], []
    for k in range(n):
        jt = "prismatic" if k == seed % n else "revolute"
        rows.append(
            dict(
                a=rng.uniform(-1, 1),
                alpha=rng.uniform(-3, 3),
                d=0.0 if jt == "prismatic" else rng.uniform(-1, 1),
                theta=rng.uniform(-3, 3) if jt == "prismatic" else 0.0,
                offset=rng.uniform(-0.5, 0.5),
                type=jt,
            )
        )
        a, b, c = rng.uniform(0.01, 0.3, 3)
        r = armlab.model.parts.pose_matrix((0, 0, 0), rng.uniform(-3, 3, 3))[:3, :3]
        inertias.append(r @ np.diag([b + c, a + c, a + b]) @ r.T)
    return armlab.Robot.from_dh(
        rows,
        convention,
        masses=rng.uniform(0.5, 5, n),
        coms=rng.uniform(-0.4, 0.4, (n, 3)),
        inertias=np.array(inertias),
        gravity_vector=rng.uniform(-10, 10, 3),
        tool=armlab.model.parts.pose_matrix(rng.uniform(-0.3, 0.3, 3), rng.uniform(-3, 3, 3)),
    )


@pytest.mark.slow
@pytest.mark.parametrize("convention", ["modified", "standard"])
def test_random_chains_match_the_core(convention):
    """A random 3-joint chain (one prismatic joint, random DH, masses, CoMs, inertias in random
    axes, gravity and tool), with float parameters (``exact=False``)."""
    seed = 1
    robot = random_robot(seed, convention)
    dyn = SymbolicDynamics.from_robot(robot, exact=False, simplify=False)
    check_against_core(robot, dyn, count=10, seed=seed)


def test_planar_2r_closed_form_with_symbols():
    """A planar 2R arm with symbolic masses, CoMs and inertias gives the textbook M, C and g
    (Spong, Hutchinson and Vidyasagar 2006, ch. 7, the two-link planar arm)."""
    robot = armlab.Robot.from_dh(
        [(1.0, 0, 0, 0), (1.0, 0, 0, 0)],
        "standard",
        joint_types=["revolute", "revolute"],
        names=["q1", "q2"],
        masses=[1.0, 1.0],
        coms=[[0, 0, 0], [0, 0, 0]],
        inertias=np.array([np.eye(3)] * 2),
        gravity_vector=[0, -9.81, 0],
    )
    syms = {
        "joint[0].a": "l1",
        "joint[1].a": "l2",
        "link[0].mass": "m1",
        "link[1].mass": "m2",
        # Standard DH: link frame i sits at the far end of link i; the CoM is lc_i from the joint.
        "link[0].com": (sp.Symbol("lc1", real=True) - sp.Symbol("l1", real=True), 0, 0),
        "link[1].com": (sp.Symbol("lc2", real=True) - sp.Symbol("l2", real=True), 0, 0),
        "link[0].inertia": ("A1", "B1", "I1"),
        "link[1].inertia": ("A2", "B2", "I2"),
        "gravity": (0, -sp.Symbol("g0", real=True), 0),
    }
    dyn = SymbolicDynamics.from_robot(robot, symbols=syms)
    l1, lc1, lc2, m1, m2, i1, i2, g0 = sp.symbols("l1 lc1 lc2 m1 m2 I1 I2 g0", real=True)
    q1, q2 = dyn.q
    dq1, dq2 = dyn.qd
    c2 = sp.cos(q2)
    m_ref = sp.Matrix(
        [
            [
                m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + i1 + i2,
                m2 * (lc2**2 + l1 * lc2 * c2) + i2,
            ],
            [m2 * (lc2**2 + l1 * lc2 * c2) + i2, m2 * lc2**2 + i2],
        ]
    )
    h = -m2 * l1 * lc2 * sp.sin(q2)
    c_ref = sp.Matrix([[h * dq2, h * (dq1 + dq2)], [-h * dq1, 0]])
    g_ref = sp.Matrix(
        [
            (m1 * lc1 + m2 * l1) * g0 * sp.cos(q1) + m2 * lc2 * g0 * sp.cos(q1 + q2),
            m2 * lc2 * g0 * sp.cos(q1 + q2),
        ]
    )
    for got, want in (
        (dyn.mass_matrix(), m_ref),
        (dyn.coriolis(), c_ref),
        (dyn.gravity_torque(), g_ref),
    ):
        assert sp.simplify(got - want) == sp.zeros(*want.shape)


# ----------------------------------------------------------------------------------------------------
# the report's reduced model


@pytest.fixture(scope="module")
def reduced():
    robot = armlab.load("prrr")
    return SymbolicDynamics.from_robot(robot, symbols=REPORT_SYMBOLS, lock={"d1": 0, "theta2": 0})


def test_reduced_prrr_closed_form(reduced):
    """The 2D case (d1 = theta2 = 0; theta3, theta4 free) in the report's symbols:

    M11 = I13 + m1 lg1^2 + m2 (d4^2 + lg2^2 c4^2) + I21 s4^2 + I22 c4^2,
    M12 = m2 d4 lg2 s4,  M22 = I23 + m2 lg2^2;
    g = 9.81 [(m1 lg1 + m2 d4) s3 - m2 lg2 c3 c4,  m2 lg2 s3 s4].
    M does not depend on theta3 (the first free joint) and has no l3."""
    s = {k: sp.Symbol(k, real=True) for k in REPORT_VALUES}
    th3, th4 = reduced.q
    c3, s3, c4, s4 = sp.cos(th3), sp.sin(th3), sp.cos(th4), sp.sin(th4)
    m1, m2, lg1, lg2, d4 = s["m1"], s["m2"], s["lg1"], s["lg2"], s["d4"]
    m11 = (
        s["I13"] + m1 * lg1**2 + m2 * (d4**2 + lg2**2 * c4**2) + s["I21"] * s4**2 + s["I22"] * c4**2
    )
    m_ref = sp.Matrix([[m11, m2 * d4 * lg2 * s4], [m2 * d4 * lg2 * s4, s["I23"] + m2 * lg2**2]])
    g0 = sp.Rational(981, 100)
    g_ref = sp.Matrix(
        [g0 * ((m1 * lg1 + m2 * d4) * s3 - m2 * lg2 * c3 * c4), g0 * m2 * lg2 * s3 * s4]
    )
    assert sp.simplify(reduced.mass_matrix() - m_ref) == sp.zeros(2, 2)
    assert sp.simplify(reduced.gravity_torque() - g_ref) == sp.zeros(2, 1)
    assert th3 not in reduced.mass_matrix().free_symbols
    assert s["l3"] not in reduced.mass_matrix().free_symbols
    # The CoM Jacobians have no l3 either (the velocity of a point turning about an axis does not
    # depend on where the axis is).
    for jv, _ in reduced.com_jacobians()[2:]:
        assert s["l3"] not in jv.free_symbols


def test_reduced_prrr_coriolis_is_christoffel(reduced):
    """Mdot - 2C is skew-symmetric (exactly) and qd' C qd = 1/2 qd' Mdot qd."""
    m, c = reduced.mass_matrix(), reduced.coriolis()
    qd = sp.Matrix(reduced.qd)
    mdot = sum((m.diff(x) * v for x, v in zip(reduced.q, reduced.qd)), sp.zeros(2, 2))
    s = mdot - 2 * c
    assert sp.simplify(s + s.T) == sp.zeros(2, 2)
    assert sp.simplify((qd.T * c * qd)[0, 0] - (qd.T * mdot * qd)[0, 0] / 2) == 0


def test_reduced_prrr_matches_the_core(reduced):
    """The reduced model equals the free rows and columns of the core's full model at d1 = theta2
    = 0 (and zero rates of the locked joints), for a robot built with the same parameters."""
    v = REPORT_VALUES
    base = armlab.load("prrr")
    masses = [base.links[0].mass, base.links[1].mass, v["m1"], v["m2"]]
    coms = [base.links[0].com, base.links[1].com, [0, v["lg1"], 0], [v["lg2"], 0, 0]]
    inertias = [
        base.links[0].inertia,
        base.links[1].inertia,
        np.diag([v["I11"], v["I12"], v["I13"]]),
        np.diag([v["I21"], v["I22"], v["I23"]]),
    ]
    robot = armlab.Robot.from_dh(
        base.dh, "modified", masses=masses, coms=coms, inertias=np.array(inertias), tool=base.tool
    )
    f_m, f_c, f_g = (
        reduced.lambdify(x, parameters=v) for x in ("mass_matrix", "coriolis", "gravity")
    )
    rng = np.random.default_rng(4)
    for _ in range(20):
        th, thd = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        q, qd = np.concatenate([[0, 0], th]), np.concatenate([[0, 0], thd])
        assert relative_error(f_m(th), robot.mass_matrix(q)[2:, 2:]) <= TOL
        assert relative_error(f_c(th, thd), robot.coriolis(q, qd)[2:, 2:]) <= TOL
        assert relative_error(f_g(th)[:, 0], robot.gravity(q)[2:]) <= TOL


def test_lock_at_other_values(reduced):
    """Locking at non-zero values: the reduced model is the core's at those values."""
    robot = armlab.load("prrr")
    dyn = SymbolicDynamics.from_robot(robot, lock={0: 0.3, "theta3": -0.7}, simplify=False)
    assert [str(x) for x in dyn.q] == ["theta2", "theta4"]
    f_m, f_c, f_g = (dyn.lambdify(x) for x in ("mass_matrix", "coriolis", "gravity"))
    for th2, th4, w2, w4 in np.random.default_rng(5).uniform(-2, 2, (10, 4)):
        q = np.array([0.3, th2, -0.7, th4])
        qd = np.array([0.0, w2, 0.0, w4])
        ix = np.ix_([1, 3], [1, 3])
        assert relative_error(f_m([th2, th4]), robot.mass_matrix(q)[ix]) <= TOL
        assert relative_error(f_c([th2, th4], [w2, w4]), robot.coriolis(q, qd)[ix]) <= TOL
        assert relative_error(f_g([th2, th4])[:, 0], robot.gravity(q)[[1, 3]]) <= TOL


# ----------------------------------------------------------------------------------------------------
# output and errors


def test_outputs(reduced):
    latex = reduced.to_latex("mass_matrix", name="M")
    assert latex.startswith("M = ") and "lg_{2}" in latex
    assert "\\dot{\\theta_{3}}" in reduced.to_latex("coriolis")
    cse = reduced.to_latex("coriolis", name="C", cse=True)
    assert "\\sigma_{1}" in cse
    md = reduced.to_markdown()
    assert "locked" in md and md.count("$$") >= 6
    src = reduced.to_python("gravity", name="gravity_2d")
    ns: dict = {}
    exec(src, ns)
    f = ns["gravity_2d"]
    params = {k: REPORT_VALUES[k] for k in ("m1", "m2", "lg1", "lg2", "d4")}
    want = reduced.lambdify("gravity", parameters=REPORT_VALUES)([0.4, -1.1])
    np.testing.assert_allclose(f([0.4, -1.1], **params), want, rtol=1e-15)
    assert f(np.zeros((5, 2)), **params).shape == (5, 2, 1)


def test_errors():
    robot = armlab.load("prrr")
    with pytest.raises(armlab.ArgumentError, match="unknown parameter path"):
        SymbolicDynamics.from_robot(robot, symbols={"link[0].weight": "m"})
    with pytest.raises(armlab.ArgumentError, match="names link 7"):
        SymbolicDynamics.from_robot(robot, symbols={"link[7].mass": "m"})
    with pytest.raises(armlab.ArgumentError, match="no joint named"):
        SymbolicDynamics.from_robot(robot, lock={"theta9": 0})
    with pytest.raises(armlab.ArgumentError, match="every joint is locked"):
        SymbolicDynamics.from_robot(robot, lock={0: 0, 1: 0, 2: 0, 3: 0})
    with pytest.raises(armlab.ShapeError):
        SymbolicDynamics.from_robot(robot, symbols={"link[0].com": (1, 2)})
    kinematic_only = armlab.Robot.from_dh([(1.0, 0, 0, 0)], "standard", joint_types=["revolute"])
    with pytest.raises(armlab.ModelError, match="no inertial parameters"):
        SymbolicDynamics.from_robot(kinematic_only)
    dyn = SymbolicDynamics.from_robot(robot, symbols={"link[3].mass": "m4"}, simplify=False)
    with pytest.raises(armlab.ArgumentError, match="give values for"):
        dyn.lambdify("gravity")
    assert math.isfinite(dyn.lambdify("gravity", parameters={"m4": 1.0})(np.zeros(4))[0, 0])


@pytest.mark.parametrize("name", ["q", "qd", "numpy"])
def test_a_parameter_named_like_the_generated_code_s_own_names_is_refused(reduced, name):
    """The generated function takes q and qd and calls numpy: a parameter of one of those names
    could not be a keyword argument, so to_python says so instead of writing broken code."""
    expr = sp.Matrix([[sp.Symbol(name, real=True) * reduced.q[0]]])
    with pytest.raises(armlab.ArgumentError, match="cannot be a keyword argument"):
        reduced.to_python(expr)
