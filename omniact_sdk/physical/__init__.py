"""The physical skills, written against the HAL interfaces only:
``pick_and_place`` (Arm + Gripper, and a Camera for the calibrated strategy),
``navigate_to`` (MobileBase) and ``get_observation`` (Camera + a detector).

*How* each one runs is a strategy (:mod:`.strategies`) that plugins contribute
through the ``omniact_register_skill_strategies`` hook: the simulator's scripted
expert, a camera-and-calibration grasp on a real arm, a learned policy. The
core brings a generic strategy for each skill, used when no plugin's strategy
drives the deployment's devices. Registered by the core (plugin ``core.physical``).
"""

from .detection import ColorDetector, Detection, Detector
from .get_observation import DetectorObservation, GetObservation, GetObservationParams
from .navigate_to import DriveToPlace, NavigateTo, NavigateToParams
from .pick_and_place import PickAndPlace, PickAndPlaceParams
from .settings import PhysicalSettings, physical_settings, pick_device
from .strategies import GraspStrategy, NavigationStrategy, ObservationStrategy, SkillStrategy, StrategyBook

__all__ = [
    "ColorDetector", "Detection", "Detector", "DetectorObservation", "DriveToPlace",
    "GetObservation", "GetObservationParams", "GraspStrategy",
    "NavigateTo", "NavigateToParams", "NavigationStrategy", "ObservationStrategy",
    "PhysicalSettings", "PickAndPlace", "PickAndPlaceParams", "SkillStrategy", "StrategyBook",
    "physical_settings", "pick_device",
]
