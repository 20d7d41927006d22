"""The physical skills moved to the core (:mod:`omniact_sdk.physical`); the
simulator contributes strategies for them (:mod:`.strategies`). These names
stay importable from here for existing callers."""

from omniact_sdk.physical import (  # noqa: F401 - re-exported
    GetObservation, GetObservationParams, NavigateTo, NavigateToParams, PickAndPlace, PickAndPlaceParams,
)

from .strategies import SimSkillSettings  # noqa: F401 - re-exported

__all__ = ["GetObservation", "GetObservationParams", "NavigateTo", "NavigateToParams", "PickAndPlace",
           "PickAndPlaceParams", "SimSkillSettings"]
