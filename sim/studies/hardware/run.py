"""Does the paper's ranking survive hardware? Each effect alone, then whole profiles.

Every *law* (each controller as the paper reads it, and, where its settings have a
``boundary_layer``, the same law with ``sat(s / phi)`` instead of ``sign(s)``) runs the cases
under a list of hardware *conditions*, each a :class:`~sim.engine.hardware.HardwareProfile`
(:mod:`sim.engine.hardware` states what every effect does):

- ``ideal``: the paper's assumptions, no profile;
- each factor alone, everything else ideal (:func:`sweep_conditions`):

  ================  ================================================================
  factor            points
  ================  ================================================================
  ``torque_limit``  none, then ``f tau_G,i`` per joint for each factor ``f``, with the
                    gravity-holding torque ``tau_G,i = max |G_i(q_r(t_k))|`` over the
                    cases' references (:func:`holding_torque`); a joint that gravity
                    never loads stays unlimited
  ``period``        control periods ``P`` (exact measurements, no delay)
  ``delay``         0, 1, ... periods of the lab profile's period
  ``encoder``       exact angles, then ``2^b`` counts per revolution; rates from the
                    angles through the lab profile's filter, at its period
  ``friction``      ``f`` times the lab profile's viscous and Coulomb coefficients
  ================  ================================================================

  The *lab profile* is the first profile given; a factor defined relative to another (a
  delay counts periods, encoder rates are filtered differences) takes that companion from
  it, and the sweep's first point is the companion alone;
- each profile as a whole.

For every condition the study keeps each run's measures (MSE eq. 33, ECI eq. 34, step
characteristics, chattering of the applied torque) as ``results.json`` runs, sums them per
law (:func:`~sim.studies.common.boundary_layer.case_totals`), ranks the controllers and
re-evaluates the paper's claims (:func:`sim.studies.paper.claims.evaluate_claims`). The conditions of
one structure (continuous or sampled-data law) differ only in the runtime input ``hw``, so
each law compiles at most two loops, and its runs go through the SIMD lanes of
:func:`sim.engine.batch.run_batch`; identical conditions run once.
"""
from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

from sim.core.scenarios import cases_for
from sim.engine.batch import run_batch
from sim.engine.hardware import HardwareProfile
from sim.engine.layout import reference_input
from sim.engine.settings import SimulationSettings
from sim.engine.simulator import Simulator
from sim.studies.common.boundary_layer import case_totals, has_boundary_layer, phi_sweep
from sim.studies.common.cases import needs_stream, study_cases
from sim.studies.common.gravity_floor import gravity_holding_torque
from sim.studies.common.readings import READINGS, Reading
from sim.studies.common.runs import RunResult, design_controller, loop_timing
from sim.studies.hardware.result import HardwareResult
from sim.studies.hardware.spec import (
    BOUNDARY_LAYER,
    DEFAULT_PROFILES,
    FACTORS,
    Condition,
    HardwareStudySpec,
    Sweeps,
)
from sim.studies.paper.claims import evaluate_claims
from sim.studies.paper.result import run_record

__all__ = ["run", "Condition", "Sweeps", "HardwareStudySpec", "FACTORS", "DEFAULT_PROFILES",
           "BOUNDARY_LAYER", "profile_name", "holding_torque", "sweep_conditions", "law_readings",
           "run_hardware_study"]


def profile_name(profile: HardwareProfile) -> str:
    """``lab_2dof`` for ``profiles/lab_2dof.toml``; ``ideal`` for the ideal profile."""
    return Path(profile.source).stem if profile.source != "ideal" else "ideal"


# --- the conditions -------------------------------------------------------------------------

def holding_torque(model, cases, settings: SimulationSettings, scenarios=None) -> dict:
    """The gravity-holding torque: ``{"per_case": {case: [N m per joint]}, "max": [...]}``,
    the largest ``|G_i(q_r(t_k))|`` along each case's reference and over all of them
    (the cases from ``scenarios``, default the study's default ones)."""
    scenarios = cases_for(model) if scenarios is None else scenarios
    per_case = {c: gravity_holding_torque(model, scenarios[c], settings) for c in cases}
    return {"per_case": per_case,
            "max": [max(per_case[c][i] for c in cases) for i in range(model.n)]}


def _scaled(values, factor: float):
    """``factor`` times a per-joint profile value (a number or a tuple), or None."""
    if values is None:
        return None
    return tuple(factor * v for v in values) if isinstance(values, tuple) else factor * values


def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:.3g} ms"


def sweep_conditions(sweeps: Sweeps, tau_g, lab: HardwareProfile, dt: float) -> dict:
    """``{factor: [Condition, ...]}`` (see the module docstring); ``tau_g`` per joint (N m),
    ``lab`` the profile companions come from, ``dt`` the step (s)."""
    out = {}
    if sweeps.torque_factors:
        points = [Condition("torque_limit", "none", None, HardwareProfile())]
        for f in sweeps.torque_factors:
            limit = tuple(f * t if t > 0 else math.inf for t in tau_g)
            points.append(Condition("torque_limit", f"{f:g}x", f,
                                    HardwareProfile(torque_limit=limit, source=f"torque {f:g}x")))
        out["torque_limit"] = points
    if sweeps.periods:
        out["period"] = [Condition("period", _ms(p), 1e3 * p,
                                   HardwareProfile(period=p, source=f"period {_ms(p)}"))
                         for p in sweeps.periods]
    base_period = lab.period if lab.period is not None else dt
    if sweeps.delays:
        out["delay"] = [Condition("delay", f"{d}", d,
                                  HardwareProfile(period=base_period, delay=d,
                                                  source=f"delay {d} x {_ms(base_period)}"))
                        for d in sweeps.delays]
    if sweeps.encoder_bits:
        # every point sampled at the same period, "exact" too: the sweep isolates quantisation
        sensor = {"period": base_period, "rate_filter_hz": lab.rate_filter_hz}
        points = [Condition("encoder", "exact", None, HardwareProfile(**sensor, source="encoder exact"))]
        points += [Condition("encoder", f"{b} bit", b,
                             HardwareProfile(**sensor, encoder_counts=2 ** b, source=f"encoder {b} bit"))
                   for b in sweeps.encoder_bits]
        out["encoder"] = points
    if sweeps.friction_factors and (lab.viscous is not None or lab.coulomb is not None):
        out["friction"] = [Condition("friction", f"{f:g}x", f,
                                     HardwareProfile(viscous=_scaled(lab.viscous, f),
                                                     coulomb=_scaled(lab.coulomb, f),
                                                     source=f"friction {f:g}x"))
                           for f in sweeps.friction_factors]
    return out


def companions(lab: HardwareProfile, dt: float) -> dict:
    """What each sweep takes from the lab profile, in words."""
    name = profile_name(lab)
    period = _ms(lab.period) if lab.period is not None else f"{_ms(dt)} (the step)"
    rates = (f"filtered at {lab.rate_filter_hz:g} Hz" if lab.rate_filter_hz is not None
             else "exact")
    friction = (f"viscous {lab.viscous!r} N m s/rad, Coulomb {lab.coulomb!r} N m ({name})"
                if lab.viscous is not None or lab.coulomb is not None
                else f"{name} sets no friction: the sweep is skipped")
    return {"torque_limit": "tau_G = max over the cases of |G(q_r(t))| per joint",
            "period": "exact measurements, no delay",
            "delay": f"periods of {period} ({name})",
            "encoder": f"sampled at {period}, rates {rates} ({name})",
            "friction": friction}


#: The reading that gives OISMC the gravity and Coriolis terms it leaves out as written
COMPENSATED = "oismc-compensated"


def law_readings(controllers, boundary_layer: float, paper_arm: bool = True) -> list[Reading]:
    """The paper's reading, (for ``boundary_layer > 0``) the one where every law with a
    boundary layer uses ``sat(s / boundary_layer)``, and on the paper's arm (where OISMC
    runs as written, without gravity) :data:`COMPENSATED`, since several verdicts hinge on
    that missing term. Only the laws a reading changes run again under it."""
    out = [READINGS["paper"]]
    layered = [c for c in controllers if has_boundary_layer(c)]
    if boundary_layer > 0 and layered:
        out.append(Reading(BOUNDARY_LAYER, f"sat(s/{boundary_layer:g}) instead of sign(s) in "
                           + ", ".join(layered) + " (chattering mitigation, not the paper)",
                           settings={c: {"boundary_layer": boundary_layer} for c in layered}))
    if paper_arm and any(READINGS[COMPENSATED].settings_for(c) for c in controllers):
        out.append(READINGS[COMPENSATED])
    return out


# --- running ------------------------------------------------------------------------------

def _changes(reading: Reading, controller: str) -> bool:
    """Whether ``controller`` under ``reading`` is a law of its own (the paper's reading is
    every law; another reading only those whose settings it changes)."""
    return reading.name == "paper" or bool(reading.settings_for(controller))


def _backend(sim: Simulator, batch: dict) -> str:
    """What runs a batch: ``"lanes-exact"``, ``"lanes-fast"``, ``"compiled"`` or ``"vm"``."""
    if batch["lanes"] and sim.lanes(batch["math"]) is not None:
        return f"lanes-{batch['math']}"
    return sim.backend


def _run_law(controller, model, settings, conditions, scenarios, delay_slots: int,
             batch: dict) -> tuple[list[list], int, set]:
    """``([condition][case] -> RunMetrics, runs simulated, backends)`` of one designed law:
    one continuous and one sampled loop (each built only if a condition needs it), and
    identical hardware inputs run once."""
    n, dt = model.n, settings.dt
    unique, where = {}, []
    for cond in conditions:
        hw = cond.profile.inputs(n, dt, model.limits.effort, model.limits.units["position"])
        key = (cond.profile.sampled, hw.tobytes())
        unique.setdefault(key, hw)
        where.append(key)
    results, backends = {}, set()
    for sampled in (False, True):
        keys = [k for k in unique if k[0] == sampled]
        if not keys:
            continue
        # plant effects compiled in (an unlimited drive): every condition's hw is honoured
        armature = 0.0 if any(c.profile.armature is not None for c in conditions) else None
        structure = (HardwareProfile(period=dt, delay=delay_slots, torque_limit=math.inf,
                                     armature=armature)
                     if sampled else HardwareProfile(torque_limit=math.inf, armature=armature))
        stream = needs_stream(scenarios)
        sim = Simulator(model, controller, settings, hardware=structure, reference_stream=stream)
        runs = [sim.prepare(sc.x0, sc if stream else reference_input(sc), hw=unique[k])
                for k in keys for sc in scenarios]
        streams = [sim.stream(sc) for _ in keys for sc in scenarios] if stream else None
        metrics = run_batch(sim, runs, streams, **batch)
        backends.add(_backend(sim, batch))
        for j, k in enumerate(keys):
            results[k] = metrics[j * len(scenarios): (j + 1) * len(scenarios)]
    return [results[k] for k in where], len(unique) * len(scenarios), backends


def _ranking(summary: dict) -> dict:
    """Controllers from best to worst by each summed measure; diverged ones listed apart."""
    done = {c: s for c, s in summary.items() if not s["diverged"]}
    out = {key: sorted(done, key=lambda c: done[c][key])
           for key in ("mse_sum", "eci_sum", "tv_rate")}
    out["diverged"] = [c for c, s in summary.items() if s["diverged"]]
    return out


def _evaluate(cond: Condition, per_reading: dict, cases, readings, backend: str,
              settings: SimulationSettings) -> dict:
    """A condition's runs (``per_reading[reading][controller] = [RunMetrics per case]``) as
    records, sums, rankings, claims (judged at the runs' horizon and step) and divergence
    messages."""
    records, summary, errors = [], {}, []
    for v in readings:
        summary[v.name] = {}
        for ctl, metrics in per_reading[v.name].items():
            summary[v.name][ctl] = case_totals(metrics)
            own = _changes(v, ctl)  # else it is the paper's law, reported there
            for case, m in zip(cases, metrics):
                record = run_record(RunResult(case, ctl, v.name, backend, None, None, m), None)
                records.append(record)
                if record["error"] and own:
                    where = cond.label if v.name == "paper" else f"{cond.label}, {v.name}"
                    errors.append(f"{record['error']} [{cond.factor}: {where}]")
    return {"label": cond.label, "value": cond.value,
            "hardware": {"source": cond.profile.source, **cond.profile.as_dict()},
            "runs": records, "summary": summary,
            "ranking": {v.name: _ranking(summary[v.name]) for v in readings},
            "claims": {v.name: evaluate_claims(records, v.name, horizon=settings.duration,
                                               dt=settings.dt) for v in readings},
            "errors": errors}


def _profile_notes(profiles, tau_g, effort) -> list[str]:
    """A line for each profile whose torque limit cannot hold the arm on its references
    (``effort``: the model's own limits, per joint)."""
    notes = []
    for prof in profiles:
        for i, (limit, need) in enumerate(zip(prof.torque_limits(len(tau_g), effort), tau_g)):
            if limit < need:
                notes.append(f"{profile_name(prof)}: actuator.torque_limit {limit:g} N m on joint "
                             f"{i + 1} is below its gravity-holding torque {need:.4g} N m: the "
                             "drive cannot hold every point of the references")
    return notes


def _config(model, settings: SimulationSettings, spec: HardwareStudySpec, runs: int) -> dict:
    return {"model": model.name, "parameters": dict(zip(model.parameter_names, model.p.tolist())),
            "dt": settings.dt, "duration": settings.duration, "steps": settings.steps,
            "cases": list(spec.cases), "controllers": list(spec.controllers),
            "profiles": [{"name": profile_name(p), "source": p.source, **p.as_dict()}
                         for p in spec.profiles],
            "sweeps": {f.name: list(getattr(spec.sweeps, f.name)) for f in fields(spec.sweeps)},
            "boundary_layer": spec.boundary_layer, "phis": list(spec.phis), "lanes": spec.lanes,
            "runs": runs,
            "integrator": "RK4 at the step dt; the law continuous (every step) or sampled-data",
            "units": {"time": "s", "angle": "rad", "mse": "rad^2", "eci": "N^2 m^2 s",
                      "torque": "N m", "tv_rate": "N m/s", "reversal_rate": "1/s"}}


def run_hardware_study(model, settings: SimulationSettings, spec: HardwareStudySpec,
                       progress=None) -> dict:
    """The whole study as one JSON-ready dict (see the module docstring).

    ``progress(runs)``, if given, is called with the number of runs each batch held. Keys:
    ``holding_torque``, ``companions``, ``conditions`` (``ideal`` and each profile), ``sweeps``
    (``{factor: {"title", "unit", "companion", "points"}}``), ``phi_sweep``, ``notes`` and
    ``errors`` (one line per diverged run: controller, case, time and condition).
    """
    cases = list(spec.cases)
    every = study_cases(model, scenario_file=spec.scenario_file, duration=settings.duration)
    scenarios = [every[c] for c in cases]
    tau = holding_torque(model, cases, settings, every)
    for prof in spec.profiles:
        prof.check(model.n, settings.dt)
    conditions = [Condition("profile", "ideal", None, HardwareProfile())]
    conditions += [Condition("profile", profile_name(p), None, p) for p in spec.profiles]
    sweeps = sweep_conditions(spec.sweeps, tau["max"], spec.lab, settings.dt)
    everything = conditions + [c for points in sweeps.values() for c in points]
    delay_slots = max([c.profile.delay for c in everything] + [0])
    readings = law_readings(spec.controllers, spec.boundary_layer, model.is_paper_arm)
    batch = spec.batch()

    per_condition = [{v.name: {} for v in readings} for _ in everything]
    runs, backends = 0, set()
    for v in readings:
        for ctl in spec.controllers:
            if not _changes(v, ctl):
                for slot in per_condition:  # the reading does not touch this law
                    slot[v.name][ctl] = slot["paper"][ctl]
                continue
            metrics, simulated, used = _run_law(design_controller(ctl, model, v, loop_timing(settings)), model,
                                                settings, everything, scenarios, delay_slots,
                                                batch)
            backends |= used
            for slot, ms in zip(per_condition, metrics):
                slot[v.name][ctl] = ms
            runs += simulated
            if progress is not None:
                progress(simulated)

    backend, words = ", ".join(sorted(backends)), companions(spec.lab, settings.dt)
    evaluated = [_evaluate(c, slot, cases, readings, backend, settings)
                 for c, slot in zip(everything, per_condition)]
    by_condition = dict(zip(map(id, everything), evaluated))
    out = {"config": {**_config(model, settings, spec, runs), "backend": backend,
                      "readings": [v.name for v in readings], "factors": list(sweeps)},
           "holding_torque": tau,
           "companions": words,
           "readings": {v.name: {"description": v.description,
                                 "controllers": [c for c in spec.controllers if _changes(v, c)]}
                        for v in readings},
           "conditions": [by_condition[id(c)] for c in conditions],
           "sweeps": {factor: {"title": FACTORS[factor][0], "unit": FACTORS[factor][1],
                               "companion": words[factor],
                               "points": [by_condition[id(c)] for c in points]}
                      for factor, points in sweeps.items()},
           "notes": _profile_notes(spec.profiles, tau["max"], model.limits.effort)}
    layered = [c for c in spec.controllers if has_boundary_layer(c)]
    if spec.phis and layered:
        under = [HardwareProfile()] + list(spec.profiles[:1])
        out["phi_sweep"] = {profile_name(p): phi_sweep(model, READINGS["paper"], settings, cases,
                                                       layered, list(spec.phis), p,
                                                       scenarios=every, **batch)
                            for p in under}
    out["errors"] = [e for item in evaluated for e in item["errors"]]
    return out


def run(spec: HardwareStudySpec, *, model=None, progress=None) -> HardwareResult:
    """The hardware study of ``spec`` on ``model`` (``spec.model`` loaded if None): every law
    in the ideal loop, under each profile and along each one-factor sweep
    (:func:`run_hardware_study`); ``progress(runs)`` is told each batch's run count."""
    import time

    from sim.core.model import load_model

    start = time.perf_counter()
    model = load_model(spec.model) if model is None else model
    data = run_hardware_study(model, spec.settings, spec, progress=progress)
    return HardwareResult(spec=spec, data=data, seconds=time.perf_counter() - start)
