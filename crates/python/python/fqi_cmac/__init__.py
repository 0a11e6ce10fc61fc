"""fqi_cmac: fitted Q iteration with CMACs (Timmer & Riedmiller, ADPRL 2007) from Python.

- :mod:`fqi_cmac.envs`: the car on the hill and the acrobot as Gymnasium environments,
  registered as ``fqi_cmac/CarOnHill-v0`` and ``fqi_cmac/Acrobot-v0`` on import;
- :class:`CarOnHill`, :class:`Acrobot`: the plants as generative models on numpy batches;
- :class:`TileCoder`: tile coding (CMAC layouts);
- :class:`CMAC`, :class:`ACMAC`, :class:`AECMAC`, :class:`ExactMean`: the learners;
- :func:`fitted_q_iteration`: a run of the paper's algorithm from a preset, dict or TOML file;
  :func:`fitted_q_iteration_offline`: its inference loop on your transitions;
- :class:`TransitionSet`: transitions to and from numpy, ``.fqt`` files and CSV.

Every number is computed by the workspace's Rust crates (the native module
``fqi_cmac._core``), the same bits as from Rust.
"""

from . import envs
from ._core import __version__
from .learners import ACMAC, AECMAC, CMAC, ExactMean, FitReport, Learner, QFunction
from .plants import Acrobot, CarOnHill, Status
from .run import RunResult, fitted_q_iteration, fitted_q_iteration_offline, preset_names, preset_toml
from .tiles import TileCoder
from .transitions import TransitionSet

envs.register()

__all__ = [
    "ACMAC",
    "AECMAC",
    "CMAC",
    "Acrobot",
    "CarOnHill",
    "ExactMean",
    "FitReport",
    "Learner",
    "QFunction",
    "RunResult",
    "Status",
    "TileCoder",
    "TransitionSet",
    "__version__",
    "envs",
    "fitted_q_iteration",
    "fitted_q_iteration_offline",
    "preset_names",
    "preset_toml",
]
