"""The options the :mod:`sim` commands share, and their checks before any work starts."""
from __future__ import annotations

import argparse
from pathlib import Path

from armctl.base.words import listing

__all__ = ["add_options", "cases_or_exit", "add_force", "refuse_unstable", "controllers_of", "typed_reading_flag", "scheduler_address",
           "add_hardware", "hardware_profile", "load_model_or_exit", "add_output_arguments",
           "settings_and_model", "check_settings", "readings_or_exit"]


def add_options(parser: argparse.ArgumentParser, *names: str, out: Path | None = None,
                model_help: str | None = None) -> None:
    """Add the options every study shares, each with one help text and one default:

    ``model`` (--model, default arm2), ``case`` (--case, all; resolve it with
    :func:`cases_or_exit`), ``scenario`` (--scenario FILE), ``controller`` (--controller,
    every registered law), ``reading`` (--reading, one reading of the paper, default paper)
    or ``readings`` (--reading, several; '+' combines, 'all' takes every one), ``duration``
    (--duration, 10 s), ``dt`` (--dt, 1e-4 s), ``out`` (--out, default ``out``), ``hardware``
    (--hardware, the ideal loop), ``feedforward`` (--feedforward, as designed) and ``quiet``
    (--quiet). ``--variant`` is the older name
    of ``--reading`` and still accepted. ``model_help`` replaces the model's help text.
    """
    from armctl.base.argtypes import positive_float
    from sim.controllers import names as controller_names
    from sim.core.scenarios import CASE_NAMES
    from sim.studies.common.readings import READINGS

    unknown = set(names) - set(_OPTIONS)
    if unknown:
        raise ValueError(f"add_options: unknown options {sorted(unknown)}")
    for name in names:
        if name == "model":
            parser.add_argument("--model", default="arm2", help=model_help or (
                "generated model: a committed name (arm2, arm3, ...), a model folder in the current "
                "folder, or a folder path (default arm2)"))
        elif name == "case":
            parser.add_argument("--case", nargs="+", default=None, metavar="CASE",
                                help=f"cases to run, from {listing(CASE_NAMES, 'and')} or a "
                                     "--scenario file's (default all)")
        elif name == "scenario":
            parser.add_argument("--scenario", type=Path, default=None, metavar="FILE",
                                help="a scenario file (TOML: a start and a reference per joint "
                                     "for each [[case]]: step, sine, hold, via points or a "
                                     "recording) whose cases replace the default ones; its "
                                     "duration and dt apply unless --duration or --dt is "
                                     "given")
        elif name == "controller":
            laws = controller_names()
            parser.add_argument("--controller", nargs="+", default=None, choices=laws,
                                metavar="NAME", help=f"controllers to run, from {listing(laws, 'and')} (default: the "
                                                     "paper's on its arm, all on any other)")
        elif name == "reading":
            parser.add_argument("--reading", "--variant", dest="reading", default="paper",
                                metavar="NAME", help=f"reading of the paper, from "
                                                     f"{listing(sorted(READINGS))} (default paper)")
        elif name == "readings":
            parser.add_argument("--reading", "--variant", dest="reading", nargs="+",
                                default=["paper"], metavar="NAME",
                                help=f"readings of the paper, from {listing(sorted(READINGS), 'and')}, joined "
                                     "with '+' to combine, or 'all' (default: paper)")
        elif name == "duration":
            parser.add_argument("--duration", type=positive_float("--duration"), default=10.0,
                                help="simulated time in s (default 10)")
        elif name == "dt":
            parser.add_argument("--dt", type=positive_float("--dt"), default=1e-4,
                                help="control step and RK4 step in s (default 1e-4)")
        elif name == "out":
            parser.add_argument("--out", type=Path, default=out,
                                help=f"output directory (default {out}/)")
        elif name == "hardware":
            add_hardware(parser)
        elif name == "quiet":
            parser.add_argument("--quiet", action="store_true", help="no progress bar")
        elif name == "feedforward":
            from sim.controllers.spec import FEEDFORWARDS

            parser.add_argument("--feedforward", choices=FEEDFORWARDS, default="as-designed",
                                help="give every law the same nominal-model feedforward, for a "
                                     "comparison of the feedback laws alone: 'gravity' adds "
                                     "G(q) + F(dq) to the laws without them, "
                                     "'inverse-dynamics' the reference's M ddq_r + V + G + F "
                                     "terms each law lacks (default: as-designed)")


_OPTIONS = ("model", "case", "controller", "reading", "readings", "duration", "dt", "out",
            "hardware", "quiet", "feedforward", "scenario")


def _typed(argv, flag: str) -> bool:
    """Whether ``flag`` was typed in ``argv`` (None: the process's arguments): as ``--flag V``,
    ``--flag=V`` or an abbreviation argparse accepts (``--dur`` for ``--duration``)."""
    import sys

    args = sys.argv[1:] if argv is None else list(argv)
    keys = [a.split("=", 1)[0] for a in args if a.startswith("--")]
    return any(k == flag or (len(k) >= 4 and flag.startswith(k)) for k in keys)


def cases_or_exit(parser: argparse.ArgumentParser, args, argv, model):
    """``(settings, scenarios, cases)`` of a study: the settings from ``--dt`` and
    ``--duration`` (a ``--scenario`` file's own where those flags were not typed), the cases
    ``{name: Scenario}`` (the file's, or None for the default ones) and the chosen case names
    (``--case``, default all); a bad file or an unknown case exits 2 with one line."""
    from sim.core.scenarios import CASE_NAMES

    scenario = getattr(args, "scenario", None)
    dt, duration = args.dt, args.duration
    scenarios = None
    if scenario is not None:
        from sim.core.scenario_file import ScenarioFileError, load_scenarios

        typed_duration = _typed(argv, "--duration")
        try:
            read = load_scenarios(scenario, model, duration=duration if typed_duration else None)
            if read.duration is None and not typed_duration:  # checked over the run's horizon
                read = load_scenarios(scenario, model, duration=duration)
        except ScenarioFileError as err:
            parser.error(f"argument --scenario: {err}")
        except OSError as err:
            parser.error(f"argument --scenario: {scenario}: {err.strerror or err}")
        if read.duration is not None and not typed_duration:
            duration = read.duration
        if read.dt is not None and not _typed(argv, "--dt"):
            dt = read.dt
        scenarios = read.cases
    names = list(scenarios) if scenarios is not None else list(CASE_NAMES)
    typed = getattr(args, "case", None)  # a command without --case runs every case
    chosen = names if typed is None else list(dict.fromkeys(typed))
    bad = [c for c in chosen if c not in names]
    if bad:
        allowed = ", ".join(repr(c) for c in names)
        parser.error(f"argument --case: invalid choice: {bad[0]!r} (choose from {allowed})")
    return check_settings(parser, dt, duration), scenarios, chosen


def scheduler_address(flag: str = "--scheduler"):
    """An argparse type: a Dask scheduler address as ``distributed`` parses it
    (``tcp://HOST:PORT``, ``HOST:PORT``, ``tls://``, ``ws://`` ...; port 1..65535), checked
    without connecting."""
    def parse(text: str) -> str:
        try:
            from distributed.comm.addressing import get_address_host_port, parse_address
            from distributed.comm.registry import get_backend
        except ImportError:
            raise argparse.ArgumentTypeError(f"{flag} needs Dask: pip install "
                                             "'armctl[dask]'") from None
        example = "give tcp://HOST:PORT with a port from 1 to 65535"
        try:
            scheme, _ = parse_address(text)
            get_backend(scheme)
            host, port = get_address_host_port(text)
        except (ValueError, TypeError) as err:
            raise argparse.ArgumentTypeError(f"{text!r}: {err}; {example}") from None
        if not host or not 1 <= port <= 65535:
            raise argparse.ArgumentTypeError(f"{text!r}: {example}")
        return text
    return parse


def add_hardware(parser: argparse.ArgumentParser) -> None:
    """``--hardware FILE``: a TOML hardware profile (:mod:`sim.engine.hardware`)."""
    parser.add_argument("--hardware", type=Path, default=None, metavar="FILE",
                        help="hardware profile (TOML: [actuator] torque_limit, [plant] viscous, "
                             "coulomb, [controller] period, delay, [sensor] encoder_counts, "
                             "rate_filter_hz; default: the ideal loop)")


def hardware_profile(parser: argparse.ArgumentParser, path, n: int, dt: float,
                     flag: str = "--hardware"):
    """The validated profile at ``path`` for ``n`` joints and step ``dt`` (the ideal profile
    for None); a bad profile exits 2 with one line naming ``flag``, the file and the key."""
    from sim.engine.hardware import HardwareProfile, HardwareProfileError, load_profile

    if path is None:
        return HardwareProfile()
    try:
        profile = load_profile(path)
        profile.check(n, dt)
    except HardwareProfileError as err:
        parser.error(f"argument {flag}: {err}")
    return profile


def settings_and_model(parser: argparse.ArgumentParser, args):
    """``(SimulationSettings, Model)`` from ``--dt``, ``--duration`` and ``--model``; a bad value
    or a missing or stale model exits 2 with one line naming the flag."""
    return check_settings(parser, args.dt, args.duration), load_model_or_exit(parser, args.model)


def check_settings(parser: argparse.ArgumentParser, dt: float, duration: float,
                   duration_flag: str = "--duration"):
    """``SimulationSettings(dt, duration)``; a bad pair exits 2 naming ``--dt`` and
    ``duration_flag`` (the engine's limits: a whole number of steps, at most 2**53)."""
    from sim.engine.settings import SimulationSettings

    if dt > duration:
        parser.error(f"argument --dt: {dt!r} s must not exceed {duration_flag} {duration!r} s")
    try:
        return SimulationSettings(dt=dt, duration=duration)
    except ValueError as err:
        parser.error(f"argument {duration_flag}/--dt: {err}")


def load_model_or_exit(parser: argparse.ArgumentParser, name: str):
    """The generated model ``name`` (a name or a folder path); a model that cannot be loaded
    exits 2 with one line naming ``--model`` (checked before any long work starts)."""
    from sim.core.model import ModelNotGeneratedError, StaleModelError, load_model

    try:
        return load_model(name)
    except (ModelNotGeneratedError, StaleModelError, ValueError) as err:
        parser.error(f"argument --model: {err}")


def add_output_arguments(parser: argparse.ArgumentParser, out: Path, figures: str) -> None:
    """``--out DIR`` (default ``out``), ``--no-plots`` (skips ``figures``) and ``--vm``."""
    add_options(parser, "out", out=out)
    parser.add_argument("--no-plots", action="store_true", help=f"skip the {figures}")
    parser.add_argument("--vm", action="store_true",
                        help="use the CasADi virtual machine instead of compiled C")


def add_force(parser: argparse.ArgumentParser) -> None:
    """``--force``: run laws the stability check says the step will make unstable."""
    parser.add_argument("--force", action="store_true",
                        help="run a law even if the stability check predicts that the step (or "
                             "the sampled loop) makes it blow up")


def refuse_unstable(parser, model, controllers, reading, settings, hardware, force: bool,
                    feedforward: str = "as-designed") -> None:
    """Exit 2 with one line for the first law that the stability check
    (:mod:`sim.engine.stability`) says will blow up numerically, unless ``force``."""
    if force:
        return
    import warnings

    from armctl.base.command import one_line_warnings
    from sim.studies.common.preflight import check_laws

    with one_line_warnings():
        for report in check_laws(model, controllers, reading, settings, hardware, feedforward):
            if report.will_blow_up:
                parser.error(f"argument --dt: {report.refusal(model.name)}")
            if report.sampling_unstable:
                warnings.warn(f"{report.controller} on {model.name}: the stability check "
                              f"predicts the loop sampled at {report.period:g} s (delay "
                              f"{report.delay}) is unstable (radius {report.step_radius:.4g}); "
                              "running it anyway")


def controllers_of(args, model) -> tuple:
    """``--controller`` as given, or the default laws of ``model``
    (:func:`sim.controllers.default_names`), each once."""
    from sim.controllers import default_names

    return tuple(dict.fromkeys(args.controller or default_names(model)))


def typed_reading_flag(argv) -> str:
    """``--variant`` if the user typed that older name of ``--reading`` in ``argv`` (None:
    the process's arguments), else ``--reading``: messages name the flag as it was typed."""
    import sys

    argv = sys.argv[1:] if argv is None else argv
    return "--variant" if any(a == "--variant" or a.startswith("--variant=") for a in argv) \
        else "--reading"


def readings_or_exit(parser: argparse.ArgumentParser, names: list[str], model,
                     flag: str = "--reading") -> list:
    """The readings ``names`` (each a name or names joined by '+'; ``["all"]`` for every
    one, less ``paper-gains`` where it is the paper's own) resolved for ``model``; an unknown one, or Appendix II's linearisation on a model
    other than the paper's arm, exits 2 naming ``flag``."""
    from sim.studies.common.readings import READINGS, resolve_reading

    if names == ["all"]:  # paper-gains is the paper's reading itself on the paper's arms
        names = [r for r, v in READINGS.items() if not (v.design == "paper" and model.is_paper_arm)]
    try:
        readings = [resolve_reading(n) for n in dict.fromkeys(names)]
    except ValueError as err:
        parser.error(f"argument {flag}: {err}")
    for v in readings:
        if v.linearisation == "appendix-ii" and "hand_AB" not in model.functions:
            parser.error(f"argument {flag}: {v.name} uses Appendix II, which exists only for "
                         f"the 2-link arm of the paper (arm2), not {model.name}")
    return readings
