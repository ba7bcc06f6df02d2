"""``armctl excite``: an exciting periodic trajectory for identification, within the limits.

Designs a finite Fourier series per joint (:mod:`sim.identification.excitation`) that keeps
every joint within its position, velocity and acceleration limits and minimises the
condition number of the stacked base regressor, and writes into ``--out``:

- ``excitation.toml``, a scenario of the recorded-trajectory kind (``--scenario``), and
  ``excitation.csv`` beside it (``t, q_<joint>...``, s and rad or m);
- ``controller.csv`` for a real robot's controller: ``t``, then ``q_``, ``dq_`` and
  ``ddq_`` of every joint;
- ``excitation.json``: the settings, the coefficients, the limits, the largest fraction of
  each limit reached (checked at ``--rate`` over a period), and the condition numbers of
  the design and of a random Fourier trajectory scaled to the same limits.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from armctl.base.argtypes import number, seed, whole_number
from armctl.base.command import Parser, one_line_warnings
from sim.cli.options import load_model_or_exit

__all__ = ["main"]


def _parser(prog: str) -> Parser:
    parser = Parser(prog=prog, description="Design a periodic exciting trajectory (Fourier "
                                           "series per joint) within the joint limits, of "
                                           "least regressor condition number.")
    parser.add_argument("--model", required=True, help="a URDF model folder or name")
    parser.add_argument("--out", type=Path, default=Path("excitation"), metavar="DIR",
                        help="output folder (default excitation)")
    parser.add_argument("--harmonics", type=whole_number("--harmonics", 1, 20), default=5,
                        help="harmonics per joint (default 5)")
    parser.add_argument("--frequency", type=number("--frequency", 0.0, 10.0, low_open=True),
                        default=0.1, metavar="HZ", help="base frequency (default 0.1 Hz: a "
                                                        "10 s period)")
    parser.add_argument("--periods", type=whole_number("--periods", 1, 1000), default=1,
                        help="periods written (default 1)")
    parser.add_argument("--rate", type=number("--rate", 1.0, 1e5), default=1000.0,
                        metavar="HZ", help="samples per second of the CSV files and of the "
                                           "limit check (default 1000)")
    parser.add_argument("--acceleration", type=number("--acceleration", 0.0, low_open=True),
                        default=10.0, help="acceleration limit of every joint, rad/s^2 or "
                                           "m/s^2 (URDF states none; default 10)")
    parser.add_argument("--margin", type=number("--margin", 0.0, 1.0, high_open=True),
                        default=0.05, help="fraction of every limit kept free (default 0.05)")
    parser.add_argument("--candidates", type=whole_number("--candidates", 1, 10000),
                        default=20, help="random starts (default 20)")
    parser.add_argument("--iterations", type=whole_number("--iterations", 0, 10000),
                        default=20, help="L-BFGS-B iterations from the best start (default 20)")
    parser.add_argument("--seed", type=seed(), default=21, help="seed of the random starts "
                                                                "(default 21)")
    parser.add_argument("--quiet", action="store_true", help="print only where the files went")
    return parser


def limit_fractions(excitation, rate: float) -> dict:
    """The largest fraction of each limit reached per joint over one period at ``rate``."""
    t = np.arange(0.0, excitation.settings.period, 1.0 / rate)
    q, dq, ddq = excitation.trajectory(t)
    lower, upper, velocity, acceleration = excitation.limits
    mid, half = (lower + upper) / 2, (upper - lower) / 2
    return {"position": (np.abs(q - mid).max(axis=0) / half).tolist(),
            "velocity": (np.abs(dq).max(axis=0) / velocity).tolist(),
            "acceleration": (np.abs(ddq).max(axis=0) / acceleration).tolist()}


def _csv(path: Path, columns: dict) -> None:
    from sim.core.outputs import atomic_write

    data = np.column_stack(list(columns.values()))

    def write(handle):
        handle.write((",".join(columns) + "\n").encode())
        np.savetxt(handle, data, delimiter=",", fmt="%.10g")
    atomic_write(path, write)


def _scenario(joints: list, duration: float) -> str:
    lines = ["# armctl scenario, version 1 (written by armctl excite)",
             f"duration = {duration!r}            # s", "", "[[case]]",
             'name = "excitation"']
    for joint in joints:
        lines += ["", f'[case.joints."{joint}"]', 'kind = "recorded"',
                  'file = "excitation.csv"']
    return "\n".join(lines) + "\n"


def main(argv=None, prog: str = "armctl excite") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    from armctl.base.output_folder import OutputFolder
    from sim.identification.base import base_parameters
    from sim.identification.excitation import ExcitationSettings, design_excitation
    from sim.identification.regressor import RegressorError, regressor_of

    model = load_model_or_exit(parser, args.model)
    try:
        regressor = regressor_of(model)
    except RegressorError as err:
        parser.error(f"argument --model: {err}")
    settings = ExcitationSettings(harmonics=args.harmonics, frequency=args.frequency,
                                  margin=args.margin, acceleration=args.acceleration,
                                  candidates=args.candidates, iterations=args.iterations,
                                  check_rate=args.rate, seed=args.seed)
    with one_line_warnings(), OutputFolder(parser, "--out", args.out, "armctl excite") as out:
        from sim.core.outputs import atomic_write, write_json

        base = base_parameters(regressor)
        excitation = design_excitation(regressor, base, settings)
        duration = args.periods * settings.period
        t = np.arange(int(round(duration * args.rate)) + 1) / args.rate
        q, dq, ddq = excitation.trajectory(t)
        joints = model.joint_names
        _csv(out / "excitation.csv", {"t": t, **{f"q_{j}": q[:, i] for i, j in enumerate(joints)}})
        _csv(out / "controller.csv", {"t": t, **{f"{k}_{j}": a[:, i] for k, a in
                                                 (("q", q), ("dq", dq), ("ddq", ddq))
                                                 for i, j in enumerate(joints)}})
        atomic_write(out / "excitation.toml",
                     lambda handle: handle.write(_scenario(joints, duration).encode()))
        fractions = limit_fractions(excitation, args.rate)
        lower, upper, velocity, acceleration = excitation.limits
        write_json(out / "excitation.json", {
            "config": {"model": model.name, "joints": joints, "harmonics": args.harmonics,
                       "frequency_hz": args.frequency, "periods": args.periods,
                       "rate_hz": args.rate, "margin": args.margin,
                       "candidates": args.candidates, "iterations": args.iterations,
                       "seed": args.seed, "base_parameters": base.rank},
            "limits": {"lower": lower.tolist(), "upper": upper.tolist(),
                       "velocity": velocity.tolist(), "acceleration": acceleration.tolist()},
            "limit_fraction_reached": fractions,
            "condition_number": {"designed": excitation.condition,
                                 "random_fourier": excitation.random_condition},
            "trajectory": excitation.trajectory.record(),
        })
        if args.quiet:
            print(f"scenario: {args.out / 'excitation.toml'}")
            return 0
        print(f"exciting trajectory for {model.name}: {model.n} joints, {args.harmonics} "
              f"harmonics of {args.frequency:g} Hz, {duration:g} s")
        print(f"condition number of the stacked base regressor ({base.rank} base "
              f"parameters): designed {excitation.condition:.4g}, random Fourier trajectory "
              f"of the same limits {excitation.random_condition:.4g}")
        worst = max(max(v) for v in fractions.values())
        print(f"largest fraction of a limit reached (checked at {args.rate:g} Hz): {worst:.3f}")
        print(f"scenario: {args.out / 'excitation.toml'}; controller: "
              f"{args.out / 'controller.csv'}")
    return 0
