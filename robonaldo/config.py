"""Typed config schema: one dataclass per Hydra group, registered as ``base_config``.

Hydra merges every group YAML into these dataclasses, so a misspelt key, a wrong type or an unknown
option fails at composition. ``check_known_keys`` also rejects ``+new_key=...`` additions, which
Hydra's struct mode lets through.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Dict, List, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf


class LoggerKind(str, Enum):
    wandb = "wandb"
    tensorboard = "tensorboard"
    none = "none"


@dataclass
class ProximityRelaxationCfg:
    """Paper Eq. prox_relax and Table "Proximity-based tracking relaxation scales"."""

    enabled: bool = False
    d_near: float = 0.35
    d_far: float = 1.0
    mu: Dict[str, float] = field(default_factory=dict)


@dataclass
class PlannerCfg:
    """Paper appendix "Heuristic planner"."""

    enabled: bool = False
    horizon_s: float = 0.4
    r_thr: float = 0.25
    h_max: float = 0.75
    tau_kick: int = 240
    window: int = 10
    p_offset: List[float] = field(default_factory=lambda: [0.15, -0.1])


@dataclass
class StageCfg:
    """Paper Table "Three-stage curriculum"."""

    id: int = MISSING
    name: str = MISSING
    w_motion: float = MISSING
    w_task: float = MISSING
    w_reg: float = MISSING
    w_motion_loco: Optional[float] = None
    sigma_alpha: float = 1.0
    ball_spawn_xy: float = 0.0
    ball_speed_xy: float = 0.0
    eef_dz_termination: float = MISSING
    anchor_dz_termination: float = MISSING
    shot_threshold: float = 0.5
    init_from_stage: Optional[int] = None
    proximity_relaxation: ProximityRelaxationCfg = field(default_factory=ProximityRelaxationCfg)
    planner: PlannerCfg = field(default_factory=PlannerCfg)


@dataclass
class RewardTermCfg:
    weight: float = MISSING
    sigma: Optional[float] = None
    stage3_scale: float = 1.0
    always_active: bool = False


@dataclass
class InteractionCfg:
    """Constants of the Instant Interaction Reward factors (paper Eq. factors)."""

    sigma_f: float = 1.0
    sigma_g: float = 2.0
    v_min: float = 2.0
    f_thresh: float = 2.0
    distance_sigma: float = 0.5       # m, ankle-ball / torso-ball distance terms
    torso_ball_offset: float = 0.3    # m, torso-ball distance below which the term saturates


@dataclass
class RewardCfg:
    """Paper appendix Table "Reward terms"."""

    scale_by_dt: bool = True
    motion: Dict[str, RewardTermCfg] = field(default_factory=dict)
    task: Dict[str, RewardTermCfg] = field(default_factory=dict)
    reg: Dict[str, RewardTermCfg] = field(default_factory=dict)
    goal_burst_steps: int = 10
    goal_burst_delay_steps: int = 100
    feet_min_contact_s: float = 0.25
    interaction: InteractionCfg = field(default_factory=InteractionCfg)


@dataclass
class DrCfg:
    """Paper appendix "Domain randomization"."""

    enabled: bool = True
    static_friction: List[float] = field(default_factory=lambda: [1.0, 1.0])
    dynamic_friction: List[float] = field(default_factory=lambda: [1.0, 1.0])
    restitution: List[float] = field(default_factory=lambda: [0.0, 0.0])
    joint_default_offset: float = 0.0
    torso_com_offset: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    actuator_delay_steps: List[int] = field(default_factory=lambda: [0, 0])
    push_interval_s: List[float] = field(default_factory=lambda: [1.0, 3.0])
    push_lin_vel: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    push_ang_vel: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class AblationCfg:
    name: str = "none"


@dataclass
class PpoCfg:
    """Paper appendix "PPO (RSL-RL)"."""

    clip_param: float = 0.2
    entropy_coef: float = 0.001
    value_loss_coef: float = 1.0
    use_clipped_value_loss: bool = True
    num_learning_epochs: int = 5
    num_mini_batches: int = 4
    num_steps_per_env: int = 24
    learning_rate: float = 2.0e-5
    schedule: str = "adaptive"
    desired_kl: float = 0.01
    gamma: float = 0.99
    lam: float = 0.95
    max_grad_norm: float = 1.0
    actor_hidden_dims: List[int] = field(default_factory=lambda: [512, 256, 128])
    critic_hidden_dims: List[int] = field(default_factory=lambda: [512, 256, 128])
    activation: str = "elu"
    obs_normalization: bool = True
    init_noise_std: float = 1.0


@dataclass
class MethodCfg:
    name: str = "robonaldo"
    use_reference: bool = True
    ppo: PpoCfg = field(default_factory=PpoCfg)


@dataclass
class RegimeCfg:
    """Paper section "Setup and metrics"."""

    name: str = MISSING
    ball_square: float = 1.0
    ball_speed: List[float] = field(default_factory=lambda: [0.0, 0.0])
    incoming_half_angle_deg: float = 60.0
    arrival_jitter_s: float = 0.25
    start_before_strike_s: Optional[float] = None   # None: episodes start at eval.start_frame


@dataclass
class SimCfg:
    backend: str = "cpu"
    timestep: float = 0.005
    decimation: int = 4
    nthread: int = 0
    integrator: str = "implicitfast"
    cone: str = "pyramidal"
    solver: str = "newton"
    iterations: int = 10
    ls_iterations: int = 20
    tolerance: float = 1e-8
    ls_tolerance: float = 0.01


@dataclass
class MotionCfg:
    name: str = MISSING
    file: Optional[str] = None
    sampling: str = "adaptive"
    adaptive_kernel_size: int = 1
    adaptive_lambda: float = 0.8
    adaptive_uniform_ratio: float = 0.1
    adaptive_alpha: float = 0.001


@dataclass
class RobotCfg:
    name: str = "g1"
    natural_frequency_hz: float = 10.0
    damping_ratio: float = 2.0
    action_scale_factor: float = 0.25
    soft_joint_limit_factor: float = 0.9
    init_height: float = 0.76
    default_joint_pos: Dict[str, float] = field(default_factory=dict)
    anchor_body: str = "torso_link"
    tracked_bodies: List[str] = field(default_factory=list)
    ee_bodies: List[str] = field(default_factory=list)
    feet_bodies: List[str] = field(default_factory=list)
    kick_foot: str = "right_ankle_roll_link"


@dataclass
class SceneCfg:
    ball_radius: float = 0.115
    ball_mass: float = 0.41
    ball_solref: List[float] = field(default_factory=lambda: [-20000.0, -1.5])
    ball_solimp: List[float] = field(default_factory=lambda: [0.9, 0.95, 0.001, 0.5, 2.0])
    ball_priority: int = 2
    ball_friction: List[float] = field(default_factory=lambda: [0.5, 0.005, 0.0001])
    ball_nominal: List[float] = field(default_factory=lambda: [1.0, -0.2, 0.115])
    floor_friction: float = 1.0
    goal_plane_x: float = 5.0
    target_area: List[float] = field(default_factory=lambda: [8.0, 2.0])


@dataclass
class ObsNoiseCfg:
    """Uniform additive noise bounds of the actor observation (the critic is noise-free)."""

    anchor_pos: float = 0.05
    anchor_ori: float = 0.05
    base_ang_vel: float = 0.2
    joint_pos: float = 0.01
    joint_vel: float = 0.5
    ball_pos: float = 0.03
    target_pos: float = 0.1


@dataclass
class RsiCfg:
    """Reference-state initialisation noise (BeyondMimic; beyondmimic-in-mjlab section 3.5)."""

    pos_xy: float = 0.05
    pos_z: float = 0.01
    roll_pitch: float = 0.1
    yaw: float = 0.2
    lin_vel: List[float] = field(default_factory=lambda: [0.5, 0.5, 0.2])
    ang_vel: List[float] = field(default_factory=lambda: [0.52, 0.52, 0.78])
    joint_pos: float = 0.1


@dataclass
class TerminationCfg:
    anchor_ori: float = 0.8          # |g_z^ref - g_z^rob| of gravity projected in the anchor frame
    max_qvel: float = 1000.0         # a simulation instability: |qvel| above this (or non-finite) resets the world


@dataclass
class EnvCfg:
    num_envs: int = 64
    episode_length_s: float = 10.0
    history: int = 5
    ball_frame: str = "pelvis"
    noise: ObsNoiseCfg = field(default_factory=ObsNoiseCfg)
    rsi: RsiCfg = field(default_factory=RsiCfg)
    termination: TerminationCfg = field(default_factory=TerminationCfg)


@dataclass
class TrainCfg:
    """``robonaldo train`` (conf/train/: ``default`` is the paper's scale, ``quick`` a bounded CPU run)."""

    max_iterations: int = MISSING     # PPO iterations of a stage (a resumed run counts from its checkpoint)
    save_interval: int = MISSING      # iterations between checkpoints (and one at the end)
    experiment: str = MISSING         # project name of the logger; runs of another name are never chained
    runs_root: str = MISSING          # where training runs live; a run's id is its dir relative to it


@dataclass
class EvalCfg:
    """Paper section "Setup and metrics"."""

    episodes: int = MISSING
    seed_offset: int = MISSING        # evaluation seeds are seed + offset: disjoint from training seeds
    success_thresholds: List[float] = MISSING
    weak_shot_speed: float = MISSING  # m/s: a contact whose peak ball speed stays below is a "weak shot"
    direction_delay_steps: int = MISSING  # PAiD measures the ball direction this many control steps after contact
    start_frame: int = MISSING


@dataclass
class ChainStepCfg:
    """One trained stage of a lineage, from the root: what the run was trained as."""

    stage: int = MISSING
    method: str = MISSING
    ablation: str = MISSING


@dataclass
class ExperimentCfg:
    """One row of the paper's Table "Simulation results and ablations" (conf/experiment/). A result belongs
    to the row when its checkpoint's lineage chain and its regime equal ``chain`` and ``regime``."""

    row: str = MISSING                # "none": no row selected
    order: Optional[int] = MISSING    # position in the paper's table (1 = first row)
    label: Optional[str] = MISSING    # the paper's entry text (LaTeX)
    section: Optional[str] = MISSING  # block of the table (report.SECTIONS)
    regime: Optional[str] = MISSING   # evaluation regime (conf/regime/)
    chain: List[ChainStepCfg] = MISSING   # the trained stages from the root (a random policy has none before)
    paper: Dict[str, float] = MISSING     # the paper's figures (metric and metric_std)


@dataclass
class BenchCfg:
    num_envs: int = MISSING
    steps: int = MISSING              # control steps per measurement
    repeats: int = MISSING            # measurements; the median is reported


@dataclass
class ReportCfg:
    """``robonaldo report`` settings (not from the paper unless noted)."""

    launch_speed: float = MISSING            # m/s: a real-world-style "valid launch" needs this post-contact speed
    heatmap_bins: List[int] = MISSING        # goal-plane bins along y and z
    related_work: Dict[str, List[bool]] = MISSING  # paper Table "Comparison ..." rows


@dataclass
class Config:
    seed: int = MISSING
    device: str = MISSING
    checkpoint: Optional[str] = MISSING     # eval: a checkpoint path or a run id; train resume: the one to continue
    resume: bool = MISSING
    init_from: Optional[str] = MISSING      # train: the parent, a checkpoint path or a run id (its newest checkpoint)
    logger: LoggerKind = MISSING
    env: EnvCfg = field(default_factory=EnvCfg)
    train: TrainCfg = field(default_factory=TrainCfg)
    eval: EvalCfg = field(default_factory=EvalCfg)
    bench: BenchCfg = field(default_factory=BenchCfg)
    stage: StageCfg = field(default_factory=StageCfg)
    reward: RewardCfg = field(default_factory=RewardCfg)
    dr: DrCfg = field(default_factory=DrCfg)
    ablation: AblationCfg = field(default_factory=AblationCfg)
    method: MethodCfg = field(default_factory=MethodCfg)
    regime: RegimeCfg = field(default_factory=RegimeCfg)
    sim: SimCfg = field(default_factory=SimCfg)
    motion: MotionCfg = field(default_factory=MotionCfg)
    robot: RobotCfg = field(default_factory=RobotCfg)
    scene: SceneCfg = field(default_factory=SceneCfg)
    experiment: ExperimentCfg = field(default_factory=ExperimentCfg)
    report: ReportCfg = field(default_factory=ReportCfg)


def register() -> None:
    ConfigStore.instance().store(name="base_config", node=Config)


register()


class UnknownConfigKeyError(KeyError):
    pass


def check_known_keys(cfg: DictConfig, schema: type = Config, path: str = "") -> None:
    """Reject keys that are not fields of the schema (``+new_key=...`` additions)."""
    if not dataclasses.is_dataclass(schema):
        return
    fields = {f.name: f for f in dataclasses.fields(schema)}
    unknown = sorted(k for k in cfg.keys() if k not in fields and k != "hydra")
    if unknown:
        where = path or "<root>"
        raise UnknownConfigKeyError(
            f"unknown key(s) {unknown} under '{where}' ({schema.__name__}); valid keys: {sorted(fields)}"
        )
    hints = _resolved_hints(schema)
    for name in fields:
        if name not in cfg:
            continue
        sub = cfg._get_node(name)
        t = hints.get(name)
        if isinstance(sub, DictConfig) and dataclasses.is_dataclass(t):
            check_known_keys(sub, t, f"{path}.{name}" if path else name)
        elif isinstance(sub, DictConfig) and _dict_value_type(t) is not None:
            vt = _dict_value_type(t)
            for k in sub.keys():
                item = sub._get_node(k)
                if isinstance(item, DictConfig):
                    check_known_keys(item, vt, f"{path}.{name}.{k}" if path else f"{name}.{k}")


def _resolved_hints(schema: type) -> Dict[str, Any]:
    import typing

    return typing.get_type_hints(schema)


def _dict_value_type(t: Any) -> Optional[type]:
    import typing

    if typing.get_origin(t) in (dict, Dict):
        vt = typing.get_args(t)[1]
        return vt if dataclasses.is_dataclass(vt) else None
    return None


def to_object(cfg: DictConfig) -> Config:
    """Validate (unknown keys, missing values) and convert to the typed ``Config``."""
    check_known_keys(cfg)
    plain = OmegaConf.masked_copy(cfg, [k for k in cfg.keys() if k != "hydra"]) if "hydra" in cfg else cfg
    return OmegaConf.to_object(plain)  # type: ignore[return-value]
