"""``--scenario`` on a URDF arm: a reference beyond a joint's limit is refused up front."""
from sim.core.model import load_model
from tests.test_scenario_cli import _refused


def test_a_reference_beyond_a_joints_limit_is_refused_with_joint_time_and_limit(
        tmp_path, capsys, urdf_models):
    from sim.compare import main

    model = urdf_models / "ur5"
    arm = load_model(model)
    upper = arm.limits.upper[0]
    lines = ["[[case]]", 'name = "far"', "[case.defaults]", 'kind = "hold"',
             f"[case.joints.{arm.joint_names[0]}]", 'kind = "points"', "times = [0.0, 1.0]",
             f"positions = [0.0, {upper + 0.5}]"]
    path = tmp_path / "far.toml"
    path.write_text("\n".join(lines) + "\n")
    err = _refused(main, ["--model", str(model), "--scenario", str(path), "--duration", "2",
                          "--out", str(tmp_path / "r")], capsys)
    assert arm.joint_names[0] in err and "limit" in err and " s" in err
