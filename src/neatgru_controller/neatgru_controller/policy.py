"""GenomePolicy: evolved networks as a footbot_sim BatchedPolicy, original controller I/O (facts §3)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from neatgru_controller.batched import NetworkBatch, NetworkState, compile_networks
from neatgru_controller.genome import Genome
from neatgru_controller.policy_kernel import N_BEARING_INPUTS, PROXIMITY_RANGE_M, RANGE_SCALE_CM, fill_inputs

TASK_IOS = ("bearing", "no-bearing")
WHEEL_OFFSET_CM_S = -34.35  # wheel = -34.35 + 68.7 * o, o in (0, 1)
WHEEL_GAIN_CM_S = 68.7


def range_input(range_cm: np.ndarray) -> np.ndarray:
    return np.where(range_cm > RANGE_SCALE_CM, 1.0, range_cm / RANGE_SCALE_CM)


def bearing_inputs(bearing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(right, left) bearing inputs, computed the way the controller does (facts §3)."""
    negative = bearing < 0
    left_if_negative = np.abs(bearing) / (2.0 * math.pi)
    right_if_positive = bearing / (2.0 * math.pi)
    right = np.where(negative, 1.0 - left_if_negative, right_if_positive)
    left = np.where(negative, left_if_negative, 1.0 - right_if_positive)
    return right, left


def proximity_inputs(proximity_m: np.ndarray) -> np.ndarray:
    # 0 means "nothing seen"; otherwise nearer obstacles give larger inputs.
    return np.where(proximity_m == 0.0, 0.0, 1.0 - proximity_m / PROXIMITY_RANGE_M)


def _check_rays(proximity: np.ndarray, n_inputs: int) -> None:
    n_rays = n_inputs - N_BEARING_INPUTS
    if proximity.ndim != 2 or proximity.shape[1] != n_rays:
        raise ValueError(
            f"bearing task networks take {n_rays} proximity rays; observation shape is {proximity.shape}"
        )


def network_inputs(obs: object, task_io: str, n_inputs: int) -> np.ndarray:
    """float64[N, n_inputs] network inputs from a footbot_sim Observation (one compiled pass)."""
    range_cm = np.ascontiguousarray(obs.range_cm, dtype=np.float64)  # type: ignore[attr-defined]
    values = np.empty((range_cm.shape[0], n_inputs))
    use_bearing = task_io == "bearing"
    if use_bearing:
        proximity = np.ascontiguousarray(obs.proximity, dtype=np.float64)  # type: ignore[attr-defined]
        _check_rays(proximity, n_inputs)
        bearing = np.ascontiguousarray(obs.bearing, dtype=np.float64)  # type: ignore[attr-defined]
    else:
        proximity = np.zeros((0, 0))
        bearing = range_cm
    fill_inputs(range_cm, bearing, proximity, use_bearing, values)
    return values


def network_inputs_reference(obs: object, task_io: str, n_inputs: int) -> np.ndarray:
    """`network_inputs` in numpy, the readable definition the kernel is tested against."""
    range_cm = np.asarray(obs.range_cm, dtype=np.float64)  # type: ignore[attr-defined]
    values = np.zeros((range_cm.shape[0], n_inputs))
    values[:, 0] = 1.0
    values[:, 1] = range_input(range_cm)
    if task_io == "bearing":
        proximity = np.asarray(obs.proximity, dtype=np.float64)  # type: ignore[attr-defined]
        _check_rays(proximity, n_inputs)
        right, left = bearing_inputs(np.asarray(obs.bearing, dtype=np.float64))  # type: ignore[attr-defined]
        values[:, 2] = right
        values[:, 3] = left
        values[:, N_BEARING_INPUTS:] = proximity_inputs(proximity)
    return values


def wheel_speeds(outputs: np.ndarray) -> np.ndarray:
    """(left, right) wheel speeds in cm/s from the two network outputs."""
    return WHEEL_OFFSET_CM_S + WHEEL_GAIN_CM_S * outputs[:, :2]


class GenomePolicy:
    """Robot r runs network net_index[r] of the batch (several robots may share one genome)."""

    def __init__(
        self, network_batch: NetworkBatch, net_index: Sequence[int] | np.ndarray, task_io: str
    ) -> None:
        if task_io not in TASK_IOS:
            raise ValueError(f"task_io must be one of {TASK_IOS}, got {task_io!r}")
        expected_inputs = 2 if task_io == "no-bearing" else None
        if expected_inputs is not None and network_batch.n_inputs != expected_inputs:
            raise ValueError(
                f"no-bearing networks take 2 inputs (bias, range); these take {network_batch.n_inputs}"
            )
        if task_io == "bearing" and network_batch.n_inputs <= N_BEARING_INPUTS:
            raise ValueError(f"bearing networks need more than 4 inputs; these take {network_batch.n_inputs}")
        if network_batch.n_outputs != 2:
            raise ValueError(f"2 wheels need 2 outputs; the networks have {network_batch.n_outputs}")
        self.batch = network_batch
        self.net_index = np.ascontiguousarray(net_index, dtype=np.int32)
        self.task_io = task_io

    @classmethod
    def from_genomes(
        cls, genomes: Sequence[Genome], net_index: Sequence[int] | np.ndarray, task_io: str
    ) -> GenomePolicy:
        return cls(compile_networks(genomes), net_index, task_io)

    def reset(self, n: int) -> NetworkState:
        """Flushed networks for n robots (n must match net_index)."""
        if n != len(self.net_index):
            raise ValueError(f"policy built for {len(self.net_index)} robots, reset asked for {n}")
        return self.batch.new_state(self.net_index)

    def act(self, pstate: NetworkState, obs: object) -> tuple[NetworkState, np.ndarray]:
        inputs = network_inputs(obs, self.task_io, self.batch.n_inputs)
        # Finished robots no longer move; skipping their networks saves time as episodes end.
        done = getattr(obs, "done", None)
        skip = None if done is None else np.asarray(done, dtype=bool)
        outputs = self.batch.activate(pstate, inputs, skip=skip)
        return pstate, wheel_speeds(outputs)
