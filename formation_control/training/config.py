"""Hyper-parameters of a training run: one dataclass, written beside every model.

From the paper (Table 1, paper-notes §5): FC (64, 128, 128), actor lr 1e-4, critic lr 1e-3,
batch 1024, 250-step episodes. Everything else the paper leaves open is decided here.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

from formation_control.avoidance.costs import COSTS
from formation_control.avoidance.observation import E_OBS_MAX_M
from formation_control.policy.gain import actor_outputs
from formation_control.profiles import NOISE_PROFILES, parse_cell
from sim_world.params import spec


@dataclass(frozen=True)
class EnvParams:
    cost: str = spec("stream", "Avoidance cost: stream, apf-risk, apf-stop or exponential")
    n_worlds: int = spec(16, "Worlds stepped together", 1, 4096)
    episode_steps: int = spec(250, "Steps before truncation (paper: 250)", 1, 100000)
    reward_scale: float = spec(
        0.1, "Reward = -scale * (tracking cost + avoidance cost)", 1e-6, 1e6
    )
    tracking_weight: float = spec(
        1.0,
        "Q_e = weight * I in the tracking cost e^T Q_e e (eq. 7; the paper leaves Q_e open)",
        1e-6,
        1e6,
    )
    start_jitter_m: float = spec(
        E_OBS_MAX_M,
        "Followers start up to this far from their slots (uniform disc; by "
        "default the observation's |e| clip) [m]",
        0.0,
        10.0,
    )
    start_heading_jitter_deg: float = spec(
        90.0,
        "Followers start headed up to this far off the navigator's heading (uniform) [deg]",
        0.0,
        180.0,
    )
    apf_gain: float = spec(1.0, "Gain of the APF cost", 0.0, 1e6)
    exp_gain: float = spec(1.0, "Gain of the exponential cost", 0.0, 1e6)
    exp_scale_m: float = spec(0.2, "Length scale of the exponential cost [m]", 1e-6, 100.0)
    contact_cost: float = spec(
        300.0,
        "Cost of each follower-step in contact, added to the paper's (0 = the paper's reward)",
        0.0,
        1e6,
    )
    clearance_cost: float = spec(
        0.0,
        "Cost w (1 - d / margin)^2 of a follower whose footprint is d < clearance_margin_m from "
        "an obstacle surface (the simulator's true d), added to the paper's (0 = none)",
        0.0,
        1e6,
    )
    clearance_margin_m: float = spec(
        0.3, "Clearance below which clearance_cost is charged [m]", 1e-3, 10.0
    )
    randomise: bool = spec(
        True,
        "Draw each training episode's noise profile and obstacle density (False = the world "
        "as given, the paper's)",
    )
    noise_weights: tuple = spec(
        [0.35, 0.45, 0.2],
        "Weights (normalised to probabilities) of the noise profiles noiseless, low, paper in "
        "randomised training (the paper's noise, whose errors are 4x larger, would dominate "
        "the reward otherwise)",
    )
    base: bool = spec(
        True, "Observe the base controller's action (stream-controller), for a residual policy"
    )
    park_fraction: float = spec(
        0.0,
        "Probability that a training world is a parked scene in an episode: its navigator "
        "drives straight, waits 5-15 s (cut by the episode's end) with one follower's slot inside "
        "an added obstacle, then drives on (training/parked.py; issue 12's parked-on-slot "
        "encounter); 0 = none",
        0.0,
        1.0,
    )

    def __post_init__(self) -> None:
        if self.cost not in COSTS:
            raise ValueError(f"cost must be one of {', '.join(COSTS)}, got '{self.cost}'")
        if (
            len(self.noise_weights) != len(NOISE_PROFILES)
            or min(self.noise_weights) < 0
            or sum(self.noise_weights) <= 0
        ):
            raise ValueError(
                f"noise_weights needs {len(NOISE_PROFILES)} non-negative weights, not all 0"
            )


ALGORITHMS = ("ddpg", "td3")
SELECTIONS = ("score", "targets")  # which validated actor is exported (train.is_better)


@dataclass(frozen=True)
class DDPGConfig:
    seed: int = spec(
        0, "Seed of the worlds, the networks, the noise and the sampling", 0, 2**31 - 1
    )
    env: EnvParams = field(default_factory=EnvParams)
    algorithm: str = spec(
        "ddpg",
        "ddpg (the paper) or td3 (Fujimoto et al. 2018: twin critics, the smaller target, "
        "a smoothed target action and a delayed actor)",
    )
    privileged_critic: bool = spec(
        False,
        "Asymmetric critic: Q also sees what the simulator knows and a robot does not (the "
        "world's noise profile, obstacle count, true clearance and tracking error); the actor, "
        "what deployment runs, sees the observation alone",
    )
    total_env_steps: int = spec(
        40_000, "Vector steps (each = n_worlds x n_followers transitions)", 1, 10**9
    )
    hidden: tuple = spec((64, 128, 128), "Hidden layers of actor and critic (paper)")
    head: str = spec(
        "tanh",
        "Actor head: tanh (default; see docs/TRAINING.md for the measured comparison) "
        "or softmax (the paper)",
    )
    residual_scale: float = spec(
        0.25,
        "Residual policy: action = clip(stream-controller's + scale * tanh(z)), normalised; "
        "0 = the actor alone (the paper)",
        0.0,
        2.0,
    )
    gain_channel: str = spec(
        "none",
        "Gain policy: the actor chooses stream-controller's k_stream per step, alone (only) or "
        "beside the residual (add); none = it outputs the action (policy/gain.py)",
    )
    gain_octaves: float = spec(
        1.0, "Gain policy: k_stream = the default x 2^(octaves x u), u in [-1, 1]", 0.0, 4.0
    )
    gain_one_sided: bool = spec(
        False,
        "Gain policy: k_stream never below the default (u clipped at 0 from below): the actor "
        "can only add to the base's push, never take from it",
    )
    actor_lr: float = spec(1e-4, "Actor learning rate, Adam (paper)", 0.0, 1.0)
    critic_lr: float = spec(1e-3, "Critic learning rate, Adam (paper)", 0.0, 1.0)
    batch_size: int = spec(1024, "Minibatch of follower transitions (paper)", 1, 10**6)
    gamma: float = spec(0.98, "Discount (not in the paper)", 0.0, 1.0)
    tau: float = spec(0.005, "Polyak factor of the target networks", 0.0, 1.0)
    actor_average: float = spec(
        0.0,
        "Validate and export a running average of the actor's weights, moved toward the actor "
        "by this factor after each actor update (a Polyak average like the target networks', "
        "slower); 0 = the actor itself. DDPG's actor swings between validations",
        0.0,
        1.0,
    )
    buffer_size: int = spec(1_000_000, "Replay capacity in follower transitions", 1, 10**8)
    learning_starts: int = spec(1_000, "Vector steps of random actions before learning", 0, 10**9)
    actor_starts: int = spec(
        3_500,
        "Vector steps before the actor is first updated (the critic learns alone before)",
        0,
        10**9,
    )
    residual_penalty: float = spec(
        3.0,
        "Actor loss + this x mean squared residual tanh(z): stay near the base "
        "controller unless the critic clearly prefers otherwise",
        0.0,
        1e6,
    )
    updates_per_step: int = spec(1, "Gradient updates per vector step", 1, 1000)
    exploration_std: float = spec(
        0.1, "Std of the Gaussian noise on the normalised action (paper recipe: 0.2)", 0.0, 10.0
    )
    grad_clip: float = spec(10.0, "Max gradient norm of either network", 0.0, 1e6)
    policy_delay: int = spec(2, "td3: critic updates per actor (and target) update", 1, 1000)
    target_noise_std: float = spec(
        0.2, "td3: std of the noise on the target action (normalised)", 0.0, 10.0
    )
    target_noise_clip: float = spec(
        0.5, "td3: the target action's noise clipped to +/- this (normalised)", 0.0, 10.0
    )
    threads: int = spec(1, "torch and numba threads", 1, 256)
    val_every_episodes: int = spec(
        10, "Validate the actor (no noise) every this many episodes", 1, 10**6
    )
    val_worlds: int = spec(
        16, "Validation worlds per profile (seeds 900000 + w, the same every time)", 1, 4096
    )
    val_profiles: tuple = spec(
        ("noiseless/dense", "low/paper", "paper/paper"),
        "Validation profiles 'noise/density' (formation_control/profiles.py); "
        "the score is their mean",
    )
    val_steps: int = spec(1000, "Steps of each validation episode", 1, 100000)
    selection: str = spec(
        "score",
        "Which validated actor is exported: 'score' (the best validation score) or 'targets' "
        "(the most validation profiles where its collision rate is at most the untrained "
        "actor's and its tracking error at most 1.05 x, issue 12's targets against the base; "
        "the score breaks ties)",
    )
    log_every_episodes: int = spec(1, "CSV row every this many episodes", 1, 10**6)
    checkpoint_every_episodes: int = spec(20, "Checkpoint every this many episodes", 1, 10**6)

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(
                f"algorithm must be one of {', '.join(ALGORITHMS)}, got '{self.algorithm}'"
            )
        if self.selection not in SELECTIONS:
            raise ValueError(
                f"selection must be one of {', '.join(SELECTIONS)}, got '{self.selection}'"
            )
        actor_outputs(self.gain_channel, self.head)  # a known channel
        default_octaves = type(self).__dataclass_fields__["gain_octaves"].default
        if self.gain_channel == "none" and (
            self.gain_one_sided or self.gain_octaves != default_octaves
        ):
            raise ValueError(
                "--gain-octaves and --gain-one-sided shape a gain policy: give them with "
                "--gain-channel only or add"
            )
        if self.gain_channel != "none" and not (self.env.base and self.residual_scale > 0.0):
            raise ValueError(
                "a gain policy (--gain-channel add or only) acts through stream-controller: "
                "train it with the robust recipe (the default: drop --recipe paper, "
                "--no-base and --residual-scale 0)"
            )
        if (self.residual_scale > 0.0) != self.env.base:
            raise ValueError(
                "a residual actor (residual_scale > 0) and the base block in the observation "
                "(env.base) go together"
            )
        if not self.hidden or min(self.hidden) < 1:
            raise ValueError(f"hidden layers need at least one unit each, got {self.hidden}")
        if self.residual_scale > 0.0 and self.head != "tanh":
            raise ValueError(
                "a residual actor needs the tanh head (use --recipe paper for softmax)"
            )
        for cell in self.val_profiles:
            parse_cell(cell)
        for name in ("learning_starts", "actor_starts"):
            if getattr(self, name) >= self.total_env_steps:
                flag = "--" + name.replace("_", "-")
                raise ValueError(
                    f"{name} ({flag}, {getattr(self, name)}) must be below total_env_steps "
                    f"(--total-env-steps, {self.total_env_steps}): the run would never train"
                )

    def to_dict(self) -> dict:
        return asdict(self)


RECIPES = ("robust", "paper")


def recipe(name: str, cfg: DDPGConfig | None = None) -> DDPGConfig:
    """``robust`` (the defaults: residual on stream-controller, randomised noise and density,
    contact cost, validation over three profiles) or ``paper`` (the actor alone on the paper's
    reward, in the paper's world, validated there)."""
    cfg = cfg or DDPGConfig()
    if name == "robust":
        return cfg
    if name == "paper":
        env = replace(cfg.env, contact_cost=0.0, clearance_cost=0.0, randomise=False, base=False)
        return replace(
            cfg,
            env=env,
            residual_scale=0.0,
            residual_penalty=0.0,
            actor_starts=0,
            exploration_std=0.2,
            val_profiles=("paper/paper",),
        )
    raise ValueError(f"recipe must be one of {', '.join(RECIPES)}, got '{name}'")
