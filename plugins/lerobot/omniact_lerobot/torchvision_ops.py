"""Make ``import torchvision`` work beside the CPU torch, in every process.

torchvision 0.28 from PyPI links CUDA libraries; next to the CPU build of torch
its C++ ops do not load, and its ``_meta_registrations`` then fails the import
with "operator torchvision::nms does not exist". That breaks lerobot, and also
anything that merely probes for torchvision: transformers 5 imports it when it
is installed, so ``from transformers import PreTrainedModel`` (and with it
sentence-transformers) fails. Defining the two op schemas first lets it import.

``scripts/setup.sh`` installs a ``.pth`` line that imports this module at
interpreter start, only where plain ``import torchvision`` fails that way: it
puts a finder first on ``sys.meta_path`` that, on the first import of
torchvision, defines the schemas and steps aside. Nothing is imported at
start-up but this file (torch is imported only when torchvision is).

The same hook keeps lerobot's own console scripts (``lerobot-record``,
``lerobot-eval``) importable beside transformers 5: they import
``lerobot.policies``, whose package ``__init__`` imports GR00T's model code,
written for transformers 4 (it fails with "non-default argument
'backbone_cfg' follows default argument"). A second finder gives
``lerobot.policies.groot`` a package without running its ``__init__``, only
where transformers' major version is 5 or more: GR00T's config imports, its
model is unusable, every other policy is untouched.
"""

from __future__ import annotations

import sys

__all__ = ["GROOT", "define_torchvision_ops", "groot_spec", "install"]

GROOT = "lerobot.policies.groot"

_keep: list[object] = []  # the Library must outlive the call or its definitions go away


def define_torchvision_ops() -> None:
    import torch

    try:
        torch.ops.torchvision.nms  # noqa: B018 - the real ops are loaded: nothing to do
        return
    except (AttributeError, RuntimeError):
        pass
    lib = torch.library.Library("torchvision", "DEF")
    lib.define("nms(Tensor dets, Tensor scores, float iou_threshold) -> Tensor")
    lib.define("qnms(Tensor qdets, Tensor scores, float iou_threshold, Tensor scale, Tensor zero_point) -> Tensor")
    _keep.append(lib)


class _BeforeTorchvision:  # a meta path finder (no importlib.abc: this runs at every start-up)
    def find_spec(self, name: str, path: object = None, target: object = None) -> None:
        if name == "torchvision":
            try:
                sys.meta_path.remove(self)
            except ValueError:
                pass
            try:
                define_torchvision_ops()
            except Exception:  # no torch: torchvision's own import error is the one to see
                pass
        return None  # the normal finders import it


def _transformers_major() -> int:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return int(version("transformers").split(".")[0])
    except (PackageNotFoundError, ValueError):
        return 0


def groot_spec(policies_path: list[str]) -> object:
    """A spec for ``lerobot.policies.groot`` as a bare package (no ``__init__`` runs)
    under ``lerobot.policies``' ``__path__``; None where its ``__init__`` imports fine."""
    import os
    from importlib.machinery import ModuleSpec

    if _transformers_major() < 5:
        return None
    dirs = [os.path.join(p, "groot") for p in policies_path if os.path.isdir(os.path.join(p, "groot"))]
    if not dirs:
        return None
    spec = ModuleSpec(GROOT, None, is_package=True)  # no loader: imported like a namespace package
    spec.submodule_search_locations = dirs
    return spec


class _BareGroot:  # a meta path finder, as above
    def find_spec(self, name: str, path: object = None, target: object = None) -> object:
        if name != GROOT or not path:
            return None
        try:
            sys.meta_path.remove(self)
        except ValueError:
            pass
        return groot_spec(list(path))  # type: ignore[call-overload]


def install() -> None:
    if "torchvision" not in sys.modules and not any(isinstance(f, _BeforeTorchvision) for f in sys.meta_path):
        sys.meta_path.insert(0, _BeforeTorchvision())
    if GROOT not in sys.modules and not any(isinstance(f, _BareGroot) for f in sys.meta_path):
        sys.meta_path.insert(0, _BareGroot())
