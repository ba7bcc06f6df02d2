"""URDF input checked for what it means (#25 rows 9-12, #24 "URDF input"): limits >= 0,
masses, inertias, lengths and axes within a stated range (``--force`` for the unusual), one
line without NumPy warnings, fixed leaves are no branch, semidefinite inertias are physical,
misspelt tags are warned of with their line (``--strict`` refuses them), and a moving joint
without ``<limit>`` says what is assumed. Every case runs ``python -m derive``'s ``main``."""
import json
import warnings

import numpy as np
import pytest

from derive.__main__ import main
from tests.urdf.test_bad_input import GOOD


def _derive(tmp_path, capsys, text, *flags):
    (tmp_path / "arm.urdf").write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a NumPy overflow would raise here
        code = main(["--urdf", str(tmp_path / "arm.urdf"), "--out", str(tmp_path / "out"),
                     "--quiet", *flags])
    captured = capsys.readouterr()
    return code, captured.err.strip().splitlines()


def _refused(tmp_path, capsys, text, needle, *flags):
    code, err = _derive(tmp_path, capsys, text, *flags)
    assert code == 2 and len(err) == 1 and needle in err[0], err
    assert not (tmp_path / "out").exists()
    return err[0]


# --- #25 row 9: negative effort and velocity limits

@pytest.mark.parametrize("key", ["effort", "velocity"])
def test_a_negative_limit_is_refused(tmp_path, capsys, key):
    text = GOOD.replace(f'{key}="{10 if key == "effort" else 2}"', f'{key}="-10"', 1)
    _refused(tmp_path, capsys, text, f"joint 'j1' <limit {key}>: -10.0 is negative")


# --- #25 rows 10 and 11: beyond any real arm, refused in one line; --force takes it

@pytest.mark.parametrize("old, new, needle", [
    ('value="0.5"', 'value="1e308"', "link 'l2' <mass value>: 1e+308 kg is beyond"),
    ('izz="0.01"/></inertial>\n  </link>\n</robot>', 'izz="1e308"/></inertial>\n  </link>\n</robot>',
     "link 'l2' <inertia>: 1e+308 kg m^2 is beyond"),
    ('xyz="0.2 0 0"', 'xyz="1e308 0 0"', "joint 'j2' <origin xyz>: 1e+308 m is beyond"),
    ('<axis xyz="0 0 1"/>', '<axis xyz="1e308 1e308 1e308"/>', "joint 'j1' <axis xyz>: its length"),
])
def test_a_number_beyond_any_real_arm_is_one_line(tmp_path, capsys, old, new, needle):
    line = _refused(tmp_path, capsys, GOOD.replace(old, new, 1), needle)
    assert "--force" in line and "moves no mass" not in line


def test_force_takes_an_unusual_mass_and_a_long_axis(tmp_path, capsys):
    text = GOOD.replace('value="0.5"', 'value="20000"').replace(
        '<axis xyz="0 0 1"/>', '<axis xyz="0 0 1e300"/>', 1)
    code, err = _derive(tmp_path, capsys, text, "--force")
    assert code == 0, err
    from sim.core.model import load_model

    model = load_model(tmp_path / "out")
    assert np.isfinite(model.M([0.3, 0.4])).all()


# --- #25 row 12: an endless or huge file is read with a limit

def test_an_endless_urdf_is_refused_in_one_line(tmp_path, capsys):
    code = main(["--urdf", "/dev/zero", "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "larger than the 64 MiB" in err[0], err


def test_deeply_nested_xml_is_refused_in_one_line(tmp_path, capsys):
    text = GOOD.replace("</robot>", "<gazebo>" + "<a>" * 100_000 + "</a>" * 100_000
                        + "</gazebo></robot>")
    _refused(tmp_path, capsys, text, "nested more than 64 deep")


def test_a_doctype_is_refused_and_no_entity_is_read(tmp_path, capsys):
    text = ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
            + GOOD.replace('name="two"', 'name="&x;"'))
    _refused(tmp_path, capsys, text, "line 2: a <!DOCTYPE>")


# --- #24: a leaf reached only through fixed joints is not a branch

def test_a_tool_frame_beside_the_next_joint_is_no_branch(tmp_path, capsys):
    text = GOOD.replace("</robot>", '  <joint name="tool" type="fixed"><parent link="l1"/>'
                        '<child link="tool_frame"/><origin xyz="0 0.1 0"/></joint>\n'
                        '  <link name="tool_frame"/>\n</robot>')
    code, err = _derive(tmp_path, capsys, text)
    assert code == 0 and err == [], err
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["source"]["tip"] == "l2" and manifest["joint_names"] == ["j1", "j2"]


# --- #24: semidefinite inertias that satisfy the triangle inequality are physical

def test_a_rod_with_a_zero_principal_moment_is_accepted(tmp_path, capsys):
    text = GOOD.replace('ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>\n'
                        '  </link>\n</robot>', 'ixx="0" ixy="0" ixz="0" iyy="0.01" iyz="0" '
                        'izz="0.01"/></inertial>\n  </link>\n</robot>')
    code, err = _derive(tmp_path, capsys, text)
    assert code == 0 and err == [], err


def test_principal_moments_that_break_the_triangle_inequality_are_refused(tmp_path, capsys):
    text = GOOD.replace('iyy="0.01" iyz="0" izz="0.01"', 'iyy="0.01" iyz="0" izz="0.05"', 1)
    _refused(tmp_path, capsys, text, "link 'l1' <inertia>: not a physical inertia: principal "
                                     "moments 0.01, 0.01, 0.05 kg m^2 that break the triangle")


# --- #24: misspelt elements and attributes, warned with their line; --strict refuses them

INERTAIL = GOOD.replace("<inertial>", "<inertail>", 1).replace("</inertial>", "</inertail>", 1)


def test_a_misspelt_element_is_warned_of_with_its_line(tmp_path, capsys):
    code, err = _derive(tmp_path, capsys, INERTAIL)
    assert code == 0
    assert any("line 9: <link name='l1'> holds <inertail>, which URDF does not define" in line
               for line in err), err
    assert any("line 8: link 'l1', which joint 'j1' moves, has no <inertial>" in line
               for line in err), err
    assert len(err) == 2 and all(line.startswith("armctl: ") for line in err)


def test_strict_refuses_a_misspelt_element(tmp_path, capsys):
    _refused(tmp_path, capsys, INERTAIL, "holds <inertail>", "--strict")


def test_a_misspelt_attribute_is_warned_of(tmp_path, capsys):
    code, err = _derive(tmp_path, capsys, GOOD.replace('<axis xyz="0 0 1"/>', '<axis xzy="0 0 1"/>', 1))
    assert code == 0 and len(err) == 1
    assert "line 5: <joint name='j1'> <axis> has the attribute 'xzy'" in err[0], err


def test_namespaced_and_extension_markup_is_not_warned_of(tmp_path, capsys):
    text = GOOD.replace('<robot name="two">', '<robot name="two" xmlns:xacro="x">').replace(
        "</robot>", "<gazebo><anything/></gazebo><xacro:property name='a' value='1'/></robot>")
    code, err = _derive(tmp_path, capsys, text)
    assert code == 0 and err == [], err


# --- #24: a moving joint without <limit> says what is assumed

def test_a_moving_joint_without_limit_says_what_is_assumed(tmp_path, capsys):
    text = GOOD.replace('<limit effort="10" velocity="2" lower="-1" upper="1"/>', "", 1)
    code, err = _derive(tmp_path, capsys, text)
    assert code == 0 and len(err) == 1, err
    assert ("line 3: joint 'j1' is revolute without <limit>, which URDF requires; assumed: no "
            "effort, velocity or position limit") in err[0]
    (tmp_path / "strict").mkdir()
    _refused(tmp_path / "strict", capsys, text, "without <limit>", "--strict")


# --- #25 row 22: a long chain gets an estimate first; beyond 30 joints it needs --force

def _chain(n: int) -> str:
    parts = ['<robot name="chain">', '<link name="l0"/>']
    for i in range(1, n + 1):
        axis = ("1 0 0", "0 1 0", "0 0 1")[i % 3]
        parts.append(f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/>'
                     f'<child link="l{i}"/><origin xyz="0 0.1 0.2" rpy="0.1 0.2 0.3"/>'
                     f'<axis xyz="{axis}"/><limit effort="10" velocity="2" lower="-1" '
                     'upper="1"/></joint>')
        parts.append(f'<link name="l{i}"><inertial><mass value="1"/><inertia ixx="0.02" '
                     'ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>')
    return "\n".join([*parts, "</robot>"])


def test_a_chain_beyond_30_joints_is_refused_with_its_estimate(tmp_path, capsys):
    line = _refused(tmp_path, capsys, _chain(40), "the chain has 40 joints; derive takes at "
                                                  "most 30 without --force")
    assert "min" in line and "MB of output" in line and "of memory" in line


def test_the_estimate_grows_as_measured():
    from derive.__main__ import estimate

    seconds, size, memory = estimate(50)  # measured: 806 s, 370 MB, 1.64 GB
    assert 0.5 < seconds / 806 < 2 and 0.5 < size / 370e6 < 2 and 0.5 < memory / 1.64e9 < 2
    seconds, size, _ = estimate(18)  # measured: 24 s, 48 MB
    assert 0.5 < seconds / 24 < 2 and 0.5 < size / 48e6 < 2
