"""CRAFT from Python: the tactile signal transforms, the episode files and the robot runtime."""
import os
from dataclasses import dataclass
from typing import Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import signals as signals

__version__: str
FORMAT_VERSION: int
AFFORDANCES: Tuple[str, str, str]

class Error(Exception):
    """A CRAFT operation failed; the message names the file, the field, expected and found."""

class EpisodeProblem:
    """One thing wrong with an episode file."""
    file: str
    object: str  # the dataset or attribute: "/action", "attribute tactile_rate_hz"
    expected: str
    found: str

class EpisodeError(Error, ValueError):
    """An invalid episode file."""
    file: str
    problems: List[EpisodeProblem]

class BundleError(Error):
    """A bundle the runtime refuses (missing, tampered with, or incompatible)."""
    code: str  # "not_found", "corrupt" or "not_implemented"

@dataclass
class Episode:
    """One demonstration or rollout; T control steps, N tactile samples."""
    qpos: Optional[npt.NDArray[np.float32]] = ...  # [T, D] rad
    qvel: Optional[npt.NDArray[np.float32]] = ...  # [T, D] rad/s
    action: Optional[npt.NDArray[np.float32]] = ...  # [T, A] joint targets
    tactile: Optional[npt.NDArray[np.float32]] = ...  # [N, 2, 5] field magnitude, uT
    tactile_t: Optional[npt.NDArray[np.float64]] = ...  # [N] s
    t: Optional[npt.NDArray[np.float64]] = ...  # [T] s
    labels: Optional[npt.NDArray[np.uint8]] = ...  # [T] 0 no-contact, 1 success, 2 failure
    images: Dict[str, npt.NDArray[np.uint8]] = ...  # camera -> [T, H, W, 3] RGB
    tactile_layout_mm: Optional[npt.NDArray[np.float32]] = ...  # [5, 2] (x, y) mm
    attrs: dict = ...  # sim, craft_format, control_rate_hz, tactile_rate_hz, torque_condition, task
    @property
    def num_steps(self) -> int: ...
    def tactile_step_ends(self) -> npt.NDArray[np.int64]:
        """[T]: step t owns the tactile samples [ends[t-1], ends[t])."""

def read_episode(path: Union[str, os.PathLike], images: bool = True,
                 cameras: Optional[List[str]] = None) -> Episode:
    """Reads and validates an episode file; craft.EpisodeError lists every problem."""

def write_episode(path: Union[str, os.PathLike], episode: Optional[Episode] = None,
                  image_gzip_level: int = 1, **fields: object) -> None:
    """Validates and writes atomically; craft.EpisodeError (nothing written) when invalid."""

def validate_episode(episode: Union[str, os.PathLike, Episode]) -> List[EpisodeProblem]:
    """The problems of a file or an in-memory Episode; empty when valid."""

class TactileOutputs:
    """One control step of the mechanoreceptor transform."""
    scalograms: npt.NDArray[np.float32]  # [2 * 2 * k, F, W]: channel (sensor * 2 + band) * k + frame
    bandpassed: npt.NDArray[np.float32]  # [2, 2, L]: sensor, band, the last L samples
    sa_images: npt.NDArray[np.float32]  # [2, H, W]: per sensor, row 0 = ymin

class TactileStream:
    """The streaming transform (the runtime's): push samples, read RA stacks and SA images.

    config: the "tactile" settings of a config file (docs/signals.md), None for defaults.
    Raises ValueError for an unknown key or bad value.
    """
    def __init__(self, config: Optional[Mapping[str, object]] = None,
                 tactile_rate_hz: float = 0.0,
                 layout_mm: Optional[npt.ArrayLike] = None) -> None: ...
    def push(self, samples: npt.ArrayLike) -> None:
        """samples: [n, 2, 5] field magnitude (uT), oldest first."""
    def outputs(self) -> TactileOutputs: ...
    def step(self, samples: npt.ArrayLike) -> TactileOutputs: ...
    def reset(self) -> None: ...
    @property
    def samples_seen(self) -> int: ...
    @property
    def frames_completed(self) -> int: ...
    @property
    def config(self) -> dict: ...

class CameraSpec:
    name: str
    height: int  # px, as recorded
    width: int

class RuntimeInfo:
    bundle_dir: str
    action_dim: int
    control_rate_hz: float
    tactile_rate_hz: float
    estimator: str  # "cwt_cnn" or "seq_mlp"
    policy: str  # "external" or "act"
    recovery: str  # "trajectory" or "external"
    safety: str  # "clamp", "hold" or "off"
    cameras: List[str]  # the frames a learned policy needs, in order
    joint_names: List[str]  # qpos and qvel entries, in order
    action_names: List[str]  # command entries, in order
    robot_cameras: List[CameraSpec]
    class_names: List[str]
    tactile_channels: int
    tactile_sample_shape: List[int]
    tactile_sensor_names: List[str]
    on_sensor_fault: str  # "hold", "continue" or "stop"

class StepResult:
    action: npt.NDArray[np.float32]  # [action_dim] commands, in info.action_names order
    mode: str  # "policy", "recovery" or "await_reset"
    z: int  # confirmed affordance: 0 no-contact, 1 success, 2 failure
    z_probabilities: npt.NDArray[np.float32]  # [3] estimator softmax
    z_smoothed: npt.NDArray[np.float32]  # [3] after the EMA
    flags: List[str]  # "held", "tactile_missing", "non_finite_input", ...
    latency_ms: float  # the C++ step's wall time
    perception_ms: float
    policy_ms: float
    recoveries: int
    channel_health: npt.NDArray[np.uint8]  # [tactile_channels] bit 0 frozen, 1 saturated, 2 missing

class Runtime:
    """The robot runtime over a `craft export` bundle; step() once per control period.

    Raises craft.BundleError for a missing, tampered or incompatible bundle. step() releases the
    GIL; separate Runtimes run in parallel threads.
    """
    def __init__(self, bundle_dir: Union[str, os.PathLike], threads: int = 1,
                 deadline_ms: float = 20.0, recovery: bool = True) -> None: ...
    def reset(self) -> None: ...
    def step(self, time_s: float, qpos: Optional[npt.ArrayLike] = None,
             qvel: Optional[npt.ArrayLike] = None,
             tactile: Optional[npt.ArrayLike] = None,
             images: Union[None, Mapping[str, npt.ArrayLike], Sequence[npt.ArrayLike]] = None,
             nominal_action: Optional[npt.ArrayLike] = None,
             torque_reset: bool = False, recovery_done: bool = False) -> StepResult:
        """One control step. qpos/qvel: [joints]; nominal_action: [action_dim]; tactile:
        [n] + info.tactile_sample_shape, uT; images: uint8 [H, W, 3] per camera. ValueError
        for a wrong dtype or shape, naming the bundle's joints."""
    @property
    def info(self) -> RuntimeInfo: ...
    @property
    def deadline_misses(self) -> int: ...

class Recorder:
    """Records one episode file while the robot runs (docs/your-robot.md, step 1).

    cameras: name -> (height, width); skin: {"sensors", "taxels", "axes", "rate_hz", "names",
    "layout_mm"}. The appends copy their arrays and may come from any thread; a time at or before
    its stream's last raises ValueError. close() returns the report: steps, duration_s, streams
    (name, samples, first_s, last_s, largest_gap_s, refused, jumps, stopped_before_end_s),
    frames_repeated, frames_skipped, peak_queued_bytes, waits, warnings.
    """
    def __init__(self, path: Union[str, os.PathLike], joint_names: Sequence[str],
                 action_names: Sequence[str] = ..., cameras: Mapping[str, Tuple[int, int]] = ...,
                 skin: Optional[Mapping[str, object]] = None, control_rate_hz: float = 50.0,
                 task: str = "", flush_interval_s: float = 0.5,
                 image_gzip_level: int = 1) -> None: ...
    def append_tactile(self, times_s: npt.ArrayLike, values: npt.ArrayLike) -> None: ...
    def append_step(self, time_s: float, qpos: npt.ArrayLike, qvel: npt.ArrayLike,
                    action: npt.ArrayLike) -> None: ...
    def append_frame(self, camera: str, time_s: float, rgb: npt.ArrayLike) -> None: ...
    def close(self, outcome: Optional[str] = None, labels: Optional[npt.ArrayLike] = None,
              labels_source: str = "", attributes: Mapping[str, str] = ...) -> dict: ...
    @property
    def path(self) -> str: ...
    def __enter__(self) -> "Recorder": ...
    def __exit__(self, *args: object) -> None: ...
