"""The model description: loading, validation messages, round trips, building in code."""

from __future__ import annotations

import inspect
import math
import textwrap

import numpy as np
import pytest

import armlab
from armlab.io import toml as _toml

MINIMAL = """
name = "two"
convention = "standard"
[[joint]]
name = "j1"
type = "revolute"
a = 1.0
limits_deg = [-90, 90]
[[joint]]
name = "j2"
type = "revolute"
a = 1.0
[[link]]
mass = 1.0
com = [-0.5, 0, 0]
inertia = [0.01, 0.1, 0.1, 0, 0, 0]
[[link]]
mass = 1.0
com = [-0.5, 0, 0]
inertia = [0.01, 0.1, 0.1, 0, 0, 0]
"""


def loads(text: str):
    return _toml.loads(textwrap.dedent(text), path="arm.toml")


def test_minimal_model_loads_with_units_converted():
    r = loads(MINIMAL)
    assert r.n == 2 and r.joint_names == ("j1", "j2")
    np.testing.assert_allclose(r.limits[0], [-math.pi / 2, math.pi / 2])
    assert r.limits[1].tolist() == [-math.inf, math.inf]
    np.testing.assert_array_equal(r.gravity_vector, [0, 0, -9.81])
    np.testing.assert_allclose(r.fk([0, 0])[:3, 3], [2, 0, 0])


@pytest.mark.parametrize("name", armlab.bundled_models())
def test_bundled_models_round_trip_exactly(name, tmp_path):
    r = armlab.load(name)
    path = tmp_path / f"{name}.toml"
    armlab.save(r, path)
    back = armlab.load(path)
    assert back.to_dict() == r.to_dict()
    assert back.equals(r)
    q = r.random_q(20, seed=3)
    np.testing.assert_array_equal(back.fk(q), r.fk(q))
    for a, b in zip(back.links, r.links):
        assert a.mass == b.mass
        np.testing.assert_array_equal(a.com, b.com)
        np.testing.assert_array_equal(a.inertia, b.inertia)
    # and once more: the written file is a fixed point
    assert _toml.dumps(back) == _toml.dumps(r)


def test_from_dh_round_trips_through_toml(tmp_path):
    r = armlab.Robot.from_dh(
        [
            dict(a=0.1, alpha=-1.2, d=0.3, type="revolute", offset=0.25),
            dict(theta=0.4, type="prismatic"),
        ],
        "modified",
        limits=[[-1, 1], [0, 0.5]],
        masses=[2.0, 1.0],
        coms=[[0, 0, 0.1], [0.1, 0, 0]],
        inertias=[np.diag([0.1, 0.2, 0.25]), np.diag([0.05, 0.05, 0.01])],
        tool=armlab.model.parts.pose_matrix([0.1, 0.2, 0.3], [0.3, -0.2, 0.1]),
        name="custom",
        poses={"home": [0.1, 0.2]},
    )
    armlab.save(r, tmp_path / "c.toml")
    back = armlab.load(tmp_path / "c.toml")
    assert back.to_dict() == r.to_dict()
    np.testing.assert_array_equal(back.fk([0.3, 0.1]), r.fk([0.3, 0.1]))


def test_prrr_design_values():
    r = armlab.load("prrr")
    assert r.convention == "modified"
    assert r.joint_types == ("prismatic", "revolute", "revolute", "revolute")
    rows = [(row.a, row.alpha, row.d) for row in r.dh]
    assert rows == [(0, 0, 0), (0, 0, 0), (0.5, -math.pi / 2, 0), (0, -math.pi / 2, 0.5)]
    np.testing.assert_array_equal(r.tool, armlab.model.parts.pose_matrix([0.3, 0, 0.5]))
    np.testing.assert_array_equal(r.gains["pd"]["kp"], [300000, 500, 2000, 1500])
    np.testing.assert_array_equal(r.gains["pd"]["kd"], [2000, 20, 1700, 50])
    assert all(link.mass > 0 for link in r.links)
    assert not any(link.explicit for link in r.links)  # computed from the design geometry
    assert np.isfinite(r.effort_limits).all()


# ----------------------------------------------------------------------------------------------------
# validation messages name the file, the key and the problem


def _replace(old: str, new: str) -> str:
    assert old in MINIMAL
    return MINIMAL.replace(old, new, 1)


@pytest.mark.parametrize(
    "text, exc, message",
    [
        (
            _replace('convention = "standard"', 'convention = "standard"\ngravty = [0, 0, -9.81]'),
            armlab.ParseError,
            "gravty: unknown key (did you mean 'gravity'?)",
        ),
        (_replace("a = 1.0", "lenght = 1.0"), armlab.ParseError, "joint[0].lenght: unknown key"),
        (_replace('name = "two"\n', ""), armlab.ParseError, "name: missing required key"),
        (
            _replace('type = "revolute"', ""),
            armlab.ParseError,
            "joint[0].type: missing required key",
        ),
        (
            _replace('type = "revolute"', 'type = "revolut"'),
            armlab.ParseError,
            "joint[0].type: expected 'revolute' or 'prismatic', got 'revolut' (did you mean 'revolute'?)",
        ),
        (_replace('type = "revolute"', 'type = "spherical"'), armlab.ParseError, "joint[0].type"),
        (
            _replace("a = 1.0", 'a = "one"'),
            armlab.ParseError,
            "joint[0].a: expected a number, got str 'one'",
        ),
        (
            _replace("a = 1.0", "a = nan"),
            armlab.ParseError,
            "joint[0].a: expected a finite number, got nan",
        ),
        (
            _replace("a = 1.0", "a = inf"),
            armlab.ParseError,
            "joint[0].a: expected a finite number, got inf",
        ),
        (
            _replace("a = 1.0", "a = true"),
            armlab.ParseError,
            "joint[0].a: expected a number, got bool",
        ),
        (
            _replace("mass = 1.0", "mass = -2.0"),
            armlab.ModelError,
            "link[0].mass: expected a mass >= 0 kg, got -2.0",
        ),
        (
            _replace("inertia = [0.01, 0.1, 0.1, 0, 0, 0]", "inertia = [0.01, 0.1, 0.5, 0, 0, 0]"),
            armlab.ModelError,
            "break the triangle inequality",
        ),
        (
            _replace("inertia = [0.01, 0.1, 0.1, 0, 0, 0]", "inertia = [0.1, 0.1, 0.1, 0.2, 0, 0]"),
            armlab.ModelError,
            "expected a positive semi-definite inertia",
        ),
        (
            _replace(
                "inertia = [0.01, 0.1, 0.1, 0, 0, 0]",
                "inertia = [[0.1, 0.01, 0], [0, 0.1, 0], [0, 0, 0.1]]",
            ),
            armlab.ModelError,
            "expected a symmetric matrix",
        ),
        (
            _replace("inertia = [0.01, 0.1, 0.1, 0, 0, 0]", "inertia = [0.1, 0.1]"),
            armlab.ParseError,
            "link[0].inertia: expected [ixx, iyy, izz, ixy, ixz, iyz]",
        ),
        (
            _replace("limits_deg = [-90, 90]", "limits_deg = [90, -90]"),
            armlab.ModelError,
            "joint[0].limits_deg: expected min < max",
        ),
        (
            _replace("limits_deg = [-90, 90]", "limits_deg = [10, 10]"),
            armlab.ModelError,
            "expected min < max",
        ),
        (
            _replace("limits_deg = [-90, 90]", "limits_deg = [-90, 90]\nlimits = [-1, 1]"),
            armlab.ParseError,
            "give either 'limits' or 'limits_deg', not both",
        ),
        (
            _replace("limits_deg = [-90, 90]", "limits = [-1]"),
            armlab.ParseError,
            "joint[0].limits: expected a list of 2 numbers, got a list of 1",
        ),
        (
            _replace("a = 1.0", "a = 1.0\ntheta = 0.3"),
            armlab.ModelError,
            "theta is the variable of this revolute joint and must be 0",
        ),
        (
            MINIMAL.rsplit("[[link]]", 1)[0],
            armlab.ModelError,
            "expected one [[link]] per joint (2), got 1",
        ),
        (
            _replace('convention = "standard"', 'convention = "craig"'),
            armlab.ParseError,
            "convention: expected one of",
        ),
        (
            MINIMAL + "[poses]\nhome = [0, 0, 0]\n",
            armlab.ParseError,
            "poses.home: expected a list of 2 numbers",
        ),
        (
            MINIMAL + "[poses]\nhome = [3.0, 0]\n",
            armlab.ModelError,
            "poses.home[0]: 3.0 is outside joint 1's limits",
        ),
        (
            _replace('name = "two"', 'name = "two"\nformat = 2'),
            armlab.ParseError,
            "format: expected format 1",
        ),
        (_replace("mass = 1.0", ""), armlab.ParseError, "link[0].com: given without 'mass'"),
        ("name = [", armlab.ParseError, "arm.toml: not valid TOML"),
    ],
)
def test_validation_errors_are_clear(text, exc, message):
    with pytest.raises(exc) as e:
        loads(text)
    assert message in str(e.value), str(e.value)
    assert str(e.value).startswith("arm.toml"), str(e.value)


def test_load_errors_for_names_and_paths(tmp_path):
    with pytest.raises(
        armlab.ParseError, match=r"no bundled model named 'prr' \(did you mean 'prrr'\?\)"
    ):
        armlab.load("prr")
    with pytest.raises(armlab.ParseError, match="no such file"):
        armlab.load(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text(MINIMAL.replace("mass = 1.0", "mass = -1.0", 1))
    with pytest.raises(armlab.ModelError, match=str(bad).replace(".", r"\.")):
        armlab.load(bad)


def test_kinematics_only_model_is_allowed():
    text = MINIMAL.split("[[link]]")[0]
    r = loads(text)
    assert not r.has_inertia
    assert r.fk([0.1, 0.2]).shape == (4, 4)


def test_general_convention_matches_dh():
    """The same arm written with explicit placements and axes gives the same FK as its DH table."""
    dh = loads(MINIMAL)
    general = loads(
        """
        name = "two-general"
        convention = "general"
        [[joint]]
        name = "j1"
        type = "revolute"
        axis = [0, 0, 1]
        [[joint]]
        name = "j2"
        type = "revolute"
        xyz = [1.0, 0, 0]
        axis = [0, 0, -1]
        [tool]
        xyz = [1.0, 0, 0]
        """
    )
    for q in np.random.default_rng(1).uniform(-2, 2, (20, 2)):
        np.testing.assert_allclose(general.fk([q[0], -q[1]])[:3, 3], dh.fk(q)[:3, 3], atol=1e-14)


def test_robot_is_not_mutable_through_its_arrays():
    r = armlab.load("prrr")
    with pytest.raises(ValueError):
        r.limits[0, 0] = 5.0
    with pytest.raises(ValueError):
        r.tool[0, 3] = 1.0
    home = r.pose("home")
    home[0] = 99.0
    assert r.pose("home")[0] != 99.0
    with pytest.raises(armlab.ModelError, match=r"no pose named .hom. \(did you mean 'home'\?\)"):
        r.pose("hom")


def test_payload_is_merged_into_the_last_link():
    r = armlab.load("prrr")
    p = r.with_payload(2.0, com=[0.0, 0.0, 0.05], inertia=np.diag([0.01, 0.01, 0.004]))
    last, new = r.links[-1], p.links[-1]
    assert new.mass == pytest.approx(last.mass + 2.0, rel=1e-15)
    payload_com = r.tool[:3, :3] @ [0, 0, 0.05] + r.tool[:3, 3]
    np.testing.assert_allclose(
        new.com, (last.mass * last.com + 2.0 * payload_com) / new.mass, atol=1e-15
    )

    # parallel-axis theorem about the new CoM, written out independently
    def shifted(m, inertia, c, about):
        d = c - about
        return inertia + m * (d @ d * np.eye(3) - np.outer(d, d))

    expected = shifted(last.mass, last.inertia, last.com, new.com) + shifted(
        2.0, np.diag([0.01, 0.01, 0.004]), payload_com, new.com
    )
    np.testing.assert_allclose(new.inertia, expected, atol=1e-14)
    np.testing.assert_array_equal(p.fk([0.3, 0.1, -0.2, 0.4]), r.fk([0.3, 0.1, -0.2, 0.4]))
    assert [link.mass for link in p.links[:-1]] == [link.mass for link in r.links[:-1]]
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(armlab.ModelError, match="payload mass"):
            r.with_payload(bad)
    with pytest.raises(armlab.ModelError, match="not those of a rigid body"):
        r.with_payload(1.0, inertia=np.diag([0.1, 0.1, 0.5]))


def test_step_experiment_is_read_validated_and_written_back(tmp_path):
    r = armlab.load("prrr")
    e = r.step_experiment()
    np.testing.assert_allclose(e["goal"] - e["q0"], [0.1, math.pi / 6, -math.pi / 6, math.pi / 6])
    assert (e["t_step"], e["duration"], e["dt"]) == (0.5, 5.0, 0.001)
    with pytest.raises(armlab.ModelError, match="no experiment named 'stpe'"):
        r.step_experiment("stpe")
    bad = MINIMAL + "[experiment.step]\nstart = [0, 0]\nstep = [3.0, 0]\n"
    with pytest.raises(
        armlab.ModelError, match=r"experiment.step.step\[0\]: the goal 3.0 is outside"
    ):
        loads(bad)
    with pytest.raises(armlab.ParseError, match="no pose named 'hom'"):
        loads(
            MINIMAL + '[poses]\nhome = [0, 0]\n[experiment.step]\nstart = "hom"\nstep = [0.1, 0]\n'
        )


COMPILED = (
    "fk", "fk_all", "jacobian", "jacobian_dot_qd", "rnea", "mass_matrix", "coriolis", "gravity",
    "bias", "forward_dynamics", "inverse_mass_matrix", "kinetic_energy", "potential_energy",
)  # fmt: skip


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_methods_have_one_docstring_the_cores(name):
    """help(Robot.rnea) and help(robot.rnea) show the same text, the compiled core's; a robot calls
    the core's bound method directly (no Python layer on the single-call path)."""
    from armlab import _core

    robot = armlab.load("prrr")
    core_doc = getattr(_core.Model, name).__doc__
    assert core_doc
    assert getattr(armlab.Robot, name).__doc__ == core_doc
    assert getattr(robot, name).__doc__ == core_doc
    assert inspect.signature(getattr(armlab.Robot, name)) == inspect.signature(
        getattr(_core.Model, name)
    )
    assert type(robot.__dict__[name]).__name__ == "builtin_function_or_method"
    # the class attribute is callable with the robot first, like any method
    q = robot.pose("home")
    params = list(inspect.signature(getattr(_core.Model, name)).parameters.values())[1:]
    args = (q,) * sum(
        p.default is inspect.Parameter.empty and p.kind != p.KEYWORD_ONLY for p in params
    )
    want = getattr(robot, name)(*args)
    np.testing.assert_array_equal(getattr(armlab.Robot, name)(robot, *args), want)


def test_a_kinematics_only_robot_binds_no_dynamics():
    robot = armlab.Robot.from_dh([(1.0, 0, 0, 0)], "standard", joint_types=["revolute"])
    assert "fk" in robot.__dict__ and "rnea" not in robot.__dict__
    assert robot.rnea.__doc__ == armlab.Robot.rnea.__doc__
    with pytest.raises(armlab.ModelError, match="no inertial parameters"):
        robot.rnea([0], [0], [0])
