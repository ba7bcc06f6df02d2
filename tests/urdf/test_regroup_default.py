"""A URDF chain is simulated as it was derived: regrouping its LDL^T solve would not pay
(:func:`sim.engine.collect.regroup_pays`), so the simulator's and the export's default leave
it, the paper's arm derived from its URDF included (a planar arm, but a chain's model)."""
import pytest

from sim.core.model import load_model
from sim.engine.backends.codegen import varying_operations
from sim.engine.collect import REGROUP_GROWTH, collected
from sim.engine.graph import default_regroup
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.runs import design_controller


@pytest.mark.parametrize("name", ["ur5", "panda", "paper_arm2"])
def test_a_chain_is_not_regrouped_by_default(urdf_models, name):
    model = load_model(urdf_models / name)
    f = model.functions["f"]
    derived, regrouped = (varying_operations(g, [f.index_in("p")])
                          for g in (f, collected(f, ("p",))))
    assert regrouped > 3 * derived      # the bound, REGROUP_GROWTH times, is far below
    assert REGROUP_GROWTH < 3 and not default_regroup(model)
    sim = Simulator(model, design_controller("computed_torque", model),
                    SimulationSettings(dt=1e-3, duration=0.01), mode="vm")
    assert not sim.options.regroup
