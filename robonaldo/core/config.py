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


class RewardWeights(str, Enum):
    """How a method weights its reward terms: ``stage`` (RoboNaldo's curriculum scales, Table "Three-stage
    curriculum") or ``table`` (the term table's own absolute weights, a baseline's)."""

    stage = "stage"
    table = "table"


class Removable(str, Enum):
    """What a method or an ablation may remove of RoboNaldo's Stage-3 interface (``removes``)."""

    planner = "planner"
    stabilization = "stabilization"
    adaptive_sampling = "adaptive_sampling"


class AliveRule(str, Enum):
    """What ends an evaluation episode as not alive (``experiment.alive``): the stage's terminations, which ended
    its training episodes, or ``eval.fall_terminations`` (anchor height and tilt, not in the paper)."""

    terminations = "terminations"
    fall = "fall"


class EvalTerminations(str, Enum):
    """Whose terminations an evaluation ends its episodes by (``eval.terminations``), where the row's alive rule is
    the stage's: the checkpoint's own (what it was trained with), or conf/'s (the paper's) in their place, which
    judges a policy trained with a termination not in the paper (``train=cpu_long_drift``) by the paper's rule."""

    checkpoint = "checkpoint"
    conf = "conf"


# What a policy was trained on (its stage, motion, network, inputs and terminations; the reward and reset tables too,
# so that a baseline's run is checked and built as what it is): a checkpoint records these groups, and eval, play and
# export take them from it (robonaldo.learn.policy.checkpoint_config); the regime, episodes, seeds, randomization and
# simulation stay the user's.
POLICY_GROUPS = ("stage", "motion", "method", "ablation", "robot", "observation", "termination", "reward", "events")


@dataclass
class TermCfg:
    """One row of a term table (mjlab-style): the function of the concept's module named by ``fn``
    (default: the row's key) with keyword ``params``."""

    fn: Optional[str] = None
    params: Dict[str, Any] = field(default_factory=dict)


@dataclass
class RewardTermCfg(TermCfg):
    """A reward term: effective weight = weight x stage group weight x stage.reward_scales[name] (x dt)."""

    weight: float = MISSING
    sigma: Optional[float] = None      # kernel std sigma_0; divided by stage.sigma_alpha
    always_active: bool = False        # ignores the group weight (w_reg) of the stage
    stages: Optional[List[int]] = None  # the stages where the term is active (default: every stage)


@dataclass
class ObservationTermCfg(TermCfg):
    history: bool = False              # kept over observation.history steps (oldest first)
    noise: Optional[float] = None      # uniform actor noise bound, drawn once per sample; the critic is clean


@dataclass
class ProximityRelaxationCfg:
    """Paper Eq. prox_relax and Table "Proximity-based tracking relaxation scales"."""

    enabled: bool = MISSING
    d_near: float = MISSING
    d_far: float = MISSING
    mu: Dict[str, float] = field(default_factory=dict)


@dataclass
class PlannerCfg:
    """Paper appendix "Heuristic planner"."""

    enabled: bool = MISSING
    horizon_s: float = MISSING
    r_thr: float = MISSING
    h_max: float = MISSING
    tau_kick: int = MISSING
    window: int = MISSING
    p_offset: List[float] = MISSING
    max_step: float = MISSING          # m, the cap of |p~_b - p_anc| in p_des
    loco_frame: int = MISSING          # the frame the clock holds while locomoting
    t_stab: int = MISSING              # control steps of post-kick stabilization


@dataclass
class StageCfg:
    """Paper Table "Three-stage curriculum"."""

    id: int = MISSING
    name: str = MISSING
    w_motion: float = MISSING
    w_task: float = MISSING
    w_reg: float = MISSING
    w_motion_loco: Optional[float] = None     # Stage 3: w_motion in locomotion mode
    w_loco: float = MISSING                   # the locomotion terms (reward.loco), with the planner interface
    sigma_alpha: float = MISSING
    reward_scales: Dict[str, float] = field(default_factory=dict)   # per-term "(1.0/x)" scales of this stage
    ball_spawn_xy: float = MISSING
    ball_speed_xy: float = MISSING
    eef_dz_termination: float = MISSING
    anchor_dz_termination: float = MISSING
    shot_threshold: float = MISSING
    init_from_stage: Optional[int] = None
    proximity_relaxation: Optional[ProximityRelaxationCfg] = None
    planner: Optional[PlannerCfg] = None
    ball: TermCfg = field(default_factory=TermCfg)   # the training ball sampler (events.ball) of this stage


@dataclass
class RewardCfg:
    """Paper appendix Table "Reward terms": three term tables, each term a function of rewards.py. A variant
    table inherits another (``defaults``) and removes a term with ``<term>: null``."""

    name: str = MISSING                # the table's option name (conf/reward/<name>.yaml)
    scale_by_dt: bool = MISSING
    motion: Dict[str, Optional[RewardTermCfg]] = field(default_factory=dict)
    task: Dict[str, Optional[RewardTermCfg]] = field(default_factory=dict)
    reg: Dict[str, Optional[RewardTermCfg]] = field(default_factory=dict)
    loco: Dict[str, Optional[RewardTermCfg]] = field(default_factory=dict)   # Stage 3's locomotion terms (x w_loco)
    goal_burst_steps: int = MISSING
    goal_reset_delay_steps: int = MISSING
    feet_min_contact_s: float = MISSING


@dataclass
class AmpPhiCfg:
    """AMP's state features Phi(s) as an observation group: functions of robonaldo.task.phi, concatenated in
    order, of the robot's state (the "amp" group, ``extras["amp_next"]``) and of every reference frame."""

    features: List[str] = MISSING
    key_bodies: List[str] = MISSING    # tracked bodies whose positions (heading frame) Phi carries


@dataclass
class ObservationCfg:
    """Paper appendix Table "Policy observation vector": the actor's terms in order, the critic's extras. A
    variant table inherits another (``defaults``) and removes a term with ``<term>: null``."""

    name: str = MISSING                # the table's option name (conf/observation/<name>.yaml)
    history: int = MISSING
    actor_dim: int = MISSING           # the paper's total, checked when the environment is built
    critic_dim: int = MISSING
    actor: Dict[str, Optional[ObservationTermCfg]] = field(default_factory=dict)
    critic_extra: Dict[str, Optional[ObservationTermCfg]] = field(default_factory=dict)
    amp: Optional[AmpPhiCfg] = None    # AMP's Phi(s), the "amp" group (observation=amp; null: no such group)


@dataclass
class EpisodeCfg:
    """What kind of episodes these are: training's (``events.episodes``) or an evaluation regime's
    (``regime.episodes``); the environment reads the one it was built for."""

    kick_entry_jitter: bool = True     # Stage 3 enters the kick at tau_kick +- window (false: exactly at tau_kick)
    goal_round_reset: bool = True      # a scored round resets the ball after reward.goal_reset_delay_steps
    episode_records: bool = False      # each finished episode's record in extras["episodes"] (the evaluator's)


@dataclass
class EventsCfg:
    """Reset samplers of training episodes (functions of events.py): start frame, robot state, ball, target."""

    name: str = MISSING                # the table's option name (conf/events/<name>.yaml)
    start_frame: TermCfg = MISSING
    robot_state: TermCfg = MISSING
    ball: TermCfg = MISSING
    target: TermCfg = MISSING
    episodes: EpisodeCfg = field(default_factory=EpisodeCfg)   # (a checkpoint from before the field: training's)


@dataclass
class DrCfg:
    """Paper appendix "Domain randomization" as event tables of events.py: ``reset`` terms are drawn per
    episode, ``interval`` terms on their own timers."""

    reset: Dict[str, TermCfg] = field(default_factory=dict)
    interval: Dict[str, TermCfg] = field(default_factory=dict)


@dataclass
class AblationCfg:
    """A Table-1 ablation: what it removes from the method, and the stages it applies to."""

    name: str = MISSING
    stages: List[int] = MISSING
    removes: List[Removable] = field(default_factory=list)
    groups: Dict[str, str] = field(default_factory=dict)   # term tables it selects (group -> option), checked


@dataclass
class ScriptSegmentCfg:
    until_step: int = MISSING      # the segment lasts until this episode step
    forward: float = MISSING       # m, desired anchor ahead of the anchor (its heading frame)
    lateral: float = MISSING       # m, to its left
    yaw: float = MISSING           # rad, desired heading relative to the anchor's


@dataclass
class ControllerCfg:
    """The high-level controller of the Stage-3 interface (robonaldo.task.planner)."""

    name: str = MISSING
    segments: List[ScriptSegmentCfg] = field(default_factory=list)   # scripted
    trigger_step: int = -1                                            # scripted: the episode step of the kick trigger


@dataclass
class RnnCfg:
    """rsl-rl's recurrent model: ``num_layers`` x ``hidden_dim`` cells before the MLP (PAiD: LSTM 2 x 128)."""

    type: str = MISSING                # lstm | gru
    hidden_dim: int = MISSING
    num_layers: int = MISSING


@dataclass
class PpoCfg:
    """Paper appendix "PPO (RSL-RL)"."""

    clip_param: float = MISSING
    entropy_coef: float = MISSING
    value_loss_coef: float = MISSING
    use_clipped_value_loss: bool = MISSING
    num_learning_epochs: int = MISSING
    num_mini_batches: int = MISSING
    num_steps_per_env: int = MISSING
    learning_rate: float = MISSING
    schedule: str = MISSING
    desired_kl: float = MISSING
    gamma: float = MISSING
    lam: float = MISSING
    max_grad_norm: float = MISSING
    actor_hidden_dims: List[int] = MISSING
    critic_hidden_dims: List[int] = MISSING
    activation: str = MISSING
    obs_normalization: bool = MISSING
    init_noise_std: float = MISSING
    init_from_noise_std: Optional[float] = None   # the std a run from its parent starts at (null: the parent's)
    rnn: Optional[RnnCfg] = None    # a recurrent actor-critic (rsl-rl RNNModel) in front of the MLPs


@dataclass
class AmpCfg:
    """Adversarial motion priors (Peng et al. 2021, baselines.md section 4): an LSGAN discriminator on state
    transitions (Phi(s), Phi(s')) of the reference vs the policy, gradient penalty on reference samples, style
    reward max(0, 1 - 0.25 (D - 1)^2), r = task_weight r_task + style_weight r_S. Phi is the ``amp`` observation
    group (``observation.amp``)."""

    task_weight: float = MISSING       # w_G
    style_weight: float = MISSING      # w_S
    grad_penalty: float = MISSING      # w_gp
    hidden_dims: List[int] = MISSING   # discriminator MLP (ReLU)
    learning_rate: float = MISSING     # its own Adam
    weight_decay: float = MISSING
    replay_size: int = MISSING         # policy transitions kept for the discriminator
    obs_normalization: bool = MISSING  # running mean/std on Phi


@dataclass
class MethodCfg:
    """The learner of a Table-1 row (conf/method/): RoboNaldo, or a baseline on the same environment."""

    name: str = MISSING
    use_reference: bool = MISSING      # false: no reference cue observed and no motion-tracking reward
    # "stage": the curriculum's group weights, sigma_alpha, reward_scales and proximity relaxation (RoboNaldo);
    # "table": every term at its table weight and sigma (a baseline's own absolute weights)
    reward_weights: RewardWeights = RewardWeights.stage
    removes: List[Removable] = field(default_factory=list)       # what of RoboNaldo's Stage-3 interface it lacks
    groups: Dict[str, str] = field(default_factory=dict)   # term tables it selects (group -> option), checked
    ppo: PpoCfg = field(default_factory=PpoCfg)
    amp: Optional[AmpCfg] = None


@dataclass
class RegimeCfg:
    """Paper section "Setup and metrics": the evaluation episodes' samplers replace ``events``' of training."""

    name: str = MISSING
    events: Dict[str, TermCfg] = field(default_factory=dict)
    episodes: EpisodeCfg = MISSING


@dataclass
class WarpSimCfg:
    """MuJoCo Warp's buffers and graphs (conf/sim/warp.yaml)."""

    nconmax: Optional[int] = None      # contacts per world (None: sized from the scene)
    njmax: Optional[int] = None        # constraint rows per world (None: sized from the scene)
    cuda_graph: bool = True            # the step as a CUDA graph on cuda (eager on Warp's cpu device)
    overflow_check_steps: int = 100    # control steps between buffer-overflow checks


@dataclass
class SimCfg:
    backend: str = MISSING
    timestep: float = MISSING
    decimation: int = MISSING
    nthread: int = MISSING
    torch_threads: int = MISSING
    integrator: str = MISSING
    cone: str = MISSING
    solver: str = MISSING
    iterations: int = MISSING
    ls_iterations: int = MISSING
    tolerance: float = MISSING
    ls_tolerance: float = MISSING
    warp: Optional[WarpSimCfg] = None  # sim.backend=warp only


@dataclass
class MotionCfg:
    name: str = MISSING
    file: Optional[str] = None
    sampling: str = MISSING
    after_last_frame: str = MISSING
    adaptive_kernel_size: int = MISSING
    adaptive_lambda: float = MISSING
    adaptive_uniform_ratio: float = MISSING
    adaptive_alpha: float = MISSING


@dataclass
class RobotCfg:
    name: str = MISSING
    natural_frequency_hz: float = MISSING
    damping_ratio: float = MISSING
    action_scale_factor: float = MISSING
    soft_joint_limit_factor: float = MISSING
    init_height: float = MISSING
    default_joint_pos: Dict[str, float] = field(default_factory=dict)
    root_body: str = MISSING
    anchor_body: str = MISSING
    tracked_bodies: List[str] = field(default_factory=list)
    ee_bodies: List[str] = field(default_factory=list)
    feet_bodies: List[str] = field(default_factory=list)
    hand_bodies: List[str] = field(default_factory=list)
    feet_sites: List[str] = field(default_factory=list)
    imu_site: str = MISSING
    kick_foot: str = MISSING
    support_foot: str = MISSING


@dataclass
class SceneCfg:
    ball_radius: float = MISSING
    ball_mass: float = MISSING
    ball_solref: List[float] = MISSING
    ball_solimp: List[float] = MISSING
    ball_priority: int = MISSING
    ball_friction: List[float] = MISSING
    ball_nominal: List[float] = MISSING
    floor_friction: float = MISSING
    goal_plane_x: float = MISSING
    target_area: List[float] = MISSING


@dataclass
class EnvCfg:
    num_envs: int = MISSING
    paper_num_envs: int = MISSING      # the paper's parallel environments (appendix "Simulation"), for its scale
    mib_per_world: float = MISSING     # resident memory per world (robonaldo bench bench.memory=true), checked at start
    episode_length_s: float = MISSING
    max_qvel: float = MISSING          # a simulation instability: |qvel| above this (or non-finite) resets the world


@dataclass
class TrainCfg:
    """``robonaldo train`` (conf/train/: ``default`` is the paper's scale, ``quick`` a bounded CPU run)."""

    max_iterations: int = MISSING     # PPO iterations of a stage (a resumed run counts from its checkpoint)
    save_interval: int = MISSING      # iterations between checkpoints (and one at the end)
    experiment: str = MISSING         # project name of the logger; runs of another name are never chained
    runs_root: str = MISSING          # where training runs live; a run's id is its dir relative to it
    models_root: str = MISSING        # shipped checkpoints (``checkpoint=models:NAME``; ``robonaldo models``)
    paper_iterations: int = MISSING   # the paper's iterations per stage (its scale, which rows trained below it cite)
    paper_steps_per_env: int = MISSING  # the paper's environment steps per rollout (its scale, with the above)
    update_threads: int = MISSING     # torch threads of the PPO update and inference on the CPU (0: auto, robonaldo.core.threads)
    dist_backend: str = MISSING       # torch.distributed backend under torchrun: auto (nccl on cuda, gloo on cpu)


@dataclass
class ScaleCfg:
    """How many worlds a run trains (conf/scale/: ``cpu`` 64, ``paper`` the paper's 4096); in each run's lineage."""

    name: str = MISSING


@dataclass
class EvalCfg:
    """Paper section "Setup and metrics"."""

    episodes: int = MISSING
    seed_offset: int = MISSING        # evaluation seeds are seed + offset: disjoint from training seeds
    success_thresholds: List[float] = MISSING
    weak_shot_speed: float = MISSING  # m/s: a contact whose peak ball speed stays below is a "weak shot"
    direction_delay_steps: int = MISSING  # PAiD measures the ball direction this many control steps after contact
    fall_terminations: Dict[str, TermCfg] = field(default_factory=dict)  # the terminations of experiment.alive=fall
    terminations: EvalTerminations = MISSING  # experiment.alive=terminations: the checkpoint's or conf/'s


@dataclass
class PlayCfg:
    """``robonaldo play`` (not from the paper)."""

    video: Optional[str] = MISSING     # .mp4 (the video extra) or .gif; null: no video
    viewer: bool = MISSING             # MuJoCo's passive viewer (needs a display)
    episodes: int = MISSING
    size: List[int] = MISSING          # frame height, width (pixels)
    camera: List[float] = MISSING      # azimuth (deg, from +x), elevation (deg), distance (m)
    trail_steps: int = MISSING         # control steps of ball trail
    trail_radius: float = MISSING      # m
    strip: Optional[str] = MISSING     # .png: frames of the first episode side by side; null: none
    strip_steps: List[int] = MISSING   # its control steps; empty: strip_count evenly spaced over the episode
    strip_count: int = MISSING
    strip_from: str = MISSING          # start: strip_steps count from the episode's start; contact: its first contact
    worlds: int = MISSING              # episodes run side by side, one per world (batch b reset with seed + b)
    where: List[str] = MISSING         # show only episodes where these hold (alive, contact, success_*); []: all
    max_tries: int = MISSING           # with where: give up after this many episodes


@dataclass
class ChainStepCfg:
    """One trained stage of a lineage, from the root: what the run was trained as."""

    stage: int = MISSING
    method: str = MISSING
    ablation: str = MISSING
    budget: int = 1        # train.max_iterations x budget: a one-step baseline gets the stages' budget it replaces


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
    nominal: bool = False                 # the paper's nominal policy of its regime (bold in Table 1)
    alive: AliveRule = MISSING            # the rule that ends an eval episode as not alive (AliveRule)
    # the high-level controller (conf/controller) a planner-driven result must be evaluated with to enter the row;
    # null: the row's policy has no planner
    controller: Optional[str] = None


@dataclass
class BenchCfg:
    num_envs: int = MISSING
    steps: int = MISSING              # control steps per measurement
    repeats: int = MISSING            # measurements; the median is reported
    busy: bool = MISSING              # repeat the layer rows with another process spinning on one core
    contend: int = MISSING            # contended row: K = 1..contend processes stepping the env beside (0: none)
    scaling: bool = MISSING           # env_step over scaling_worlds x rollout threads x torch threads
    scaling_worlds: List[int] = MISSING
    scaling_threads: List[int] = MISSING
    memory: bool = MISSING            # resident memory per world (two fresh processes)


@dataclass
class ReportCfg:
    """``robonaldo report`` settings (not from the paper unless noted)."""

    launch_speed: float = MISSING            # m/s: a real-world-style "valid launch" needs this post-contact speed
    heatmap_bins: List[int] = MISSING        # goal-plane bins along y and z
    heatmap_rows: List[str] = MISSING        # Table-1 rows of the appendix heatmap figure, top to bottom
    related_work: Dict[str, List[bool]] = MISSING  # paper Table "Comparison ..." rows
    related_concurrent: List[str] = MISSING        # rows marked as concurrent work (dagger)
    related_ours: str = MISSING                    # the row in bold
    paper_motion: str = MISSING                    # the reference motion the paper's rows were trained on
    # paper Table "Perception modules": module -> [range, latency (ms), fast ball, onboard]
    perception_modules: Dict[str, List[Any]] = MISSING


@dataclass
class PerceptionCfg:
    """Simulated ball and target perception (paper appendix "Deployment Details", Perception)."""

    enabled: bool = MISSING            # false: the true ball and target every control step, as in training
    rate_hz: float = MISSING           # measurement rate (paper: ~10 Hz point clouds)
    noise_m: float = MISSING           # std of a ball measurement per axis (m)
    dropout: float = MISSING           # probability that a measurement is lost
    stale_s: float = MISSING           # an estimate without a measurement for longer is flagged invalid (s)
    target_noise_m: float = MISSING    # std of a target (AprilTag) measurement per axis (m)


@dataclass
class KalmanCfg:
    """The constant-velocity Kalman filter of the ball (official deploy fuser, official-robonaldo-code.md s. 10)."""

    process_pos: float = MISSING       # Q position diagonal (m^2 per s of prediction)
    process_vel: float = MISSING       # Q velocity diagonal ((m/s)^2 per s)
    measurement: float = MISSING       # R diagonal (m^2)
    initial: float = MISSING           # P0 diagonal
    gate_m: float = MISSING            # innovation beyond this re-initialises the filter (m)
    dt_min: float = MISSING            # prediction step clip (s)
    dt_max: float = MISSING


@dataclass
class FsmCfg:
    """The on-robot finite-state machine: stand, policy, damping (paper appendix "Initialization and control loop")."""

    stand_s: float = MISSING           # time in stand before the policy starts (the operator's start button) (s)
    stand_ramp_s: float = MISSING      # stand blends the measured pose into the default pose over this time (s)
    stand_gain_scale: float = MISSING  # stand's PD gains: the policy's (the file's) times this
    damping_kd: float = MISSING        # joint damping of the damping (passive) state (N m s/rad)
    damping_tilt_deg: float = MISSING  # tilt of the pelvis beyond which damping is entered (the safety button)


@dataclass
class MovingGateCfg:
    """Moving ball with a reference-clock policy: the clock holds ``hold_frame`` until the filtered ball is
    predicted at the strike spot within ``lead_s`` (closer than ``radius_m``), then jumps to the frame ``lead_s``
    before the strike (the official deploy's ball gate, official-robonaldo-code.md s. 10)."""

    hold_frame: int = MISSING
    lead_s: float = MISSING
    radius_m: float = MISSING


@dataclass
class TrialsCfg:
    """The hardware protocol in simulation (paper Sec. "Experimental Results", Table "Real-world shooting results")."""

    seed: int = MISSING
    per_target: int = MISSING          # free-kick trials per target
    targets_y: Dict[str, float] = MISSING   # target y (m, world; +y is the robot's left) per side
    kick_distance_m: float = MISSING   # ball to target plane along x (paper: free kicks from 3 m)
    target_z: float = MISSING          # target height (m): the paper's low targets
    ball_jitter_m: float = MISSING     # free-kick ball placed within +-this of the strike spot (by hand)
    moving: int = MISSING              # moving-ball trials
    pass_distance_m: float = MISSING   # the pass starts this far from the strike spot (m)
    pass_speed_mps: List[float] = MISSING   # pass speed range [lo, hi] (m/s)
    pass_angle_deg: float = MISSING    # pass direction within +-this of straight at the robot
    moving_target_y: List[float] = MISSING  # moving-ball targets: y uniform in this range (paper: random)
    duration_s: float = MISSING        # policy-state time per trial (s)
    fall_height_m: float = MISSING     # alive: the pelvis stays above this height (m)
    video_trial: int = MISSING         # which trial (row of the CSV) is rendered


@dataclass
class DeployCfg:
    """``robonaldo export`` / ``sim2sim`` (paper appendix "Deployment Details"; where it is silent, the official
    deploy stack's values, official-robonaldo-code.md section 10)."""

    control_hz: float = MISSING        # paper: 50 Hz
    warmup_steps: int = MISSING        # paper: 10-step linear warm-up into the first policy output
    zero_fill_history: bool = MISSING  # paper: history zero-filled on entry (training repeats the first sample)
    odometry: bool = MISSING           # the base position estimate: the simulated odometry, or held at entry
    joint_order: Optional[str] = MISSING    # sim2sim: the order the ONNX file must have (null: what it says)
    per_joint_terms: List[str] = MISSING    # observation terms in joint order (permuted for the isaaclab order)
    parity_steps: int = MISSING        # export: control steps of recorded observations for the parity check
    parity_tolerance: float = MISSING  # export: max |onnxruntime - torch| allowed
    perception: PerceptionCfg = field(default_factory=PerceptionCfg)
    kalman: KalmanCfg = field(default_factory=KalmanCfg)
    fsm: FsmCfg = field(default_factory=FsmCfg)
    moving_gate: MovingGateCfg = field(default_factory=MovingGateCfg)
    trials: TrialsCfg = field(default_factory=TrialsCfg)


@dataclass
class Config:
    seed: int = MISSING
    device: str = MISSING
    checkpoint: Optional[str] = MISSING     # eval: a checkpoint path or a run id; train resume: the one to continue
    resume: bool = MISSING
    init_from: Optional[str] = MISSING      # train: the parent, a checkpoint path or a run id (its newest checkpoint)
    logger: LoggerKind = MISSING
    env: EnvCfg = field(default_factory=EnvCfg)
    observation: ObservationCfg = field(default_factory=ObservationCfg)
    termination: Dict[str, TermCfg] = field(default_factory=dict)
    events: EventsCfg = field(default_factory=EventsCfg)
    train: TrainCfg = field(default_factory=TrainCfg)
    scale: ScaleCfg = field(default_factory=ScaleCfg)
    eval: EvalCfg = field(default_factory=EvalCfg)
    bench: BenchCfg = field(default_factory=BenchCfg)
    stage: StageCfg = field(default_factory=StageCfg)
    reward: RewardCfg = field(default_factory=RewardCfg)
    dr: DrCfg = field(default_factory=DrCfg)
    ablation: AblationCfg = field(default_factory=AblationCfg)
    controller: ControllerCfg = field(default_factory=ControllerCfg)
    method: MethodCfg = field(default_factory=MethodCfg)
    regime: RegimeCfg = field(default_factory=RegimeCfg)
    sim: SimCfg = field(default_factory=SimCfg)
    motion: MotionCfg = field(default_factory=MotionCfg)
    robot: RobotCfg = field(default_factory=RobotCfg)
    scene: SceneCfg = field(default_factory=SceneCfg)
    experiment: ExperimentCfg = field(default_factory=ExperimentCfg)
    report: ReportCfg = field(default_factory=ReportCfg)
    play: PlayCfg = field(default_factory=PlayCfg)
    deploy: DeployCfg = field(default_factory=DeployCfg)


def register() -> None:
    ConfigStore.instance().store(name="base_config", node=Config)


register()


class UnknownConfigKeyError(KeyError):
    pass


def check_known_keys(cfg: DictConfig, schema: type = Config, path: str = "") -> None:
    """Reject keys that are not fields of the schema (``+new_key=...`` additions)."""
    if not dataclasses.is_dataclass(schema):
        return
    if cfg._is_none():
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
        t = _unwrap_optional(hints.get(name))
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


def _unwrap_optional(t: Any) -> Any:
    import typing

    if typing.get_origin(t) is typing.Union:
        args = [a for a in typing.get_args(t) if a is not type(None)]
        return args[0] if len(args) == 1 else t
    return t


def _dict_value_type(t: Any) -> Optional[type]:
    import typing

    if typing.get_origin(t) in (dict, Dict):
        vt = _unwrap_optional(typing.get_args(t)[1])
        return vt if dataclasses.is_dataclass(vt) else None
    return None


# Valid ranges of the numeric settings a user is likely to override: (low, high, low is exclusive); None is open.
# Every float of the schema must also be finite (checked for all of them, ``value_problems``).
RANGES = {"env.num_envs": (1, None, False), "env.episode_length_s": (0, None, True), "env.max_qvel": (0, None, True),
          "eval.episodes": (1, None, False), "eval.direction_delay_steps": (0, None, False),
          "sim.timestep": (0, None, True), "sim.decimation": (1, None, False), "sim.nthread": (0, None, False),
          "sim.torch_threads": (0, None, False), "sim.iterations": (1, None, False),
          "sim.ls_iterations": (0, None, False), "train.max_iterations": (0, None, False),
          "train.save_interval": (1, None, False), "train.update_threads": (0, None, False),
          "method.ppo.num_steps_per_env": (1, None, False), "method.ppo.num_learning_epochs": (1, None, False),
          "method.ppo.num_mini_batches": (1, None, False), "method.ppo.learning_rate": (0, None, True),
          "method.ppo.desired_kl": (0, None, True), "method.ppo.gamma": (0, 1, False), "method.ppo.lam": (0, 1, False),
          "method.ppo.clip_param": (0, None, True), "method.ppo.init_noise_std": (0, None, True),
          "method.ppo.init_from_noise_std": (0, None, True),
          "bench.num_envs": (1, None, False), "bench.steps": (1, None, False), "bench.repeats": (1, None, False),
          "bench.contend": (0, None, False), "play.episodes": (1, None, False), "seed": (0, None, False)}


def _fields(obj, path: str = ""):
    """(dotted path, value) of every leaf of a config dataclass (dict values of Dict fields included)."""
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from _fields(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _fields(v, f"{path}.{k}")
    else:
        yield path, obj


def value_problems(cfg: "Config") -> list[str]:
    """Each setting outside its valid range (``RANGES``), each non-finite float, and a world count whose memory
    (``env.mib_per_world``) exceeds what this machine has available: one line each, naming key and range."""
    import math

    out = []
    for key, value in _fields(cfg):
        if isinstance(value, float) and not math.isfinite(value):
            out.append(f"{key}={value}: must be a finite number")
        if key in RANGES and isinstance(value, (int, float)) and not isinstance(value, bool):
            low, high, open_low = RANGES[key]
            if (low is not None and (value <= low if open_low else value < low)) or (high is not None and value > high):
                rng = (f"> {low}" if open_low else f">= {low}") + (f" and <= {high}" if high is not None else "")
                out.append(f"{key}={value}: must be {rng}")
    need = cfg.env.num_envs * cfg.env.mib_per_world / 1024
    free = _available_gib()
    if free is not None and need > free:
        out.append(f"env.num_envs={cfg.env.num_envs}: needs about {need:.1f} GiB ({cfg.env.mib_per_world} MiB per "
                   f"world), this machine has {free:.1f} GiB available; use fewer worlds")
    return out


def _available_gib() -> Optional[float]:
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) / 2**20
    except OSError:
        pass
    return None


def to_object(cfg: DictConfig) -> Config:
    """Validate (unknown keys, missing values) and convert to the typed ``Config``."""
    check_known_keys(cfg)
    plain = OmegaConf.masked_copy(cfg, [k for k in cfg.keys() if k != "hydra"]) if "hydra" in cfg else cfg
    return OmegaConf.to_object(plain)  # type: ignore[return-value]


def packaged_group(group: str, option: str, schema: type):
    """One packaged group file (conf/<group>/<option>.yaml) validated against its schema, without composing the
    whole config: for library code that needs, say, the robot, and takes no overrides."""
    from importlib import resources

    text = resources.files("robonaldo.conf").joinpath(group, f"{option}.yaml").read_text()
    node = OmegaConf.merge(OmegaConf.structured(schema), OmegaConf.create(text))
    check_known_keys(node, schema, group)
    return OmegaConf.to_object(node)


def default_robot() -> "RobotCfg":
    """The packaged robot (conf/robot/g1.yaml)."""
    return packaged_group("robot", "g1", RobotCfg)


def default_scene() -> "SceneCfg":
    """The packaged scene (conf/scene/soccer.yaml)."""
    return packaged_group("scene", "soccer", SceneCfg)


def override_value_problem(key: str, value: str, schema: type = None) -> Optional[str]:
    """Why ``value`` cannot be the value of the int, float, bool or enum (or list of enum) setting ``key``, in one
    line; None if it can (or the key is not such a setting, or the value is a sweep, an interpolation or null)."""
    t = schema or Config
    import typing

    for part in key.split("."):
        if typing.get_origin(t) in (dict, Dict):   # a table (of terms, joints): the part is an entry's name
            t = _unwrap_optional(typing.get_args(t)[1])
            continue
        if not dataclasses.is_dataclass(t):
            return None
        hints = _resolved_hints(t)
        if part not in hints:
            return None
        t = _unwrap_optional(hints[part])
    v = value.strip()
    enum = t if isinstance(t, type) and issubclass(t, Enum) else None
    if typing.get_origin(t) in (list, List) and isinstance(typing.get_args(t)[0], type) and \
            issubclass(typing.get_args(t)[0], Enum):
        enum = typing.get_args(t)[0]
    if enum is not None and v and v[0] not in "${" and v.lower() not in ("null", "none"):
        given = [x.strip().strip("'\"") for x in v.strip("[]").split(",") if x.strip()]
        valid = [m.value for m in enum]
        bad = [x for x in given if x not in valid]
        return f"{key}={value}: {', '.join(bad)} is not one of {valid}" if bad else None
    if t not in (int, float, bool) or not v or "," in v or v[0] in "[{$'\"" or v.lower() in ("null", "none"):
        return None
    try:
        if t is bool and v.lower() not in ("true", "false"):
            raise ValueError
        if t is int:
            int(v)
        if t is float:
            float(v)
    except ValueError:
        return f"{key}={value}: {key} is {'an' if t is int else 'a'} {t.__name__}" + (
            " (true or false)" if t is bool else "")
    return None


def term_table_of(key: str, schema: type = None) -> Optional[tuple[str, str]]:
    """(the table, the term) where the dotted ``key`` goes into a term of a term table (a ``Dict`` of term configs:
    ``termination.anchor_drift.params.threshold`` -> ``("termination", "anchor_drift")``); None elsewhere."""
    t, done = (Config if schema is None else schema), []
    parts = key.split(".")
    for i, part in enumerate(parts):
        if not dataclasses.is_dataclass(t) or part not in {f.name for f in dataclasses.fields(t)}:
            return None
        t = _unwrap_optional(_resolved_hints(t).get(part))
        done.append(part)
        if _dict_value_type(t) is not None:
            return (".".join(done), parts[i + 1]) if i + 1 < len(parts) else None
    return None


def override_key_problem(key: str, schema: type = None) -> Optional[str]:
    """Why ``key`` (a dotted override path) names no config key, with the closest valid keys; None if it does.
    Below a Dict-typed field any key is allowed."""
    import difflib

    schema = Config if schema is None else schema
    t, done = schema, []
    for part in key.split("."):
        if not dataclasses.is_dataclass(t):
            return None  # a Dict or a leaf: the rest is the value's business (validated after composition)
        fields = [f.name for f in dataclasses.fields(t)]
        if part not in fields:
            where = ".".join(done) or "the config"
            close = difflib.get_close_matches(part, fields, n=3, cutoff=0.6)
            hint = f"did you mean {' or '.join(repr('.'.join([*done, c])) for c in close)}? " if close else ""
            return f"{key!r}: {where} has no key {part!r}; {hint}valid keys of {where}: {', '.join(sorted(fields))}"
        t = _unwrap_optional(_resolved_hints(t).get(part))
        done.append(part)
    return None
