# SPDX-License-Identifier: MIT
# These are the type stubs of the csipos Python module; the bindings are python/src/*.cpp and
# docs/python.md describes them.
from typing import Sequence

import numpy as np
import numpy.typing as npt

__version__: str

def features(
    csi: npt.NDArray[np.complex64],
    type: str = "autocorr",
    delay: str = "ls",
    *,
    taps: int = 0,
    first_tap: int = 0,
    per_tx: bool = False,
    compact: bool = False,
    used: Sequence[int] | None = None,
    carrier_hz: float = 5.21e9,
    threads: int = 1,
    out: npt.NDArray[np.float32] | None = None,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]]:
    """CSI features of one AP (Eq. CSIfeatures), as `csipos features` computes them.

    csi: complex64 [N, W, MR, MT], C-contiguous (read in place). type: "autocorr" | "autocorr-freq"
    | "beamspace"; delay: "ls" | "ifft"; taps: C (0: W/4); first_tap [samples]; used: trained
    tones as array indices 0..W-1 (default: the VHT numerology of W); carrier_hz [Hz]; out: a
    float32 array of the result's shape to write into (reused across a loop's calls).
    Returns (features float32 [N, F] or [N, MT, F/MT] with per_tx, usable bool [N]).
    """
    ...

def fuse(
    method: str,
    means: npt.ArrayLike,
    *,
    variances: npt.ArrayLike | None = None,
    maps: npt.NDArray[np.float32] | None = None,
    grid: npt.ArrayLike | None = None,
    temperature: float = 1.0,
    variance_floor: float = 1e-6,
) -> dict[str, np.ndarray | int]:
    """Fuses B' estimates per sample with one of the paper's rules (section IV), as `csipos fuse` does.

    method: "avg" | "gauss" | "prob" | "gauss-full". means [N, B, D] [m]; variances [N, B, D] [m^2]
    (avg, gauss); maps float32 [N, B, K] on grid [K, D] [m] (prob, gauss-full); temperature: prob's T.
    Returns {"positions": [N, D], "variance": [N, D]} and, for prob, "maps" [N, K] and "floored".
    """
    ...

class Grid:
    """The grid G [K, D] of a probability map [m]: Grid.regular, Grid.over, or Grid(points) irregular."""
    def __init__(self, points: npt.ArrayLike) -> None: ...
    @staticmethod
    def regular(min: Sequence[float], max: Sequence[float], counts: Sequence[int]) -> "Grid": ...
    @staticmethod
    def over(positions: npt.ArrayLike, counts: Sequence[int], margin: float = 0.0) -> "Grid": ...
    @property
    def points(self) -> npt.NDArray[np.float64]:
        """[K, D] [m], read-only, no copy."""
    @property
    def num_dims(self) -> int: ...
    @property
    def shape(self) -> list[int]:
        """Points per axis (regular grids; [] otherwise)."""
    def __len__(self) -> int: ...
    def moments(self, maps: npt.NDArray[np.float32]) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(mean [N, D] [m], covariance [N, D, D] [m^2]) of maps float32 [N, K]."""

def targets(
    positions: npt.ArrayLike, grid: Grid, *, epsilon: float = 0.0, outside: str = "project"
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_], dict[str, int]]:
    """Training targets (pmfs [N, K], kept [N], counts) for positions [N, D] [m], as csipos train makes them."""
    ...

def errors(estimates: npt.ArrayLike, truth: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Distance errors [N] [m] of positions [N, D]."""
    ...

def summary(estimates: npt.ArrayLike, truth: npt.ArrayLike) -> dict[str, float | int]:
    """{n, mean_m, median_m, p95_m}, as csipos evaluate reports them."""
    ...

def simulate(
    scenario: str = "lab-los",
    *,
    config: str | None = None,
    train: int = 1000,
    test: int = 200,
    seed: int = 1,
    threads: int = 2,
) -> dict:
    """A simulated campaign, as `csipos simulate` makes it: {"header": the room (aps, carrier_hz,
    num_subcarriers, used, area_min_m/area_max_m), "train" / "test": {"csi": [complex64 [N, W, MR, MT]
    per AP], "positions": [N, 2] [m], "time_s": [N] [s]}} - the files' rows bit for bit.
    config: a scenario as JSON text (`csipos simulate --dump-config`) instead of a preset."""
    ...

def import_nexmon(
    path: str,
    *,
    chip: str = "4366c0",
    q_before_i: bool = False,
    udp_port: int = 5500,
    source_mac: str | None = None,
    channel: int | None = None,
    bandwidth_hz: float | None = None,
    num_rx: int = 0,
    num_tx: int = 0,
    phy_status_words: bool = True,
) -> dict:
    """A Nexmon CSI pcap decoded as `csipos import nexmon` does: {"csi": complex64 [N, W, MR, MT],
    "time_s": [N] [s], "used", "carrier_hz", "bandwidth_hz", "num_subcarriers", "report"}."""
    ...

def import_intel5300(path: str, *, channel: int = 36, raw: bool = False) -> dict:
    """An Intel 5300 CSI Tool log decoded as `csipos import intel5300` does (same dict as import_nexmon)."""
    ...

def import_esp32(path: str, *, ltf: str = "lltf", source_mac: str = "") -> dict:
    """An ESP32-CSI-Tool CSV log decoded as `csipos import esp32` does (same dict as import_nexmon)."""
    ...
