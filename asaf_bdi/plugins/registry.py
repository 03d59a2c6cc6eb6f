"""The registry's name for robot plugins: what a plugin declares and binds its actions
with (``Registry``, ``ActionHandle``, ``ActionError``). It lives in
``asaf_bdi.core.registry``, beside the interpreter that calls the actions; this module
gives plugins the same objects under the name docs/plugins.md shows."""

from ..core.registry import (ARG_TYPES, ActionContext, ActionError, ActionHandle,  # noqa: F401
                             ActionSpec, PainSpec, PerceptSpec, Registry, SensorSpec)

__all__ = ["ARG_TYPES", "ActionContext", "ActionError", "ActionHandle", "ActionSpec",
           "PainSpec", "PerceptSpec", "Registry", "SensorSpec"]
