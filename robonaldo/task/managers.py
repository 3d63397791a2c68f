"""Term tables: turn the tables of conf/ (observation, reward, termination, events, dr) into bound term
functions, and evaluate them in a fixed order (in the spirit of mjlab's managers).

A table row names a function of the concept's module (``robonaldo.task.rewards``, ``observations``,
``terminations``, ``events``) by its key or ``fn``, with keyword ``params``. Unknown functions and parameters
that the function does not take fail when the environment is built, naming what is valid.
"""

from __future__ import annotations

import inspect
import json
from dataclasses import dataclass, field
from types import ModuleType
from typing import TYPE_CHECKING, Any, Callable

import torch

from robonaldo.core.config import RewardWeights
from robonaldo.task import events, observations, rewards, terminations
from robonaldo.task.modes import planner_active
from robonaldo.sim.physics import may_be_set

if TYPE_CHECKING:
    from robonaldo.core.config import Config, ObservationCfg
    from robonaldo.task.context import TaskContext


class TermTableError(ValueError):
    pass


def term_functions(module: ModuleType) -> dict[str, Callable]:
    """The public functions a module defines: the terms a table may name."""
    return {n: f for n, f in vars(module).items()
            if inspect.isfunction(f) and f.__module__ == module.__name__ and not n.startswith("_")}


def bind(module: ModuleType, table: str, key: str, fn_name: str | None, params: dict, leading: int,
         consumed: tuple[str, ...] = ()) -> Callable:
    """The function ``fn_name`` (default ``key``) of ``module`` with ``params`` bound; ``leading`` positional
    arguments (env, ...) stay free. Fails naming the valid functions or parameters."""
    name = fn_name or key
    fns = term_functions(module)
    if name not in fns:
        raise TermTableError(f"{table}.{key}: {module.__name__} has no term {name!r}; valid terms: {sorted(fns)}")
    fn = fns[name]
    sig = list(inspect.signature(fn).parameters.values())[leading:]
    expected = {p.name for p in sig}
    required = {p.name for p in sig if p.default is inspect.Parameter.empty}
    given = {k for k in params if k not in consumed}
    if given - expected or required - given:
        raise TermTableError(f"{table}.{key} ({module.__name__}.{name}): params {sorted(given)} do not fit; "
                             f"it takes {sorted(expected)} (required {sorted(required)})")
    kwargs = {k: v for k, v in params.items() if k not in consumed}
    if not kwargs:
        return fn

    def bound(*args):
        return fn(*args, **kwargs)

    bound.__name__ = name
    return bound


# -- rewards -----------------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RewardTerm:
    name: str
    group: str
    fn: Callable
    weight: float                       # effective: group weight, stage scale and dt applied
    params: dict = field(default_factory=dict)


def present_terms(table: dict) -> dict:
    """The rows of a term table, without those a variant table removed (``<term>: null``)."""
    return {k: t for k, t in table.items() if t is not None}


def group_weights(cfg: "Config") -> tuple[dict[str, float], float]:
    """The group weights and sigma divisor: the stage's w_<group> and sigma_alpha (RoboNaldo's curriculum), or 1
    for a method with its own absolute weights (``method.reward_weights=table``). A method without a reference
    (``method.use_reference=false``) has no motion-tracking reward; the locomotion group tracks the Stage-3
    command, so it is off without the planner interface."""
    stage = cfg.stage
    if cfg.method.reward_weights == RewardWeights.table:
        weights, alpha = {"motion": 1.0, "task": 1.0, "reg": 1.0, "loco": 1.0}, 1.0
    else:
        weights = {"motion": stage.w_motion, "task": stage.w_task, "reg": stage.w_reg, "loco": stage.w_loco}
        alpha = stage.sigma_alpha
    if not cfg.method.use_reference:
        weights["motion"] = 0.0
    if not planner_active(cfg):
        weights["loco"] = 0.0
    return weights, alpha


def effective_reward_terms(cfg: "Config", dt: float) -> list[RewardTerm]:
    """The active reward terms with their effective weights (Table "Three-stage curriculum"):
    weight x the group weight (except ``always_active`` terms) x stage.reward_scales[name] (x dt); kernel sigmas
    divided by the sigma divisor (Table "Reward terms": sigma = sigma_0 / alpha); see ``group_weights``. A term
    with ``stages`` is active in those stages only; zero-weight terms drop out."""
    stage, rcfg = cfg.stage, cfg.reward
    scale = dt if rcfg.scale_by_dt else 1.0
    group_w, alpha = group_weights(cfg)
    scales = stage.reward_scales if cfg.method.reward_weights == RewardWeights.stage else {}
    known = {n for g in group_w for n in present_terms(getattr(rcfg, g))}
    unknown = sorted(set(scales) - known)
    if unknown:
        raise TermTableError(f"stage.reward_scales names {unknown}, which are not reward terms; valid: {sorted(known)}")
    terms = []
    for group, gw in group_w.items():
        for name, t in present_terms(getattr(rcfg, group)).items():
            w = t.weight * (1.0 if t.always_active else gw) * scales.get(name, 1.0)
            if t.stages is not None and stage.id not in t.stages:
                w = 0.0
            params = dict(t.params)
            if t.sigma is not None:
                params["sigma"] = t.sigma / alpha
            fn = bind(rewards, f"reward.{group}", name, t.fn, params, leading=1)
            if w != 0.0:
                terms.append(RewardTerm(name, group, fn, w * scale, params))
    return terms


class RewardManager:
    """Evaluates the active terms as one [terms, N] batch: one NaN guard, one weighted sum. In Stage 3 the motion
    rows are multiplied by the proximity relaxation g_i(d_ball) (Eq. prox_relax) and, in locomotion mode, by
    w_motion_loco / w_motion."""

    def __init__(self, cfg: "Config", dt: float, num_envs: int, device: torch.device):
        self.terms = effective_reward_terms(cfg, dt)
        self.scale_by_dt, self.dt = cfg.reward.scale_by_dt, dt
        self.weights = torch.tensor([t.weight for t in self.terms], dtype=torch.float32, device=device)
        self.sums = torch.zeros(len(self.terms), num_envs, device=device)
        self.episode_sums = {t.name: self.sums[i] for i, t in enumerate(self.terms)}   # views, per term
        st = cfg.stage
        motion = [t.group == "motion" for t in self.terms]
        self.motion_rows = torch.tensor(motion, dtype=torch.bool, device=device)[:, None]
        curriculum = cfg.method.reward_weights == RewardWeights.stage   # RoboNaldo's shaping; a baseline's: its own
        self.relax = st.proximity_relaxation if curriculum and st.proximity_relaxation is not None and \
            st.proximity_relaxation.enabled else None
        if self.relax is not None:
            motion_terms = present_terms(cfg.reward.motion)
            unknown = sorted(set(self.relax.mu) - set(motion_terms))
            if unknown:
                raise TermTableError(f"stage.proximity_relaxation.mu names {unknown}; valid: {sorted(motion_terms)}")
            self.mu = torch.tensor([self.relax.mu.get(t.name, 1.0) if m else 1.0 for t, m in zip(self.terms, motion)],
                                   dtype=torch.float32, device=device)[:, None]
        w_loco = st.w_motion_loco
        self.loco_factor = w_loco / st.w_motion if curriculum and planner_active(cfg) and w_loco is not None else None
        self.mode = "the stage's group weights" if curriculum else f"method {cfg.method.name}'s table weights"

    def compute(self, env: "TaskContext") -> torch.Tensor:
        if not self.terms:
            return torch.zeros(env.num_envs, device=env.device)
        values = torch.stack([t.fn(env).float() for t in self.terms])
        values = torch.nan_to_num(values, nan=0.0, posinf=0.0, neginf=0.0) * self.weights[:, None]
        if self.relax is not None:
            values = values * rewards.proximity_relaxation(rewards.kick_ankle_ball_distance(env)[None], self.mu,
                                                           self.relax.d_near, self.relax.d_far)
        if self.loco_factor is not None:
            values = torch.where(self.motion_rows & env.modes.locomoting[None], values * self.loco_factor, values)
        self.sums += values
        return values.sum(0)

    def reset(self, ids: torch.Tensor) -> None:
        self.sums[:, ids] = 0.0

    def table(self) -> str:
        dt = f" (x dt={self.dt:.3g})" if self.scale_by_dt else ""
        lines = [f"# weights: {self.mode}", f"{'term':<32}{'group':<8}{'weight' + dt:>22}  params"]
        for t in self.terms:
            lines.append(f"{t.name:<32}{t.group:<8}{t.weight:>22.6g}  {json.dumps(t.params)}")
        return "\n".join(lines)


# -- observations ------------------------------------------------------------------------------------------------------

@dataclass
class ObservationTerm:
    name: str
    fn: Callable
    history: bool
    noise: float | None
    dim: int = 0


def layout(terms: list[ObservationTerm], history: int) -> dict[str, slice]:
    """Name -> slice of the concatenated vector."""
    out, i = {}, 0
    for t in terms:
        n = t.dim * (history if t.history else 1)
        out[t.name] = slice(i, i + n)
        i += n
    return out


class ObservationManager:
    """The actor (noisy) and critic (clean) vectors of conf/observation. History terms keep ``history``
    samples, oldest first; after a reset a world's history is filled with its first sample. Actor noise is
    drawn once per sample, so a history keeps the noisy samples the policy saw. All history terms share one ring
    buffer [clean/noisy, N, history, D]; each vector is then one concatenation and one precomputed gather (a
    permutation into the table's layout, one per ring position)."""

    def __init__(self, env: "TaskContext", cfg: "ObservationCfg"):
        self.env, self.h = env, cfg.history
        def make(table: str, rows: dict) -> list[ObservationTerm]:
            return [ObservationTerm(k, bind(observations, table, k, t.fn, t.params, leading=1), t.history, t.noise)
                    for k, t in present_terms(rows).items()]

        self.actor = make("observation.actor", cfg.actor)
        self.critic_extra = make("observation.critic_extra", cfg.critic_extra)
        for t in self.actor + self.critic_extra:
            t.dim = int(t.fn(env).shape[-1])
        self.actor_layout = layout(self.actor, self.h)
        self.critic_layout = layout(self.actor + self.critic_extra, self.h)
        dims = (max(s.stop for s in self.actor_layout.values()), max(s.stop for s in self.critic_layout.values()))
        if dims != (cfg.actor_dim, cfg.critic_dim):
            raise TermTableError(f"observation tables give actor/critic sizes {dims}, but observation.actor_dim/"
                                 f"critic_dim say {(cfg.actor_dim, cfg.critic_dim)}; fix the table or the sizes")
        n, dev = env.num_envs, env.device
        self.hist = [t for t in self.actor if t.history]
        self.now = [t for t in self.actor if not t.history]
        cols = lambda terms: {t.name: o for t, o in zip(terms, _offsets(terms))}  # noqa: E731
        hist_col, now_col, extra_col = cols(self.hist), cols(self.now), cols(self.critic_extra)
        self.col = sum(t.dim for t in self.hist)
        now_dim = sum(t.dim for t in self.now)
        bound = lambda terms: torch.tensor([t.noise or 0.0 for t in terms for _ in range(t.dim)],  # noqa: E731
                                           dtype=torch.float32, device=dev)
        self.hist_noise, self.now_noise = bound(self.hist), bound(self.now)
        self.now_noisy = any(t.noise for t in self.now)
        self.buf = torch.zeros(2, n, self.h, self.col, device=dev)   # [clean, noisy]
        self.head = self.h - 1                                       # ring slot of the newest sample

        def gather(terms: list[ObservationTerm], head: int) -> torch.Tensor:
            """Columns of [now terms | ring buffer flattened | critic extras] in the table's order."""
            idx = []
            for t in terms:
                if t.history:
                    for age in range(self.h):   # oldest first: the slot after the newest is the oldest
                        slot = (head + 1 + age) % self.h
                        idx.append(now_dim + slot * self.col + hist_col[t.name] + torch.arange(t.dim))
                elif t.name in now_col:
                    idx.append(now_col[t.name] + torch.arange(t.dim))
                else:
                    idx.append(now_dim + self.h * self.col + extra_col[t.name] + torch.arange(t.dim))
            return torch.cat(idx).to(dev)

        self.actor_index = [gather(self.actor, h) for h in range(self.h)]
        self.critic_index = [gather(self.actor + self.critic_extra, h) for h in range(self.h)]

    def _noise(self, shape, bound) -> torch.Tensor:
        return (self.env.random.rand(shape) * 2 - 1) * bound

    def push(self, reset_ids: torch.Tensor | None = None) -> None:
        """Append the current sample; worlds ``reset_ids`` have their whole history filled with it."""
        if not self.hist:
            return
        x = torch.cat([t.fn(self.env) for t in self.hist], dim=-1)
        new = torch.stack([x, x + self._noise(x.shape, self.hist_noise)])
        self.head = (self.head + 1) % self.h
        self.buf[:, :, self.head] = new
        if reset_ids is not None and reset_ids.numel():
            self.buf[:, reset_ids] = new[:, reset_ids, None]

    def compute(self) -> tuple[torch.Tensor, torch.Tensor]:
        n = self.env.num_envs
        now = [t.fn(self.env) for t in self.now]
        clean = torch.cat(now, dim=-1) if now else self.buf.new_zeros(n, 0)
        noisy = clean + self._noise(clean.shape, self.now_noise) if self.now_noisy else clean
        extra = [t.fn(self.env) for t in self.critic_extra]
        hist = self.buf.flatten(2)
        actor = torch.cat([noisy, hist[1]], dim=-1).index_select(1, self.actor_index[self.head])
        critic = torch.cat([clean, hist[0], *extra], dim=-1).index_select(1, self.critic_index[self.head])
        return actor, critic


def _offsets(terms: list[ObservationTerm]) -> list[int]:
    out, o = [], 0
    for t in terms:
        out.append(o)
        o += t.dim
    return out


# -- terminations ------------------------------------------------------------------------------------------------------

class TerminationManager:
    def __init__(self, table: dict, num_envs: int, device: torch.device):
        self.terms = {k: bind(terminations, "termination", k, t.fn, t.params, leading=1) for k, t in table.items()}
        self.fired = {k: torch.zeros(num_envs, dtype=torch.bool, device=device) for k in self.terms}

    def compute(self, env: "TaskContext") -> torch.Tensor:
        out = torch.zeros(env.num_envs, dtype=torch.bool, device=env.device)
        for k, fn in self.terms.items():
            self.fired[k] = fn(env)
            out |= self.fired[k]
        return out

    def first_fired(self, ids: torch.Tensor) -> torch.Tensor:
        """[len(ids)] long: of the worlds ``ids``, the index in ``terms`` of the first term that fired this step,
        -1 where none did."""
        if not self.fired:
            return torch.full((ids.numel(),), -1, dtype=torch.long, device=ids.device)
        fired = torch.stack(list(self.fired.values()), dim=1).index_select(0, ids)
        return torch.where(fired.any(1), fired.int().argmax(1), -1)


# -- events ------------------------------------------------------------------------------------------------------------

SAMPLER_ARGS = {"start_frame": 2, "robot_state": 2, "ball": 3, "target": 2}   # leading positional arguments


class EventManager:
    """The reset samplers (conf/events, with an evaluation regime's replacing them), the per-episode
    randomizations and the interval randomizations with their timers (conf/dr)."""

    def __init__(self, env: "TaskContext", cfg: "Config", evaluation: bool):
        rows: dict[str, Any] = {k: getattr(cfg.events, k) for k in SAMPLER_ARGS}
        if evaluation:
            unknown = sorted(set(cfg.regime.events) - set(SAMPLER_ARGS))
            if unknown:
                raise TermTableError(f"regime.events names {unknown}; valid samplers: {sorted(SAMPLER_ARGS)}")
            rows.update(cfg.regime.events)
        table = "regime.events" if evaluation else "events"
        self.sampler = {k: bind(events, table, k, t.fn, t.params, leading=SAMPLER_ARGS[k]) for k, t in rows.items()}
        self.reset_terms = [bind(events, "dr.reset", k, t.fn, t.params, leading=2) for k, t in cfg.dr.reset.items()]
        self.interval_terms, self.intervals = [], []
        for k, t in cfg.dr.interval.items():
            if "interval_s" not in t.params:
                raise TermTableError(f"dr.interval.{k}: an interval term needs params.interval_s [min, max] (s)")
            self.interval_terms.append(bind(events, "dr.interval", k, t.fn, t.params, leading=2,
                                            consumed=("interval_s",)))
            self.intervals.append(tuple(t.params["interval_s"]))
        self.timers = torch.full((len(self.intervals), env.num_envs), float("inf"), device=env.device)

    def randomize(self, env: "TaskContext", ids: torch.Tensor) -> None:
        for fn in self.reset_terms:
            fn(env, ids)
        for i, (lo, hi) in enumerate(self.intervals):
            self.timers[i, ids] = events.uniform(env, (ids.numel(),), lo, hi)

    def interval(self, env: "TaskContext") -> None:
        for i, fn in enumerate(self.interval_terms):
            self.timers[i] -= env.step_dt
            due = self.timers[i] <= 0
            if may_be_set(due):
                fn(env, due)
                lo, hi = self.intervals[i]
                self.timers[i] = torch.where(due, events.uniform(env, (env.num_envs,), lo, hi, where=due), self.timers[i])
