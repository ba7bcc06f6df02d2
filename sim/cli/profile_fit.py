"""A hardware profile must leave the run something to do: checked before any work."""
from __future__ import annotations

__all__ = ["refuse_idle_profile"]


def refuse_idle_profile(parser, flag: str, profile, settings) -> None:
    """``parser.error`` (one line naming ``flag``) unless ``profile``'s control period fits in
    the run of ``settings`` and its delay lets a torque arrive before the run ends
    (:meth:`sim.engine.hardware.HardwareProfile.check_run`)."""
    from sim.engine.hardware import HardwareProfileError

    try:
        profile.check_run(settings.duration, settings.dt)
    except HardwareProfileError as err:
        parser.error(f"argument {flag}: {err}")
