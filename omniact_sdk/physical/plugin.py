"""Plugin ``core.physical``: the physical skills, the core's generic strategy
for each, and the colour detector."""

from __future__ import annotations

from typing import Any, Callable

from ..plugins import hookimpl


@hookimpl
def omniact_register_skills(register: Callable[[Any], None]) -> None:
    from .get_observation import GetObservation
    from .navigate_to import NavigateTo
    from .pick_and_place import PickAndPlace

    register(PickAndPlace())
    register(NavigateTo())
    register(GetObservation())


@hookimpl
def omniact_register_skill_strategies(register: Callable[[Any], None]) -> None:
    from .calibrated_grasp import CalibratedGrasp
    from .get_observation import DetectorObservation
    from .navigate_to import DriveToPlace

    register(CalibratedGrasp())
    register(DriveToPlace())
    register(DetectorObservation())


@hookimpl
def omniact_register_detectors(register: Callable[[str, Any], None]) -> None:
    register("color", "omniact_sdk.physical.detection:ColorDetector")


@hookimpl
def omniact_runtime_started(runtime: Any) -> None:
    """One strategy book per deployment, from the deployment's own plugin host
    (so its block list holds for strategies too)."""
    from .strategies import STRATEGY_BOOK, StrategyBook

    runtime.resources[STRATEGY_BOOK] = StrategyBook.from_host(runtime.host)
