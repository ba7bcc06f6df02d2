"""A fourth controller is one new file in sim/controllers/, picked up by the registry."""
import textwrap

import numpy as np

import sim.controllers as controllers
from sim.core.scenarios import paper_cases
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator

PD = '''
"""A PD law with gravity compensation, as a user would add it."""
from dataclasses import dataclass

import casadi as ca

from sim.controllers.base import ControllerSpec


@dataclass(frozen=True)
class PDSettings:
    kp: float = 100.0
    kd: float = 20.0


class PD:
    name = "pd"
    n_states = 0

    def __init__(self, settings, model):
        self.s, self.n, self.p, self.G = settings, model.n, model.p, model.functions["G"]

    def initial_state(self, x0, ref0):
        return ca.DM.zeros(0)

    def output(self, x, xi, ref):
        q, dq = x[: self.n], x[self.n:]
        return self.s.kp * (ref.q - q) + self.s.kd * (ref.dq - dq) + self.G(q, self.p)

    def integrand(self, x, xi, ref, u):
        return ca.DM.zeros(0)


SPEC = ControllerSpec("pd", "PD", PDSettings, lambda st, model, linear: PD(st, model))
'''


def test_registry_lists_the_paper_controllers_in_order():
    assert list(controllers.registry())[:3] == ["ismc", "oismc", "lqrt"]


def test_new_file_is_a_new_controller(tmp_path, monkeypatch, arm2):
    (tmp_path / "pd.py").write_text(textwrap.dedent(PD))
    monkeypatch.setattr(controllers, "__path__", [*controllers.__path__, str(tmp_path)])
    spec = controllers.registry()["pd"]
    ctl = spec.design(spec.settings(), arm2, None)
    case = paper_cases()["I"]
    sim = Simulator(arm2, ctl, SimulationSettings(duration=3.0), mode="vm")
    traj = sim.simulate(case.x0, reference_input(case))
    np.testing.assert_allclose(traj.q[-1], [0.7854, 0.7854], atol=1e-3)


def test_paper_names_are_the_paper_laws_and_the_baselines_follow():
    """The paper's three laws carry ``paper=True``; the baselines come after them."""
    specs = controllers.registry()
    assert controllers.paper_names() == ["ismc", "oismc", "lqrt"]
    assert controllers.paper_names() == [name for name, spec in specs.items() if spec.paper]
    assert controllers.names() == list(specs)
    assert controllers.names()[3:5] == ["computed_torque", "super_twisting"]
    colours = [spec.color for spec in specs.values()]
    assert None not in colours and len(set(colours)) == len(colours)


def test_paper_names_read_the_flag_from_the_source(tmp_path, monkeypatch):
    """A law that says ``paper=True`` in its SPEC is listed, one that says nothing is not,
    and neither is imported to find out."""
    for name, flag in (("pd", ""), ("pd_paper", ", paper=True")):
        source = textwrap.dedent(PD).replace('"pd", "PD"', f'"{name}", "PD"')
        source = source.replace("PD(st, model))", f"PD(st, model){flag})")
        source = "raise ImportError('imported')\n" + source
        (tmp_path / f"{name}.py").write_text(source)
    monkeypatch.setattr(controllers, "__path__", [*controllers.__path__, str(tmp_path)])
    assert controllers.paper_names() == ["ismc", "oismc", "lqrt", "pd_paper"]
    assert {"pd", "pd_paper"} <= set(controllers.names())
