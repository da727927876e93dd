"""Measurements -> the observation of ``avoidance/observation.py``, with the per-robot state
it needs.

One class for the training environment, the evaluation and the follower node, so the three
can never build different observations. The state carried from step to step: the stream
avoidance (avoid flags, cylinders, c_desired), the estimates of the tracking error and the
navigator velocity (``estimators.ErrorEstimator``), and for a residual policy the
base controller (``stream-controller``) whose action ends the observation.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass

import numpy as np

from formation_control.avoidance.cylinder import Cylinders
from formation_control.avoidance.observation import build_observation, nearest_neighbours
from formation_control.avoidance.params import AvoidanceParams
from formation_control.avoidance.stream import StreamAvoidance
from formation_control.controllers.stream import StreamController, StreamControllerParams
from formation_control.controllers.tracking import TrackingParams, error_estimator
from formation_control.formation import FormationSetup
from sim_world.params import WorldParams
from sim_world.sensing import Measurements

N_NEIGHBOURS = 3  # K of the observation layout


def observation_params() -> dict:
    """The parameters that shape a policy's observation and, for a residual policy, its base
    action: the avoidance's, the tracking law's and ``stream-controller``'s, as this code
    builds them (the defaults). A model records those it was trained with (``policy.json``,
    ``observation.params``) and is refused where they differ: changing one changes what every
    policy sees and does, so it means retraining."""
    params = {
        "avoidance": asdict(AvoidanceParams()),
        "tracking": asdict(TrackingParams()),
        "stream_controller": asdict(StreamControllerParams()),
    }
    return json.loads(json.dumps(params))  # as policy.json holds them (tuples as lists)


@dataclass
class Observation:
    """One step's observation and the avoidance quantities the costs need."""

    obs: np.ndarray  # (W, F, D) float32
    e_m: np.ndarray  # (W, F, 2) estimated tracking error, world frame
    cylinders: Cylinders
    c: np.ndarray  # (W, F, 2) stream value per side
    c_desired: np.ndarray  # (W, F, 2)
    avoid: np.ndarray  # (W, F, 2) bool
    base_n: np.ndarray | None = (
        None  # (W, F, 2) the base controller's normalised action, residual policies only
    )


class Observer:
    def __init__(
        self,
        world: WorldParams,
        setup: FormationSetup,
        avoidance: AvoidanceParams | None = None,
        tracking: TrackingParams | None = None,
        n_neighbours: int = N_NEIGHBOURS,
        backend: str = "numba",
        base: bool = False,
    ) -> None:
        """``base``: also run ``stream-controller`` and append its normalised action (residual
        policies)."""
        self.world = world
        self.avoidance_params = avoidance or AvoidanceParams()
        self.estimator = error_estimator(
            world, setup.slots_m, setup.formation_slots_m, tracking or TrackingParams()
        )
        self.avoidance = StreamAvoidance(self.avoidance_params, setup.beam_angles_rad, backend)
        self.n_neighbours = n_neighbours
        self.base = (
            StreamController(
                world,
                setup.slots_m,
                setup.beam_angles_rad,
                backend=backend,
                formation_slots_m=setup.formation_slots_m,
                estimator=self.estimator,  # stepped here, once per step
            )
            if base
            else None
        )
        self._limits = np.array([world.a_max_mps2, world.beta_max_radps2])

    def reset(self) -> None:
        self.estimator.reset()
        self.avoidance.reset()
        if self.base is not None:
            self.base.reset()

    def observe(self, m: Measurements) -> Observation:
        e = self.estimator.estimate(m)
        _, cyl, c = self.avoidance.update(m.scan_m)
        av = self.avoidance
        nb = nearest_neighbours(
            m.range_m, m.bearing_rad, m.in_range, self.n_neighbours, self.world.connection_zone_m
        )
        obs = build_observation(
            e,
            self.estimator.nav_velocity.estimate_mps,
            m.heading_rad,
            m.speed_mps,
            m.yaw_rate_radps,
            nb,
            cyl,
            av.avoid,
            c - av.c_desired,
            self.avoidance_params.detect_range_m,
        )
        if self.base is None:
            return Observation(obs, e, cyl, c, av.c_desired, av.avoid)
        base_n = np.clip(self.base.act(m, e) / self._limits, -1.0, 1.0)
        obs = np.concatenate([obs, base_n.astype(np.float32)], axis=-1)
        return Observation(obs, e, cyl, c, av.c_desired, av.avoid, base_n)
