"""``armctl check``: the stability of every law's closed loop, predicted before any run.

For each law (designed as the studies design it) on the model: the continuous closed-loop
poles about the design pose, the largest ``|lambda| dt`` against RK4's limit, the spectral
radius of the engine's step (or of the sampled loop, with a hardware profile's period and
delay), and the largest stable step; see :mod:`sim.engine.stability` for what it does not
cover. Then each law's design: the settings that differ from its defaults (the per-arm
design for this loop's timing, or what the reading changes). Exits 0 when no law would blow up, 1 when one would (the studies then refuse it).
"""
from __future__ import annotations

from armctl.base.command import Parser, one_line_warnings
from sim.cli.options import (
    add_options,
    check_settings,
    controllers_of,
    hardware_profile,
    load_model_or_exit,
    readings_or_exit,
    typed_reading_flag,
)

__all__ = ["main"]


def main(argv=None, prog: str = "armctl check") -> int:
    parser = Parser(prog=prog, description="Predict, for every law on the model, whether its "
                                           "closed loop is stable at the step and sampling used.")
    add_options(parser, "model", "controller", "reading", "dt", "hardware", "quiet")
    args = parser.parse_args(argv)
    settings = check_settings(parser, args.dt, args.dt, "--dt")  # the check needs no horizon
    model = load_model_or_exit(parser, args.model)
    (reading,) = readings_or_exit(parser, [args.reading], model, typed_reading_flag(argv))
    profile = hardware_profile(parser, args.hardware, model.n, settings.dt)
    from sim.studies.common.preflight import (
        check_laws,
        format_checks,
        format_designs,
        law_designs,
    )

    laws = controllers_of(args, model)
    with one_line_warnings():
        reports = check_laws(model, laws, reading, settings, profile)
        designs = law_designs(model, laws, reading, settings, profile)
    print(format_checks(reports, model.name))
    print(format_designs(designs))
    return 1 if any(r.will_blow_up for r in reports) else 0
