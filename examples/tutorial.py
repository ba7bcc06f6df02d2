"""armctl in a dozen lines: load the paper's arm, design a controller, run it, plot it.

Run it from any folder once armctl is installed (``pip install armctl``, or
``.venv/bin/python examples/tutorial.py`` in a checkout); it writes ``tutorial.png`` there.
"""
import matplotlib.pyplot as plt

from sim.core.metrics import measure
from sim.core.model import load_model
from sim.core.scenarios import paper_cases
from sim.engine import SimulationSettings, Simulator
from sim.studies.common.runs import design_controller

model = load_model("arm2")                       # the paper's 2-link arm (Table 3)
controller = design_controller("ismc", model)    # integral sliding mode, the paper's gains
case = paper_cases()["I"]                        # both links step to 0.7854 rad
simulator = Simulator(model, controller, SimulationSettings(dt=1e-4, duration=5.0))
run = simulator.simulate(case.x0, case)   # compiled once, then cached
print(f"q(5 s) = {run.q[-1].round(3)} rad, MSE = {measure(run, case).mse.round(4)} rad^2")

plt.plot(run.t, run.q, label=["q1", "q2"])
plt.plot(run.t, case.reference_angles(run.t), "k--", lw=0.8, label=["q1 ref", "q2 ref"])
plt.xlabel("time t (s)"), plt.ylabel("joint angle (rad)"), plt.legend()
plt.savefig("tutorial.png", dpi=100)
