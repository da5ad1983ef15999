# SPDX-License-Identifier: MIT
# The type stubs of the csipos Python package: editors, notebooks and type checkers read every
# function's arguments, array shapes and units from this file.
# The bindings are in python/src/*.cpp: csipos._core, and csipos._model for Model and Locator.
# docs/python.md describes them.
import os
from typing import Iterator, Sequence, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str

class APInfo(TypedDict, total=False):
    name: str
    num_rx: int
    num_tx: int
    position_m: list[float]  # [3] [m]

class Header(TypedDict, total=False):
    """A dataset's header: aps and bandwidth_hz are required by write_dataset; the rest defaults
    to the VHT numerology of the bandwidth."""
    aps: list[APInfo]
    bandwidth_hz: float
    carrier_hz: float
    num_subcarriers: int
    subcarrier_spacing_hz: float
    cp_length: int
    used: list[int]  # trained tones, array indices 0..W-1
    num_dims: int
    scenario: str
    created_by: str
    area_min_m: list[float]
    area_max_m: list[float]

class Rows(TypedDict, total=False):
    csi: list[npt.NDArray[np.complex64]]  # per AP [N, W, MR, MT]
    positions: npt.NDArray[np.float64]   # [N, D] [m]
    time_s: npt.NDArray[np.float64]      # [N] [s]
    valid: list[npt.NDArray[np.bool_]]   # per AP [N]

class Dataset:
    """A csipos dataset file (docs/dataset-format.md), opened and checked; a context manager."""
    def __init__(self, path: str) -> None: ...
    @property
    def path(self) -> str: ...
    @property
    def header(self) -> Header: ...
    def __len__(self) -> int: ...
    def read(self, first: int = 0, count: int | None = None) -> Rows:
        """Rows [first, first + count) (to the end by default); the arrays own HDF5's buffers, no copy."""
    def chunks(self, rows: int = 4096) -> Iterator[tuple[int, Rows]]:
        """(first row, rows) pairs over the whole file, `rows` at a time."""
    def positions(self) -> npt.NDArray[np.float64]:
        """All positions [N, D] [m]."""
    def close(self) -> None: ...
    def __enter__(self) -> "Dataset": ...
    def __exit__(self, *args: object) -> None: ...

def write_dataset(path: str, header: Header, rows: Rows, *, chunk_rows: int = 4096, created_by: str | None = None) -> int:
    """Writes a dataset file (atomically: <path>.partial, then renamed); returns the rows written.
    created_by: the file's writer (default "csipos (Python) write_dataset"; the header's is not
    copied). An existing file at path is replaced only if it is a csipos dataset."""
    ...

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
    subcarrier_spacing_hz: float = 312.5e3,
    threads: int = 1,
    out: npt.NDArray[np.float32] | None = None,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.bool_]]:
    """CSI features of one AP (Eq. CSIfeatures), as `csipos features` computes them.

    csi: complex64 [N, W, MR, MT], C-contiguous (read in place). type: "autocorr" | "autocorr-freq"
    | "beamspace"; delay: "ls" | "ifft"; taps: C (0: the cyclic prefix, W/4; HE W/16); first_tap [samples]; used: trained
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
    covariances: npt.ArrayLike | None = None,
    maps: npt.NDArray[np.float32] | None = None,
    grid: npt.ArrayLike | None = None,
    temperature: float = 1.0,
    variance_floor: float | None = None,
    weights: str | None = None,
) -> dict[str, np.ndarray | int]:
    """Fuses B' estimates per sample with one of the paper's rules (section IV), as `csipos fuse` does.

    method: "avg" | "gauss" | "prob" | "gauss-full" | "nn". means [N, B, D] [m]; variances [N, B, D]
    [m^2] (avg, gauss) or covariances [N, B, D, D] [m^2] (gauss-full; their diagonal serves avg and
    gauss); maps float32 [N, B, K] on grid [K, D] [m] (prob, nn; gauss-full computes the covariances
    from them when none are given); temperature: prob's T; weights: nn's trained layer (`csipos fuse
    --method nn --save-weights`; its grid is used). Returns {"positions": [N, D], "variance": [N, D],
    "covariance": [N, D, D]} and, for prob, "maps" [N, K] and "floored".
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
    @property
    def origin_m(self) -> list[float]:
        """The first point [m] (regular grids; [] otherwise)."""
    @property
    def spacing_m(self) -> list[float]:
        """The spacing per axis [m] (regular grids; [] otherwise)."""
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
    scenario: str | None = None,
    *,
    config: str | None = None,
    train: int = 1000,
    test: int = 200,
    seed: int = 1,
    threads: int = 2,
    out: str | None = None,
) -> dict:
    """A simulated campaign, as `csipos simulate` makes it: {"header": the room (a Header),
    "train" / "test": Rows} - the files' rows bit for bit; with out, train.h5 and test.h5 are
    written to that directory instead and "train" / "test" are their paths.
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
    "time_s": [N] [s], "used", "carrier_hz", "bandwidth_hz", "num_subcarriers", "report"}; a file of
    which no row is kept raises ValueError with the import's account (here and in every importer)."""
    ...

def import_intel5300(path: str, *, channel: int = 36, raw: bool = False) -> dict:
    """An Intel 5300 CSI Tool log decoded as `csipos import intel5300` does (same dict as import_nexmon)."""
    ...

def import_esp32(path: str, *, ltf: str = "lltf", source_mac: str = "") -> dict:
    """An ESP32-CSI-Tool CSV log decoded as `csipos import esp32` does (same dict as import_nexmon)."""
    ...

def import_feitcsi(path: str, *, carrier_hz: float | None = None, source_mac: str | None = None, num_rx: int | None = None,
                   num_tx: int | None = None, num_tones: int | None = None) -> dict:
    """A FeitCSI capture (AX200/AX210) decoded as `csipos import feitcsi` does (same dict as import_nexmon)."""
    ...

def import_picoscenes(path: str, *, source_mac: str | None = None, num_rx: int | None = None,
                      num_tx: int | None = None, num_tones: int | None = None) -> dict:
    """A PicoScenes capture (AX200/AX210, Intel 5300) decoded as `csipos import picoscenes` does (same dict as import_nexmon)."""
    ...

class Prediction(TypedDict, total=False):
    positions: npt.NDArray[np.float64]  # [N, D] [m]; NaN where not usable
    variance: npt.NDArray[np.float64]   # [N, D] per-axis [m^2]
    maps: npt.NDArray[np.float32]       # [N, K] (probmap models)
    usable: npt.NDArray[np.bool_]       # [N]

class Model:
    """A `csipos train` checkpoint (csipos._model: loads LibTorch on first use); predict runs the
    Torch-free inference form, as the deployed locator does."""
    @staticmethod
    def load(path: str | os.PathLike) -> "Model": ...
    @property
    def path(self) -> str: ...
    @property
    def spec(self) -> dict:
        """features, ap, tx, network, training, grid, targets, augmentation (the checkpoint's metadata)."""
    @property
    def output(self) -> str:
        """"probmap" or "coords"."""
    @property
    def grid(self) -> Grid | None: ...
    @property
    def num_features(self) -> int: ...
    @property
    def report(self) -> dict:
        """best_epoch, epochs, train_s, num_train, num_validation."""
    @property
    def calibration(self) -> dict:
        """variance_scale, level_scales, num_rows, rows, raw_covered, gaussian_covered, calibrated_covered."""
    def predict(
        self,
        rows: Rows | None = None,
        header: Header | None = None,
        *,
        features: npt.NDArray[np.float32] | None = None,
        precision: str = "f32",
        threads: int = 1,
        allow_mismatch: bool = False,
        covariance: str = "calibrated",
    ) -> Prediction:
        """Estimates from every AP's CSI rows with their header, or from features float32 [N, F]."""

class Locator:
    """Deployed positioning, end to end: every AP's CSI -> each network -> fusion -> position."""
    def __init__(
        self,
        models: Sequence[Model],
        header: Header,
        *,
        method: str = "gauss",
        temperature: float = 1.0,
        precision: str = "f32",
        threads: int = 2,
        nn_weights: str | os.PathLike | None = None,
        allow_mismatch: bool = False,
        covariance: str = "calibrated",
    ) -> None: ...
    @property
    def num_networks(self) -> int: ...
    def locate(self, rows: Rows) -> dict[str, npt.NDArray[np.float64]]:
        """{"positions": [N, D] [m], "variance": [N, D] [m^2]}; NaN where a network could not use a row."""
