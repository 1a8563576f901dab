"""Tests of armlab.symbolic.kinematics: the symbolic PRRR kinematics against the design report,
exact identities, independent numeric DH products, Robotics Toolbox for Python, random chains, and
(once it is built) the Rust core."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from armlab.errors import ArgumentError, ModelError, ShapeError
from armlab.symbolic import SymbolicChain
from armlab.symbolic import report as R

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

PRRR_TOML = Path(__file__).resolve().parents[1] / "python" / "armlab" / "models" / "prrr.toml"
PRRR_SYMBOLS = {"joint[2].a": "l3", "joint[3].d": "d4", "tool.x": "l5", "tool.z": "d5"}
LENGTHS = {"l3": 0.5, "d4": 0.5, "l5": 0.3, "d5": 0.5}  # m, as in prrr.toml
TOL = 1e-12


# --- an independent numeric DH evaluation ---------------------------------------------------------


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def rpy_transform(xyz, rpy) -> np.ndarray:
    """Trans(xyz) Rz(yaw) Ry(pitch) Rx(roll), as the model format defines it."""
    roll, pitch, yaw = rpy
    cp, sp_ = math.cos(pitch), math.sin(pitch)
    ry = np.array([[cp, 0, sp_, 0], [0, 1, 0, 0], [-sp_, 0, cp, 0], [0, 0, 0, 1.0]])
    return trans(*xyz) @ rot_z(yaw) @ ry @ rot_x(roll)


def numeric_frames(rows, convention, tool, q) -> tuple[list[np.ndarray], np.ndarray]:
    """T_0_i (i = 0..n) and T_0_P by multiplying the elementary DH factors."""
    frames = [np.eye(4)]
    for row, qi in zip(rows, q, strict=True):
        theta, d = row["theta"], row["d"]
        if row["joint_type"] == "revolute":
            theta = qi + row["offset"]
        else:
            d = qi + row["offset"]
        if convention == "modified":
            a_i = rot_x(row["alpha"]) @ trans(row["a"], 0, 0) @ rot_z(theta) @ trans(0, 0, d)
        else:
            a_i = rot_z(theta) @ trans(0, 0, d) @ trans(row["a"], 0, 0) @ rot_x(row["alpha"])
        frames.append(frames[-1] @ a_i)
    return frames, frames[-1] @ tool


def numeric_jacobian(rows, convention, tool, q) -> np.ndarray:
    """The geometric Jacobian evaluated from the numeric frames (base axes, [v; w])."""
    frames, t_0p = numeric_frames(rows, convention, tool, q)
    jac = np.zeros((6, len(rows)))
    for i, row in enumerate(rows):
        frame = frames[i + 1] if convention == "modified" else frames[i]
        z, p = frame[:3, 2], frame[:3, 3]
        if row["joint_type"] == "revolute":
            jac[:3, i] = np.cross(z, t_0p[:3, 3] - p)
            jac[3:, i] = z
        else:
            jac[:3, i] = z
    return jac


def finite_difference_jacobian(rows, convention, tool, q, h=1e-6) -> np.ndarray:
    """Central differences of the numeric FK: dp/dq and vee(dR/dq R^T)."""
    q = np.asarray(q, dtype=float)
    _, t0 = numeric_frames(rows, convention, tool, q)
    jac = np.zeros((6, len(q)))
    for i in range(len(q)):
        e = np.zeros(len(q))
        e[i] = h
        _, tp = numeric_frames(rows, convention, tool, q + e)
        _, tm = numeric_frames(rows, convention, tool, q - e)
        jac[:3, i] = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
        s = (tp[:3, :3] - tm[:3, :3]) / (2 * h) @ t0[:3, :3].T
        jac[3:, i] = (s[2, 1], s[0, 2], s[1, 0])
    return jac


# --- the flagship model, read from its file -------------------------------------------------------


def _si(table: dict, key: str) -> float:
    if key in table:
        return float(table[key])
    if f"{key}_deg" in table:
        return math.radians(table[f"{key}_deg"])
    if f"{key}_mm" in table:
        return table[f"{key}_mm"] / 1000.0
    return 0.0


def prrr_description():
    """(rows, convention, tool T_4_P, joint names, limits) of prrr.toml, in SI units."""
    data = tomllib.loads(PRRR_TOML.read_text())
    rows = [
        {"joint_type": j["type"], **{k: _si(j, k) for k in ("a", "alpha", "d", "theta", "offset")}}
        for j in data["joint"]
    ]
    limits = np.array(
        [
            j["limits"] if "limits" in j else np.radians(j["limits_deg"]).tolist()
            for j in data["joint"]
        ]
    )
    tool_table = data.get("tool", {})
    xyz = tool_table.get("xyz", [v / 1000.0 for v in tool_table.get("xyz_mm", [0, 0, 0])])
    rpy = tool_table.get("rpy", [math.radians(v) for v in tool_table.get("rpy_deg", [0, 0, 0])])
    tool = rpy_transform(xyz, rpy)
    return rows, data["convention"], tool, [j["name"] for j in data["joint"]], limits


def random_q(rng: np.random.Generator, limits: np.ndarray, count: int) -> np.ndarray:
    return rng.uniform(limits[:, 0], limits[:, 1], size=(count, len(limits)))


@pytest.fixture(scope="module")
def prrr():
    rows, convention, tool, names, _ = prrr_description()
    return SymbolicChain.from_dh(rows, convention, tool, joint_names=names, symbols=PRRR_SYMBOLS)


@pytest.fixture(scope="module")
def prrr_numeric():
    rows, convention, tool, names, limits = prrr_description()
    chain = SymbolicChain.from_dh(rows, convention, tool, joint_names=names)
    return SimpleNamespace(
        rows=rows, convention=convention, tool=tool, limits=limits, chain=chain, names=names
    )


def is_zero(m: sp.MatrixBase) -> bool:
    """Exact test that every entry of ``m`` is identically 0.

    Entries are polynomials in sin and cos of the joint angles: with ``s_k = sin(x_k)``,
    ``c_k = cos(x_k)`` an entry vanishes identically iff its remainder modulo the ideal
    ``(s_k^2 + c_k^2 - 1)_k`` is 0 (these generators have coprime leading terms, so they are a
    Groebner basis and the remainder is canonical). Anything else falls back to ``sympy.simplify``.
    """
    angles = sorted({f.args[0] for f in m.atoms(sp.sin, sp.cos)}, key=str)
    s = sp.symbols(f"_s0:{len(angles)}")
    c = sp.symbols(f"_c0:{len(angles)}")
    to_poly = {sp.sin(x): si for x, si in zip(angles, s, strict=True)} | {
        sp.cos(x): ci for x, ci in zip(angles, c, strict=True)
    }
    circles = [si**2 + ci**2 - 1 for si, ci in zip(s, c, strict=True)]
    for entry in m:
        poly = sp.expand(sp.expand_trig(entry).xreplace(to_poly))
        if poly.has(sp.sin, sp.cos):
            if sp.simplify(entry) != 0:
                return False
        elif poly != 0 and sp.reduced(poly, circles, *s, *c)[1] != 0:
            return False
    return True


# --- the report's printed expressions -------------------------------------------------------------


def test_prrr_file_is_the_report_table(prrr):
    assert prrr.q == R.Q
    assert prrr.joint_types == ("prismatic", "revolute", "revolute", "revolute")
    # The string names of PRRR_SYMBOLS give the report's real symbols.
    assert set(prrr.parameters.values()) == set(R.LENGTHS)
    for joint, row in zip(prrr.joints, R.DH_TABLE, strict=True):
        for key in ("a", "alpha", "d", "theta", "offset"):
            assert getattr(joint, key) == row[key], key
    assert prrr.tool == R.T4P


def test_tool_transform_equals_report_T0P(prrr):
    assert is_zero(prrr.tool_transform() - R.T0P)


def test_link_transforms_equal_report(prrr):
    for ours, printed in zip(prrr.joint_transforms(), (R.T01, R.T12, R.T23, R.T34), strict=True):
        assert is_zero(ours - printed)
    poses = prrr.link_transforms()
    assert len(poses) == 5 and poses[0] == sp.eye(4)
    for ours, printed in zip(poses[1:], (R.T01, R.T02, R.T03, R.T04), strict=True):
        assert is_zero(ours - printed)


@pytest.mark.slow
def test_report_jacobian_needs_sigma7_sigma8(prrr):
    assert {R.sigma7, R.sigma8} <= R.J_PRINTED.free_symbols
    solutions = R.solve_undefined_sigmas(prrr.jacobian())
    # sigma7 appears in J[0, 3], J[1, 3]; sigma8 (inside sigma6) in J[0, 2], J[1, 2].
    assert [rc for rc, _ in solutions[R.sigma7]] == [(0, 3), (1, 3)]
    assert [rc for rc, _ in solutions[R.sigma8]] == [(0, 2), (1, 2)]
    # Every entry gives the same expression: the sigmas are well defined.
    for sym, derived in ((R.sigma7, R.SIGMA7), (R.sigma8, R.SIGMA8)):
        for _, solution in solutions[sym]:
            assert is_zero(sp.Matrix([solution - derived]))


def test_jacobian_equals_report_J_with_derived_sigmas(prrr):
    assert is_zero(prrr.jacobian() - R.J)
    assert not R.J.free_symbols - set(R.Q) - set(R.LENGTHS)


def test_report_numbers_at_design_lengths(prrr):
    values = {**dict(zip(R.Q, [0.2, 0.5, -0.8, 1.2], strict=True)), **R.DESIGN_LENGTHS}
    printed = np.array(R.T0P.subs(values).evalf(), dtype=float)
    fk = prrr.fk_function(**LENGTHS)
    np.testing.assert_allclose(fk([0.2, 0.5, -0.8, 1.2]), printed, atol=TOL, rtol=0)
    # The numbers quoted in docs/report-errata.md.
    np.testing.assert_allclose(printed[:3, 3], [1.268849, 0.374560, -0.418725], atol=5e-7)
    assert float(R.SIGMA7.subs(values)) == pytest.approx(0.270371, abs=5e-7)
    assert float(R.SIGMA8.subs(values)) == pytest.approx(-0.077982, abs=5e-7)
    jac = prrr.jacobian_function(**LENGTHS)([0.2, 0.5, -0.8, 1.2])
    np.testing.assert_allclose(
        jac[:2, 2:], [[-0.542982, -0.118842], [-0.296632, -0.188795]], atol=5e-7
    )
    dropped = R.J_PRINTED.subs({R.sigma7: 0, R.sigma8: 0}).subs(values)
    np.testing.assert_allclose(
        np.array(dropped.evalf(), dtype=float)[:2, 2:],
        [[-0.611418, -0.025857], [-0.334019, -0.359005]],
        atol=5e-7,
    )


# --- exact identities -----------------------------------------------------------------------------


def _vee(s: sp.MatrixBase) -> sp.Matrix:
    return sp.Matrix([s[2, 1], s[0, 2], s[1, 0]])


def test_jacobian_is_derivative_of_fk(prrr):
    t = prrr.tool_transform()
    p, rot = t[:3, 3], t[:3, :3]
    jac = prrr.jacobian("base")
    # Linear part: dp/dq.
    assert is_zero(jac[:3, :] - p.jacobian(prrr.q))
    for i, qi in enumerate(prrr.q):
        # Angular part: w = vee(dR/dq_i R^T), and dR/dq_i R^T is skew.
        s = rot.diff(qi) * rot.T
        assert is_zero(s + s.T)
        assert is_zero(jac[3:, i] - _vee(s))


@pytest.mark.slow
def test_tool_jacobian_is_body_derivative(prrr):
    t = prrr.tool_transform()
    p, rot = t[:3, 3], t[:3, :3]
    jac = prrr.jacobian("tool")
    # Body axes: v = R^T dp/dq, w = vee(R^T dR/dq_i).
    assert is_zero(jac[:3, :] - rot.T * p.jacobian(prrr.q))
    for i, qi in enumerate(prrr.q):
        assert is_zero(jac[3:, i] - _vee(rot.T * rot.diff(qi)))


def test_exact_numbers(prrr_numeric):
    chain = prrr_numeric.chain
    assert chain.joints[2].alpha == -sp.pi / 2
    assert chain.joints[2].a == sp.Rational(1, 2)
    assert chain.tool[0, 3] == sp.Rational(3, 10)
    # cos(-pi/2) is exactly 0.
    assert chain.joint_transforms()[2][1, :] == sp.Matrix([[0, 0, 1, 0]])
    assert not chain.free_parameters
    floaty = SymbolicChain.from_dh(prrr_numeric.rows, "modified", prrr_numeric.tool, exact=False)
    assert floaty.joints[2].a == sp.Float(0.5)


# --- numeric checks -------------------------------------------------------------------------------


def test_lambdified_matches_numeric_dh_product(prrr, prrr_numeric):
    d = prrr_numeric
    fk_sym = prrr.fk_function(**LENGTHS)
    jac_sym = prrr.jacobian_function("base", **LENGTHS)
    fk_num = d.chain.fk_function()
    rng = np.random.default_rng(20240501)
    for q in random_q(rng, d.limits, 25):
        _, t_0p = numeric_frames(d.rows, d.convention, d.tool, q)
        np.testing.assert_allclose(fk_sym(q), t_0p, atol=TOL, rtol=0)
        np.testing.assert_allclose(fk_num(q), t_0p, atol=TOL, rtol=0)
        jac = numeric_jacobian(d.rows, d.convention, d.tool, q)
        np.testing.assert_allclose(jac_sym(q), jac, atol=TOL, rtol=0)


def test_link_transforms_match_numeric_frames(prrr_numeric):
    d = prrr_numeric
    funcs = [d.chain.lambdify(t) for t in d.chain.link_transforms()]
    rng = np.random.default_rng(7)
    for q in random_q(rng, d.limits, 10):
        frames, _ = numeric_frames(d.rows, d.convention, d.tool, q)
        for f, frame in zip(funcs, frames, strict=True):
            np.testing.assert_allclose(f(q), frame, atol=TOL, rtol=0)


@pytest.mark.slow
def test_batch_evaluation(prrr_numeric):
    chain = prrr_numeric.chain
    qs = random_q(np.random.default_rng(3), prrr_numeric.limits, 6)
    fk, jac = chain.fk_function(), chain.jacobian_function("tool")
    assert fk(qs).shape == (6, 4, 4) and jac(qs).shape == (6, 6, 4)
    for k, q in enumerate(qs):
        np.testing.assert_array_equal(fk(qs)[k], fk(q))
        np.testing.assert_array_equal(jac(qs)[k], jac(q))
    with pytest.raises(ShapeError):
        fk(np.zeros(3))
    with pytest.raises(ShapeError):
        fk([0.0, math.nan, 0.0, 0.0])


def test_matches_robotics_toolbox(prrr_numeric):
    import roboticstoolbox as rtb
    from spatialmath import SE3

    d = prrr_numeric
    links = []
    for row in d.rows:
        kind = rtb.PrismaticMDH if row["joint_type"] == "prismatic" else rtb.RevoluteMDH
        fixed = {"theta": row["theta"]} if row["joint_type"] == "prismatic" else {"d": row["d"]}
        links.append(kind(a=row["a"], alpha=row["alpha"], offset=row["offset"], **fixed))
    robot = rtb.DHRobot(links, tool=SE3(d.tool), name="prrr")
    fk, jac0, jace = (
        d.chain.fk_function(),
        d.chain.jacobian_function("base"),
        d.chain.jacobian_function("tool"),
    )
    rng = np.random.default_rng(11)
    for q in random_q(rng, d.limits, 25):
        np.testing.assert_allclose(fk(q), robot.fkine(q).A, atol=TOL, rtol=0)
        np.testing.assert_allclose(jac0(q), robot.jacob0(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(jace(q), robot.jacobe(q), atol=TOL, rtol=0)


# --- random chains --------------------------------------------------------------------------------

ANGLES = st.one_of(
    st.sampled_from([0.0, math.pi / 2, -math.pi / 2, math.pi, math.pi / 6]),
    st.floats(-math.pi, math.pi),
)
LENGTHS_ST = st.floats(-1.0, 1.0)


@st.composite
def dh_chains(draw):
    n = draw(st.integers(1, 6))
    convention = draw(st.sampled_from(["modified", "standard"]))
    rows, q = [], []
    for _ in range(n):
        joint_type = draw(st.sampled_from(["revolute", "prismatic"]))
        revolute = joint_type == "revolute"
        rows.append(
            {
                "joint_type": joint_type,
                "a": draw(LENGTHS_ST),
                "alpha": draw(ANGLES),
                "d": draw(LENGTHS_ST) if revolute else 0.0,
                "theta": 0.0 if revolute else draw(ANGLES),
                "offset": draw(ANGLES if revolute else LENGTHS_ST),
            }
        )
        q.append(draw(ANGLES if revolute else LENGTHS_ST))
    xyz = [draw(LENGTHS_ST) for _ in range(3)]
    rpy = [draw(ANGLES) for _ in range(3)]
    return rows, convention, rpy_transform(xyz, rpy), np.array(q)


# FK: 1e-10 absolute (entries are O(10) m; an angle within 1e-12 rad of k pi / n is made exact,
# which moves the result by at most ~1e-11). Jacobian against central differences with h = 1e-6:
# truncation error O(h^2) ~ 1e-11 and rounding O(eps / h) ~ 1e-9 for O(10) m entries: 1e-7.
FK_TOL = 1e-10
FD_TOL = 1e-7


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(dh_chains())
def test_random_chains_fk_and_jacobian(chain_data):
    rows, convention, tool, q = chain_data
    chain = SymbolicChain.from_dh(rows, convention, tool, simplify=False)
    _, t_0p = numeric_frames(rows, convention, tool, q)
    np.testing.assert_allclose(chain.fk_function()(q), t_0p, atol=FK_TOL, rtol=0)
    jac_fd = finite_difference_jacobian(rows, convention, tool, q)
    np.testing.assert_allclose(chain.jacobian_function("base")(q), jac_fd, atol=FD_TOL, rtol=0)
    rt = t_0p[:3, :3].T
    body = np.vstack([rt @ jac_fd[:3], rt @ jac_fd[3:]])
    np.testing.assert_allclose(chain.jacobian_function("tool")(q), body, atol=FD_TOL, rtol=0)


# --- construction, options, errors ----------------------------------------------------------------


def test_from_robot_reads_the_robot_attributes(prrr_numeric):
    d = prrr_numeric
    rows = tuple(SimpleNamespace(**row) for row in d.rows)
    robot = SimpleNamespace(dh=rows, convention="modified", tool=d.tool, joint_names=tuple(d.names))
    chain = SymbolicChain.from_robot(robot, symbols={"joint[2].a": "l3"})
    assert chain.joint_names == tuple(d.names)
    assert chain.free_parameters == {sp.Symbol("l3", real=True)}
    q = np.array([0.1, 0.2, -0.3, 0.4])
    np.testing.assert_allclose(
        chain.fk_function(l3=0.5)(q), d.chain.fk_function()(q), atol=TOL, rtol=0
    )


def test_symbols_accept_expressions_and_names():
    l = sp.Symbol("ell", positive=True)
    rows = [{"joint_type": "revolute", "a": 1.0}, {"joint_type": "revolute", "a": 1.0}]
    chain = SymbolicChain.from_dh(
        rows, "standard", joint_names=["t1", "t2"], symbols={"joint[0].a": l, "joint[1].a": 2 * l}
    )
    x = chain.tool_transform()[0, 3]
    t1, t2 = chain.q
    assert sp.simplify(x - (l * sp.cos(t1) + 2 * l * sp.cos(t1 + t2))) == 0
    assert chain.parameters == {"joint[0].a": l, "joint[1].a": 2 * l}


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"convention": "general"}, ModelError),
        ({"symbols": {"joint[0].length": "l"}}, ArgumentError),
        ({"symbols": {"joint[5].a": "l"}}, ArgumentError),
        ({"symbols": {"joint[0].d": "l"}}, ArgumentError),  # the prismatic joint's variable
        ({"symbols": {"tool.x": "theta2"}}, ModelError),  # clashes with a joint variable
        ({"joint_names": ["a", "a", "b", "c"]}, ModelError),
        ({"tool": np.eye(3)}, ShapeError),
        ({"tool": 2 * np.eye(4)}, ModelError),
    ],
)
def test_invalid_descriptions(prrr_numeric, kwargs, error):
    d = prrr_numeric
    args = {"convention": "modified", "tool": d.tool, "joint_names": d.names, **kwargs}
    with pytest.raises(error):
        SymbolicChain.from_dh(d.rows, **args)


def test_joint_variable_slot_must_be_zero():
    with pytest.raises(ModelError, match="offset"):
        SymbolicChain.from_dh([{"joint_type": "revolute", "theta": 0.1}], "modified")
    with pytest.raises(ModelError, match="joint type"):
        SymbolicChain.from_dh([{"joint_type": "spherical"}], "modified")


@pytest.mark.slow
def test_outputs(prrr):
    src = prrr.to_python("jacobian", name="prrr_jacobian")
    namespace: dict = {}
    exec(src, namespace)
    q = np.array([0.2, 0.5, -0.8, 1.2])
    np.testing.assert_allclose(
        namespace["prrr_jacobian"](q, **LENGTHS),
        prrr.jacobian_function(**LENGTHS)(q),
        atol=TOL,
        rtol=0,
    )
    replacements, reduced = prrr.cse("fk")
    assert reduced.shape == (4, 4)
    for symbol, value in reversed(replacements):
        reduced = reduced.xreplace({symbol: value})
    assert is_zero(reduced - prrr.tool_transform())
    assert "\\sigma_{1}" in prrr.to_latex("jacobian", name="J", cse=True)
    assert prrr.to_latex("fk", name="T_{0P}").startswith("T_{0P} = \\left[")
    page = prrr.to_markdown()
    assert "T_{0P}" in page and "| 3 | theta3 | revolute |" in page
    with pytest.raises(ArgumentError, match="give values"):
        prrr.fk_function()
    with pytest.raises(ArgumentError):
        prrr.jacobian("world")
    with pytest.raises(ArgumentError):
        prrr.fk_function(l3=0.5, d4=0.5, l5=0.3, d5=0.5, wrist=1.0)


# --- the compiled core ----------------------------------------------------------------------------


def test_core_matches_symbolic():
    import armlab

    robot = armlab.load("prrr")
    chain = SymbolicChain.from_robot(robot, simplify=False)
    fk, jac0, jact = (
        chain.fk_function(),
        chain.jacobian_function("base"),
        chain.jacobian_function("tool"),
    )
    limits = np.asarray(robot.limits, dtype=float)
    qs = random_q(np.random.default_rng(5), limits, 25)
    for q in qs:
        np.testing.assert_allclose(robot.fk(q), fk(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(robot.jacobian(q), jac0(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(robot.jacobian(q, axes="base"), jac0(q), atol=TOL, rtol=0)
        np.testing.assert_allclose(robot.jacobian(q, axes="local"), jact(q), atol=TOL, rtol=0)
    np.testing.assert_allclose(robot.fk(qs), fk(qs), atol=TOL, rtol=0)
