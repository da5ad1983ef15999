# SPDX-License-Identifier: MIT
"""csipos: CSI-based indoor positioning with probability fusion - the C++ kernels on NumPy arrays.

Datasets (Dataset, write_dataset), the simulator (simulate), the capture decoders (import_nexmon,
import_intel5300, import_esp32, import_feitcsi, import_picoscenes), the features (features), grids and targets (Grid, targets), the
fusion rules (fuse) and the metrics (errors, summary) come from csipos._core. Trained networks
(Model, Locator) come from csipos._model, which reads the checkpoints' Torch-free inference form:
it is loaded the first time either name is used, so the rest imports without it. Neither loads
LibTorch.
See docs/python.md.
"""
from ._core import *  # noqa: F401,F403
from ._core import __version__  # noqa: F401

_MODEL_NAMES = ("Model", "Locator")


def __getattr__(name):
    if name in _MODEL_NAMES:
        try:
            from . import _model
        except ImportError as e:
            raise ImportError(f"csipos.{name} needs csipos._model, the trained networks' part of the module, which this "
                              f"build does not have: {e}") from e
        return getattr(_model, name)
    raise AttributeError(f"module 'csipos' has no attribute '{name}'")


def __dir__():
    return sorted(set(globals()) | set(_MODEL_NAMES))
