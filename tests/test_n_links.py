"""The pipeline is not tied to two links: the 3-link arm, and the generic code at n = 2."""
import json

import numpy as np
import pytest

from sim.compare import main
from sim.core.model import load_model
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller
from tests.conftest import SEEDS, appendix_i_numpy, random_state


@pytest.mark.parametrize("seed", SEEDS)
def test_three_link_arm_with_massless_third_link_is_the_two_link_arm(seed):
    arm2, arm3 = load_model("arm2"), load_model("arm3")
    q, dq, _ = random_state(np.random.default_rng(seed), 3)
    q2, dq2 = q[:2], dq[:2]
    dq3 = np.r_[dq2, 0.0]
    # p3 = [m1, m2, m3, l1, l2, l3, mp, g] with m3 = 0: the third rod carries nothing
    p3 = np.array([1.0, 2.0, 0.0, 0.5, 0.5, 0.5, 0.0, 9.81])
    M3 = np.asarray(arm3.functions["M"](q, p3))
    V3 = np.asarray(arm3.functions["V"](q, dq3, p3)).ravel()
    G3 = np.asarray(arm3.functions["G"](q, p3)).ravel()
    np.testing.assert_allclose(M3[:2, :2], arm2.M(q2), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(V3[:2], arm2.V(q2, dq2), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(G3[:2], arm2.G(q2), rtol=1e-12, atol=1e-12)


def test_generic_ismc_at_n2_is_the_papers_two_link_law_along_a_run(arm2, tmp_path):
    """Every held torque of a Case II run equals eq. (15) with Appendix I's M, V, G."""
    ctl = design_controller("ismc", arm2, resolve_reading("paper"))
    settings = SimulationSettings(duration=1.0)
    case = paper_cases()["II"]
    traj = Simulator(arm2, ctl, settings, cache=tmp_path).simulate(case.x0, reference_input(case))
    t = traj.t[:-1]
    q_r = case.reference_angles(t)
    a = np.array([r.amplitude for r in case.references])
    dq_r, ddq_r = a * np.cos(t)[:, None], -a * np.sin(t)[:, None]
    for k in range(0, t.size, 97):
        q, dq, xi = traj.q[k], traj.dq[k], traj.xi[k]
        M, V, G = appendix_i_numpy(q, dq, arm2.p)
        e, de = q_r[k] - q, dq_r[k] - dq
        s = de + 13 * e + 13 * xi[:2] - xi[2:]
        u = M @ (ddq_r[k] + 13 * de + 13 * e) + V + G + 5 * np.sign(s)
        np.testing.assert_allclose(traj.u[k], u, rtol=1e-10, atol=1e-9)


def test_compare_runs_the_three_link_arm(tmp_path):
    assert main(["--model", "arm3", "--duration", "0.5", "--dt", "1e-3", "--no-plots",
                 "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["paper"] is None and data["closest_reading"] == {}
    run = next(r for r in data["runs"] if r["case"] == "III" and r["controller"] == "lqrt")
    assert len(run["mse"]) == 3 and set(run["step"]) == {"link3"}
    with np.load(tmp_path / run["trajectory"]) as d:
        assert d["q"].shape == (501, 3) and d["u"].shape == (500, 3)
        np.testing.assert_allclose(d["q"][0], [np.pi / 2, np.pi / 2, 0.0])


def test_appendix_ii_variant_is_refused_for_three_links(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--model", "arm3", "--variant", "appendix-ii", "--out", str(tmp_path)])
    assert exc.value.code == 2 and "only for the 2-link arm" in capsys.readouterr().err
