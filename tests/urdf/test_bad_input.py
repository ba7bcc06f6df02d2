"""Bad URDF input and bad --out folders: exit 2, one line naming the element or path,
and nothing written, half-written or deleted."""
import json

import pytest

from derive.__main__ import main

GOOD = """<robot name="two">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="2" lower="-1" upper="1"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="2" lower="-1" upper="1"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
</robot>
"""

BRANCH = """  <joint name="j3" type="revolute"><parent link="l1"/><child link="camera"/>
    <axis xyz="0 0 1"/><limit effort="1" velocity="1" lower="-1" upper="1"/></joint>
  <link name="camera"><inertial><mass value="0.1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
</robot>"""

CASES = {
    "malformed XML": (GOOD.replace("</robot>", ""), [], "malformed XML"),
    "negative mass": (GOOD.replace('value="0.5"', 'value="-0.5"'), [], "link 'l2' <mass value>"),
    "zero mass, inertia": (GOOD.replace('value="0.5"', 'value="0"'), [], "link 'l2' <inertial>: zero mass"),
    "indefinite inertia": (GOOD.replace('ixx="0.01" ixy="0"', 'ixx="0.01" ixy="0.5"', 1), [],
                           "link 'l1' <inertia>: not a physical inertia: a negative principal moment"),
    "floating on chain": (GOOD.replace('name="j2" type="revolute"', 'name="j2" type="floating"'),
                          [], "joint 'j2' on the chain is floating"),
    "planar on chain": (GOOD.replace('name="j2" type="revolute"', 'name="j2" type="planar"'),
                        [], "joint 'j2' on the chain is planar"),
    "mimic on chain": (GOOD.replace('<axis xyz="0 0 1"/>\n    <limit effort="10" velocity="2" '
                                    'lower="-1" upper="1"/>\n  </joint>\n  <link name="l2">',
                                    '<axis xyz="0 0 1"/><mimic joint="j1"/>\n  </joint>\n'
                                    '  <link name="l2">'), [], "joint 'j2' <mimic"),
    "unknown joint type": (GOOD.replace('type="revolute"', 'type="hinge"', 1), [], "joint 'j1' type"),
    "bad origin": (GOOD.replace('xyz="0 0 0.1"', 'xyz="0 0"'), [], "joint 'j1' <origin xyz>"),
    "unknown parent": (GOOD.replace('<parent link="l1"/>', '<parent link="l9"/>'), [],
                       "joint 'j2' <parent link>: no link named 'l9'"),
    "zero axis": (GOOD.replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', 1), [], "joint 'j1' <axis xyz>"),
    "unknown base": (GOOD, ["--base", "nowhere"], "--base: no link named 'nowhere'"),
    "unknown tip": (GOOD, ["--tip", "nowhere"], "--tip: no link named 'nowhere'"),
    "tip not below base": (GOOD, ["--base", "l2", "--tip", "l1"], "--tip: link 'l1' is not below"),
    "no moving joint": (GOOD, ["--base", "l2"], "no revolute, continuous or prismatic joint"),
    "branching": (GOOD.replace("</robot>", BRANCH), [],
                  "branches at link 'l1' into the leaves l2, camera (each beyond a moving joint); choose "
                  "the chain's end with --tip"),
    "massless moving body": (GOOD.replace('value="0.5"', 'value="0"').replace(
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>\n  </link>\n</robot>',
        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>\n  </link>\n</robot>'),
        [], "joint 'j2' moves no mass or inertia"),
}


def _run(argv, capsys):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.err.strip().splitlines(), captured.out


def test_the_good_file_derives(tmp_path, capsys):
    (tmp_path / "two.urdf").write_text(GOOD)
    assert main(["--urdf", str(tmp_path / "two.urdf"), "--out", str(tmp_path / "two")]) == 0
    manifest = json.loads((tmp_path / "two" / "manifest.json").read_text())
    assert manifest["joint_names"] == ["j1", "j2"]
    assert manifest["joints"][0]["limit"] == {"effort": 10.0, "velocity": 2.0, "lower": -1.0,
                                             "upper": 1.0}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_urdf_exits_2_with_one_line_and_writes_nothing(case, tmp_path, capsys):
    text, flags, needle = CASES[case]
    (tmp_path / "bad.urdf").write_text(text)
    out = tmp_path / "model"
    code, err, _ = _run(["--urdf", str(tmp_path / "bad.urdf"), "--out", str(out), *flags], capsys)
    assert code == 2
    assert len(err) == 1 and needle in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.urdf"]


def test_missing_file_is_named(tmp_path, capsys):
    code, err, _ = _run(["--urdf", str(tmp_path / "absent.urdf"), "--out", str(tmp_path / "m")],
                        capsys)
    assert code == 2 and len(err) == 1 and "absent.urdf: no such file" in err[0]


def test_out_holding_other_files_is_refused_and_kept(tmp_path, capsys):
    (tmp_path / "two.urdf").write_text(GOOD)
    out = tmp_path / "notes"
    out.mkdir()
    (out / "thesis.tex").write_text("mine")
    code, err, _ = _run(["--urdf", str(tmp_path / "two.urdf"), "--out", str(out)], capsys)
    assert code == 2 and len(err) == 1 and "thesis.tex" in err[0]
    assert [p.name for p in out.iterdir()] == ["thesis.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes", "two.urdf"]


def test_generated_model_with_an_extra_file_is_refused(tmp_path, capsys):
    (tmp_path / "two.urdf").write_text(GOOD)
    out = tmp_path / "two"
    assert main(["--urdf", str(tmp_path / "two.urdf"), "--out", str(out)]) == 0
    (out / "extra.txt").write_text("x")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code, err, _ = _run(["--urdf", str(tmp_path / "two.urdf"), "--out", str(out)], capsys)
    assert code == 2 and "extra.txt" in err[0]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_rederiving_replaces_a_model_byte_for_byte(tmp_path, capsys):
    (tmp_path / "two.urdf").write_text(GOOD)
    out = tmp_path / "two"
    assert main(["--urdf", str(tmp_path / "two.urdf"), "--out", str(out)]) == 0
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    assert main(["--urdf", str(tmp_path / "two.urdf"), "--out", str(out)]) == 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["two", "two.urdf"]


@pytest.mark.parametrize("argv, needle", [
    (["--links", "2", "--urdf", "x.urdf"], "--links: not with --urdf"),
    (["--tip", "l1"], "--tip: only with --urdf"),
    (["--urdf", "x.urdf", "--name", "../up"], "--name"),
])
def test_bad_flags_exit_2(argv, needle, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(argv)
    assert exit_info.value.code == 2 and needle in capsys.readouterr().err


def test_a_point_mass_and_a_massless_frame_are_accepted(tmp_path):
    """mass > 0 with a zero tensor is a point mass; mass 0 with a zero tensor a frame."""
    text = GOOD.replace('<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>'
                        '</inertial>\n  </link>\n</robot>',
                        '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>\n'
                        '  </link>\n</robot>').replace("</robot>", BRANCH.replace(
                            '<link name="camera"/>', '<link name="camera"><inertial><mass value="0"/>'
                            '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
                            '</inertial></link>'))
    (tmp_path / "point.urdf").write_text(text)
    assert main(["--urdf", str(tmp_path / "point.urdf"), "--tip", "l2",
                 "--out", str(tmp_path / "point")]) == 0


@pytest.mark.parametrize("argv, model, source", [
    (["--name", "myarm", "--out", "bar"], "myarm", "myarm.c"),     # --name names the model
    (["--out", "my-arm"], "my-arm", "my_arm.c"),                   # any folder name works:
    (["--name", "x.v2", "--out", "q"], "x.v2", "x_v2.c"),           # the C file is named
    (["--out", "2arm"], "2arm", "m_2arm.c"),                        # after a C identifier
])
def test_model_and_folder_names_that_are_not_c_identifiers(argv, model, source, tmp_path,
                                                           monkeypatch, capsys):
    from sim.core.model import load_model

    monkeypatch.chdir(tmp_path)
    (tmp_path / "two.urdf").write_text(GOOD)
    assert main(["--urdf", "two.urdf", "--quiet", *argv]) == 0
    folder = tmp_path / argv[-1]
    manifest = json.loads((folder / "manifest.json").read_text())
    assert (manifest["model"], manifest["c_source"]) == (model, source)
    loaded = load_model(str(folder))
    assert loaded.name == model and loaded.n == 2
