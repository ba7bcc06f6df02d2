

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
