"""GenomePolicy: evolved networks as a footbot_sim BatchedPolicy, original controller I/O (facts §3)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from footbot_sim.constants import MAX_WHEEL_CM_S

from neatgru_controller.batched import NetworkBatch, NetworkState, compile_networks
from neatgru_controller.genome import Genome
from neatgru_controller.policy_kernel import PROXIMITY_RANGE_M, RANGE_SCALE_CM, fill_inputs
from neatgru_controller.task_io import N_BEARING_INPUTS, TaskIO, task_io

# wheel = -34.35 + 68.7 * o, o in (0, 1): the full wheel range of the original controller (doubling is exact)
WHEEL_OFFSET_CM_S = -MAX_WHEEL_CM_S
WHEEL_GAIN_CM_S = 2.0 * MAX_WHEEL_CM_S


def range_input(range_cm: np.ndarray) -> np.ndarray:
    """Range input R / 1350 cm, saturating at 1 beyond 13.5 m (float64, same shape as `range_cm`)."""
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
    """Proximity inputs 1 - d / 0.1 m of the ray readings d (m, float64 [N, n_rays]); 0 where d is 0."""
    # 0 means "nothing seen"; otherwise nearer obstacles give larger inputs.
    return np.where(proximity_m == 0.0, 0.0, 1.0 - proximity_m / PROXIMITY_RANGE_M)


def _check_rays(proximity: np.ndarray, n_inputs: int) -> None:
    n_rays = n_inputs - N_BEARING_INPUTS
    if proximity.ndim != 2 or proximity.shape[1] != n_rays:
        raise ValueError(
            f"bearing task networks take {n_rays} proximity rays; observation shape is {proximity.shape}"
        )


def _io(experiment: str | TaskIO) -> TaskIO:
    return experiment if isinstance(experiment, TaskIO) else task_io(experiment)


def network_inputs(obs: object, experiment: str | TaskIO, n_inputs: int) -> np.ndarray:
    """float64[N, n_inputs] network inputs from a footbot_sim Observation (one compiled pass)."""
    range_cm = np.ascontiguousarray(obs.range_cm, dtype=np.float64)  # type: ignore[attr-defined]
    values = np.empty((range_cm.shape[0], n_inputs))
    use_bearing = _io(experiment).uses_bearing
    if use_bearing:
        proximity = np.ascontiguousarray(obs.proximity, dtype=np.float64)  # type: ignore[attr-defined]
        _check_rays(proximity, n_inputs)
        bearing = np.ascontiguousarray(obs.bearing, dtype=np.float64)  # type: ignore[attr-defined]
    else:
        proximity = np.zeros((0, 0))
        bearing = range_cm
    fill_inputs(range_cm, bearing, proximity, use_bearing, values)
    return values


def network_inputs_reference(obs: object, experiment: str | TaskIO, n_inputs: int) -> np.ndarray:
    """`network_inputs` in numpy, the readable definition the kernel is tested against."""
    range_cm = np.asarray(obs.range_cm, dtype=np.float64)  # type: ignore[attr-defined]
    values = np.zeros((range_cm.shape[0], n_inputs))
    values[:, 0] = 1.0
    values[:, 1] = range_input(range_cm)
    if _io(experiment).uses_bearing:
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
        self, network_batch: NetworkBatch, net_index: Sequence[int] | np.ndarray, experiment: str
    ) -> None:
        io = task_io(experiment)
        if not io.uses_bearing and network_batch.n_inputs != io.n_inputs:
            raise ValueError(
                f"{io.experiment} networks take {io.n_inputs} inputs (bias, range); "
                f"these take {network_batch.n_inputs}"
            )
        # Bearing networks: the ray count is checked against the observation (other presets may be tried).
        if io.uses_bearing and network_batch.n_inputs <= N_BEARING_INPUTS:
            raise ValueError(
                f"{io.experiment} networks need more than {N_BEARING_INPUTS} inputs; "
                f"these take {network_batch.n_inputs}"
            )
        if network_batch.n_outputs != io.n_outputs:
            raise ValueError(
                f"2 wheels need {io.n_outputs} outputs; the networks have {network_batch.n_outputs}"
            )
        self.batch = network_batch
        self.net_index = np.ascontiguousarray(net_index, dtype=np.int32)
        self.io = io

    @classmethod
    def from_genomes(
        cls, genomes: Sequence[Genome], net_index: Sequence[int] | np.ndarray, experiment: str
    ) -> GenomePolicy:
        """Compile `genomes` into one NetworkBatch; robot r runs genome `net_index[r]` (int [R])."""
        return cls(compile_networks(genomes), net_index, experiment)

    def reset(self, n: int) -> NetworkState:
        """Flushed networks for n robots (n must match net_index)."""
        if n != len(self.net_index):
            raise ValueError(f"policy built for {len(self.net_index)} robots, reset asked for {n}")
        return self.batch.new_state(self.net_index)

    def act(self, pstate: NetworkState, obs: object) -> tuple[NetworkState, np.ndarray]:
        """One network activation per robot: (state, wheel speeds float64 [N, 2] in cm/s)."""
        inputs = network_inputs(obs, self.io, self.batch.n_inputs)
        # Finished robots no longer move; skipping their networks saves time as episodes end.
        done = getattr(obs, "done", None)
        skip = None if done is None else np.asarray(done, dtype=bool)
        outputs = self.batch.activate(pstate, inputs, skip=skip)
        return pstate, wheel_speeds(outputs)
