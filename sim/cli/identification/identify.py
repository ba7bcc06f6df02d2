"""``armctl identify``: fit a model's inertial and friction parameters to recorded joint data.

``armctl identify DATA... --model M --out DIR`` reads the experiments (CSV, NPZ or armctl
trajectory files: :mod:`sim.identification.data`), fits the base parameters by OLS and WLS
and the physically consistent standard parameters by an SDP, and writes DIR as a model
folder of the identified arm (``load_model(DIR)`` and every study run on it) with
``identification.json``, ``identification.txt`` and the figures. ``--validate HELD...``
holds experiments out of the fit and reports the errors on them (else on the fitted data).
``armctl identify --validate DATA... --model DIR`` predicts held-out experiments with an
identified model and with its URDF's values, side by side. Bad data exit 2 with one line
naming the file and the reason.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from armctl.base.argtypes import number
from armctl.base.command import Parser, one_line_warnings
from sim.cli.options import load_model_or_exit

__all__ = ["main"]


def _parser(prog: str) -> Parser:
    parser = Parser(prog=prog, description="Identify a model's inertial and friction "
                                           "parameters from recorded joint data (and validate "
                                           "a model on held-out data).")
    parser.add_argument("data", nargs="*", metavar="DATA",
                        help="experiments to fit: .csv (t, q_<joint>, tau_<joint>, optional "
                             "dq_, ddq_), .npz (t, q, tau, optional dq, ddq) or armctl "
                             "trajectory .npz files")
    parser.add_argument("--model", required=True,
                        help="the model to identify (a model folder or name), or with "
                             "--validate alone an identified model folder")
    parser.add_argument("--out", type=Path, default=None, metavar="DIR",
                        help="folder of the identified model (required with DATA)")
    parser.add_argument("--validate", nargs="+", default=[], metavar="DATA",
                        help="held-out experiments: errors per joint of the URDF's and the "
                             "identified parameters")
    parser.add_argument("--cutoff", type=number("--cutoff", 0.0, low_open=True), default=10.0,
                        metavar="HZ", help="cut-off of the zero-phase Butterworth filter "
                                           "(default 10 Hz)")
    parser.add_argument("--no-decimate", action="store_true",
                        help="fit every filtered sample (default: decimated to twice the "
                             "cut-off)")
    parser.add_argument("--regularisation", type=number("--regularisation", 0.0),
                        default=1e-4, metavar="LAMBDA",
                        help="weight of the pull towards the URDF's values in the consistent "
                             "fit, relative (default 1e-4)")
    parser.add_argument("--margin", type=number("--margin", 0.0), default=1e-6,
                        metavar="KG_M2", help="smallest eigenvalue asked of every body's "
                                              "pseudo-inertia (default 1e-6 kg m^2)")
    parser.add_argument("--name", default=None,
                        help="name of the identified model (default the --out folder's name)")
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    parser.add_argument("--quiet", action="store_true",
                        help="print only where the model went (the tables are in its folder)")
    return parser


def _fail(parser: Parser, err: Exception) -> int:
    print(f"{parser.prog}: error: {err}", file=sys.stderr)
    return 2


def main(argv=None, prog: str = "armctl identify") -> int:
    parser = _parser(prog)
    args = parser.parse_args(argv)
    if not args.data and not args.validate:
        parser.error("the following arguments are required: DATA (or --validate DATA)")
    if args.data and args.out is None:
        parser.error("argument --out: required to identify from DATA (the identified model's "
                     "folder)")
    if not args.data and args.out is not None:
        parser.error("argument --out: only with DATA (--validate alone writes nothing)")
    from sim.core.model import model_folder
    from sim.identification.data import DataError, read_experiment
    from sim.identification.filtering import FilterSettings
    from sim.identification.model_folder import ModelFolderError, check_out_folder
    from sim.identification.regressor import RegressorError, regressor_of
    from sim.identification.run import check_experiment

    model = load_model_or_exit(parser, args.model)
    try:
        regressor = regressor_of(model)
    except RegressorError as err:
        parser.error(f"argument --model: {err}")
    if args.out is not None:
        try:
            check_out_folder(args.out)
        except ModelFolderError as err:
            parser.error(str(err))
    filters = FilterSettings(cutoff=args.cutoff, decimate=not args.no_decimate)
    try:
        fit = [read_experiment(path, model.joint_names) for path in args.data]
        held = [read_experiment(path, model.joint_names) for path in args.validate]
        for experiment in fit + held:
            check_experiment(experiment, filters)
    except DataError as err:
        return _fail(parser, err)
    with one_line_warnings():
        if not fit:
            return _validate_only(model, model_folder(args.model), regressor, held, filters)
        return _identify(parser, args, model, model_folder(args.model), regressor, fit, held,
                         filters)


def _validate_only(model, folder: Path, regressor, held, filters) -> int:
    from sim.identification.report import format_validation
    from sim.identification.run import predict

    pis = {}
    record = folder / "identification.json"
    if "identification" in model.manifest and record.is_file():
        table = json.loads(record.read_text())["standard_parameters"]
        pis["URDF"] = [entry["urdf"] for entry in table]
        pis["identified"] = regressor.nominal
    else:
        pis[model.name] = regressor.nominal
    validation = [{"file": e.source, "models": list(pis),
                   **predict(regressor, e, pis, filters)} for e in held]
    print(format_validation(validation, model.joint_names))
    return 0


def _identify(parser, args, model, folder, regressor, fit, held, filters) -> int:
    from sim.identification.consistent import ConsistencySettings
    from sim.identification.data import DataError
    from sim.identification.model_folder import ModelFolderError, write_model_folder
    from sim.identification.report import (
        REPORT_NAME,
        RESULT_NAME,
        format_identification,
        format_validation,
        identification_record,
        write_figures,
    )
    from sim.identification.run import IdentifySettings, identify, predict

    settings = IdentifySettings(filter=filters, consistency=ConsistencySettings(
        regularisation=args.regularisation, margin=args.margin))
    try:
        result = identify(model, regressor, fit, settings)
    except DataError as err:
        return _fail(parser, err)
    except RuntimeError as err:  # the SDP solver gave up
        print(f"{parser.prog}: {err}", file=sys.stderr)
        return 1
    pis = {"URDF": regressor.nominal, "WLS": result.ls_standard,
           "consistent": result.consistent.pi}
    checked = held or fit
    validation = [{"file": e.source, "models": list(pis), "held_out": bool(held),
                   **predict(regressor, e, pis, filters)} for e in checked]
    record = identification_record(result, validation)
    text = format_identification(record)
    errors = ("held-out" if held else "fitted (no --validate: in-sample)") + " data:\n" + \
        format_validation(validation, model.joint_names)
    def extra(target: Path) -> list:
        from sim.core.outputs import write_json

        write_json(target / RESULT_NAME, record)
        (target / REPORT_NAME).write_text(text + "\n\n" + errors + "\n")
        figures = [] if args.no_plots else write_figures(target, validation, model.joint_names)
        return [RESULT_NAME, REPORT_NAME, *figures]

    try:
        write_model_folder(args.out, model, folder, result.consistent.pi,
                           args.name or args.out.absolute().name, extra)
    except ModelFolderError as err:
        return _fail(parser, err)
    if not args.quiet:
        print(text)
        print()
        print(errors)
    print(f"identified model: {args.out} (armctl compare --model {args.out})")
    return 0
