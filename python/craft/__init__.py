"""CRAFT from Python: the tactile signal transforms, the episode files and the robot runtime.

    import craft
    rt = craft.Runtime("bundle")            # a bundle from `craft export`
    rt.reset()
    result = rt.step(time_s, qpos, tactile=samples, images={"global": rgb})
    result.action, result.mode, result.z

docs/python.md is the guide; help() on each name gives shapes, units and errors.
"""
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Union
import os

import numpy as np

from . import signals
from ._craft import (BundleError, CameraSpec, EpisodeError, EpisodeProblem, Error, FORMAT_VERSION,
                     Recorder, Runtime, RuntimeInfo, StepResult, TactileOutputs, TactileStream,
                     __version__)
from ._craft import (_read_episode, _tactile_step_ends, _validate_episode_fields,
                     _validate_episode_file, _write_episode)

__all__ = [
    "signals", "Episode", "read_episode", "write_episode", "validate_episode", "TactileStream",
    "TactileOutputs", "Recorder", "Runtime", "RuntimeInfo", "CameraSpec", "StepResult", "Error", "EpisodeError",
    "EpisodeProblem", "BundleError", "FORMAT_VERSION", "AFFORDANCES", "__version__",
]

#: The task affordance z, by value: 0 no-contact, 1 success, 2 failure.
AFFORDANCES = ("no-contact", "success", "failure")


def _default_attrs():
    return {"sim": False, "craft_format": FORMAT_VERSION, "control_rate_hz": 50.0,
            "tactile_rate_hz": 0.0, "torque_condition": "", "task": "", "outcome": ""}


@dataclass
class Episode:
    """One demonstration or rollout (docs/episode-format.md). T control steps, N tactile samples.

    qpos, qvel: float32 [T, D] joint angles (rad) and velocities (rad/s).
    action: float32 [T, A] joint targets.
    tactile: float32 [N, S, M] values (field magnitudes, uT) of S sensors x M taxels, or
        [N, S, M, 3] field vectors (x, y in the pad's plane, z normal to it), or None.
    tactile_t: float64 [N] sample times (s, the control clock), or None.
    t: float64 [T] control-step times (s), or None.
    labels: uint8 [T] affordance per step (0 no-contact, 1 success, 2 failure), or None.
    images: camera name -> uint8 [T, H, W, 3] RGB.
    tactile_layout_mm: float32 [M, 2] (every sensor) or [S, M, 2] taxel positions (x, y, mm),
        or None for the default (5 taxels: the paper's plus; 1 taxel: the origin).
    tactile_names: one str per sensor, or None (sensor_0, sensor_1, ...).
    joint_names: one str per column of qpos, or None (joint_0, joint_1, ...).
    action_names: one str per column of action, or None (the joint names when A == D, else
        action_0, action_1, ...).
    attrs: sim, craft_format, control_rate_hz, tactile_rate_hz, torque_condition, task, outcome
        ("success", "failure" or "" as the recording closed).
    """
    qpos: Optional[np.ndarray] = None
    qvel: Optional[np.ndarray] = None
    action: Optional[np.ndarray] = None
    tactile: Optional[np.ndarray] = None
    tactile_t: Optional[np.ndarray] = None
    t: Optional[np.ndarray] = None
    labels: Optional[np.ndarray] = None
    images: Dict[str, np.ndarray] = field(default_factory=dict)
    tactile_layout_mm: Optional[np.ndarray] = None
    tactile_names: Optional[List[str]] = None
    joint_names: Optional[List[str]] = None
    action_names: Optional[List[str]] = None
    attrs: dict = field(default_factory=_default_attrs)

    @property
    def num_steps(self) -> int:
        return 0 if self.qpos is None else int(self.qpos.shape[0])

    def tactile_step_ends(self) -> np.ndarray:
        """int64 [T]: control step t owns the tactile samples [ends[t-1], ends[t]) (by tactile_t
        when the episode has timestamps, else tactile_rate_hz / control_rate_hz per step), as
        the runtime's replay feeds them. Raises craft.EpisodeError for an invalid episode."""
        return _tactile_step_ends(self._fields())

    def _fields(self) -> dict:
        fields = dict(self.__dict__)
        fields["attrs"] = {**_default_attrs(), **self.attrs}
        return fields


def read_episode(path: Union[str, os.PathLike], images: bool = True,
                 cameras: Optional[List[str]] = None) -> Episode:
    """Reads and validates an episode file.

    images=False skips the camera frames (fast); cameras picks which to read (None: all).
    Raises craft.EpisodeError, with .problems listing every problem, for an invalid or
    missing file.
    """
    return Episode(**_read_episode(os.fspath(path), images, list(cameras or [])))


def write_episode(path: Union[str, os.PathLike], episode: Optional[Episode] = None,
                  image_gzip_level: int = 1, **fields) -> None:
    """Validates and writes an episode file atomically (a temporary file, then a rename).

    Pass an Episode, or its fields as keywords (qpos=..., action=..., attrs={...}). The attrs
    given replace Episode's defaults key by key; an episode with tactile data needs its
    tactile_rate_hz. Raises craft.EpisodeError with every problem, and writes nothing, when the
    episode is invalid; ValueError for an array of the wrong dtype or an attr of the wrong type.
    """
    if episode is None:
        episode = Episode(**fields)
    elif fields:
        raise TypeError("write_episode: give an Episode or its fields, not both")
    _write_episode(os.fspath(path), episode._fields(), image_gzip_level)


def validate_episode(episode: Union[str, os.PathLike, Episode]) -> List[EpisodeProblem]:
    """The problems of an episode file (or an in-memory Episode); empty when it is valid."""
    if isinstance(episode, Episode):
        return _validate_episode_fields(episode._fields())
    return _validate_episode_file(os.fspath(episode))
