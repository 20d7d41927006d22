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
"""

from __future__ import annotations

import sys

__all__ = ["define_torchvision_ops", "install"]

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


def install() -> None:
    if "torchvision" not in sys.modules and not any(isinstance(f, _BeforeTorchvision) for f in sys.meta_path):
        sys.meta_path.insert(0, _BeforeTorchvision())
