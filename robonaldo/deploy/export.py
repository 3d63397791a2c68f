"""``robonaldo export``: a checkpoint's actor as an ONNX policy for the deploy loop (paper appendix "Deployment
Details": "The ONNX policy runs onboard at 50 Hz").

The file holds the actor with its observation normaliser, returning the deterministic (mean) action, input ``obs``
[B, 547], output ``actions`` [B, 29], opset 18 (as the official exporter, official-robonaldo-code.md section 6).
Its metadata (``metadata_props``) says everything a deploy loop needs that the network does not: joint order and
names, action scale, default pose, PD gains, the observation layout with its history length, the control rate,
the motion and its strike frame, and the checkpoint's config signature and lineage. Two joint orders:

- ``mujoco``: the project's own, depth-first (the MuJoCo model and the Unitree SDK);
- ``isaaclab``: a drop-in for the official deploy stack, breadth-first (paper "Joint-index remapping"): the
  per-joint blocks of the observation (reference joint pos/vel, each history slot of joint pos/vel/last action)
  and the action output are permuted inside the graph; the official comma-joined keys are written too.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import warnings
from pathlib import Path

import numpy as np
import torch

from robonaldo.core import jsonio
from robonaldo.core.config import Config

ORDERS = ("mujoco", "isaaclab")
FORMAT = "robonaldo-onnx/1"
PREFIX = "robonaldo."
OPSET = 18


class DeployError(RuntimeError):
    """Bad input to export or sim2sim: a missing file, an ONNX file without our metadata, a wrong joint order."""


# -- joint orders -------------------------------------------------------------------------------------------------

def joint_names_in(order: str) -> list[str]:
    """The 29 joint names in ``order``: MuJoCo depth-first or Isaac Lab breadth-first (official-robonaldo-code.md
    section 8)."""
    from robonaldo.motion.importer import isaaclab_joint_names
    from robonaldo.sim.scene import joint_names

    if order not in ORDERS:
        raise DeployError(f"unknown joint order {order!r}; valid: {', '.join(ORDERS)}")
    return joint_names() if order == "mujoco" else isaaclab_joint_names()


def joint_permutation(order: str) -> np.ndarray:
    """``perm`` with ``x_order[i] = x_mujoco[perm[i]]`` (for isaaclab: IL_FROM_MJ); ``argsort(perm)`` maps back
    (MJ_FROM_IL)."""
    mujoco = joint_names_in("mujoco")
    return np.array([mujoco.index(n) for n in joint_names_in(order)])


def observation_permutation(terms: list[dict], per_joint: list[str], perm: np.ndarray) -> np.ndarray:
    """``idx`` with ``obs_order[k] = obs_mujoco[idx[k]]``: each per-joint term's block (every history slot) is
    permuted by ``perm``, the other terms are kept."""
    nj = len(perm)
    idx = np.arange(max(t["stop"] for t in terms))
    for t in terms:
        if t["name"] not in per_joint:
            continue
        for s in range(t["start"], t["stop"], nj):
            idx[s:s + nj] = s + perm
    return idx


def observation_terms(env, cfg: Config) -> list[dict]:
    """The actor's observation layout: per term its name, function, params, history flag, per-sample dim and
    slice; checks that exactly ``deploy.per_joint_terms`` are per joint (29 values a sample)."""
    obs = env.observations
    terms = []
    for t in obs.actor:
        row = cfg.observation.actor[t.name]
        sl = obs.actor_layout[t.name]
        terms.append({"name": t.name, "fn": row.fn or t.name, "params": dict(row.params), "history": bool(t.history),
                      "dim": t.dim, "start": sl.start, "stop": sl.stop, "noise": row.noise})
    per_joint = set(cfg.deploy.per_joint_terms)
    unknown = sorted(per_joint - {t["name"] for t in terms})
    if unknown:
        raise DeployError(f"deploy.per_joint_terms names {unknown}, which are not actor observation terms; "
                          f"valid: {[t['name'] for t in terms]}")
    wrong = [t["name"] for t in terms if (t["name"] in per_joint) != (t["dim"] == env.num_actions)]
    if wrong:
        raise DeployError(f"observation terms {wrong}: deploy.per_joint_terms must list exactly the terms with one "
                          f"value per joint ({env.num_actions} a sample); fix deploy.per_joint_terms")
    return terms


class OrderedPolicy(torch.nn.Module):
    """The actor (normaliser, MLP, deterministic mean) behind fixed permutations: observations from the file's
    order to the network's MuJoCo packing, actions from MuJoCo to the file's order."""

    def __init__(self, actor: torch.nn.Module, obs_index: np.ndarray, action_index: np.ndarray):
        super().__init__()
        self.actor = actor
        self.register_buffer("obs_from_file", torch.as_tensor(np.argsort(obs_index), dtype=torch.long))
        self.register_buffer("action_to_file", torch.as_tensor(action_index, dtype=torch.long))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor(obs[:, self.obs_from_file])[:, self.action_to_file]


# -- export -------------------------------------------------------------------------------------------------------

def _csv(values) -> str:
    """The official exporter's format: comma-joined, floats at 3 decimals."""
    return ",".join(f"{v:.3f}" if isinstance(v, float) else str(v) for v in values)


def metadata(env, cfg: Config, ckpt: Path, order: str, terms: list[dict], infos: dict, sha256: str) -> dict[str, str]:
    """The ONNX metadata: ``robonaldo.*`` keys (JSON, exact) and the official stack's comma-joined keys, all in
    the file's joint order."""
    from robonaldo.motion.paths import load_motion, resolve_motion_path
    from robonaldo.sim.scene import actuator_params, default_joint_pos

    perm = joint_permutation(order)
    act = actuator_params(cfg.robot)
    default = default_joint_pos(cfg.robot)
    motion = load_motion(cfg.motion)
    per_joint = {"action_scale": act.action_scale[perm].tolist(), "default_joint_pos": default[perm].tolist(),
                 "joint_stiffness": act.stiffness[perm].tolist(), "joint_damping": act.damping[perm].tolist()}
    ours = {
        "format": FORMAT, "joint_order": order, "joint_names": joint_names_in(order), **per_joint,
        "observation": {"dim": int(max(t["stop"] for t in terms)), "history": cfg.observation.history,
                        "per_joint_terms": list(cfg.deploy.per_joint_terms), "terms": terms},
        "control_hz": 1.0 / env.step_dt,
        "motion": {"name": cfg.motion.name, "frames": motion.num_frames, "fps": motion.fps,
                   "strike_frame": motion.strike_frame, "tau_kick": motion.tau_kick,
                   "ball_nominal": None if motion.ball_nominal is None else list(map(float, motion.ball_nominal)),
                   "sha256": jsonio.sha256_of(resolve_motion_path(cfg.motion))},
        "robot": {"name": cfg.robot.name, "tracked_bodies": list(cfg.robot.tracked_bodies),
                  "anchor_body": cfg.robot.anchor_body, "root_body": cfg.robot.root_body},
        "stage": cfg.stage.id, "planner": cfg.stage.planner is not None and cfg.stage.planner.enabled,
        "obs_normalization": cfg.method.ppo.obs_normalization,
        "signature": infos.get("signature"), "lineage": infos.get("lineage"),
        "checkpoint": {"path": str(ckpt), "sha256": sha256},
    }
    out = {PREFIX + k: json.dumps(v) for k, v in ours.items()}
    out.update({"run_path": str(ckpt), "joint_names": _csv(joint_names_in(order)),
                "joint_stiffness": _csv(per_joint["joint_stiffness"]), "joint_damping": _csv(per_joint["joint_damping"]),
                "default_joint_pos": _csv(per_joint["default_joint_pos"]), "action_scale": _csv(per_joint["action_scale"]),
                "command_names": "motion", "observation_names": _csv([t["name"] for t in terms]),
                "anchor_body_name": cfg.robot.anchor_body, "body_names": _csv(cfg.robot.tracked_bodies)})
    return out


def record_observations(env, policy, steps: int) -> torch.Tensor:
    """Actor observations [steps x worlds, D] of evaluation episodes of the deterministic policy."""
    out = []
    obs = env.reset_all(env.cfg.seed)
    with torch.inference_mode():
        for _ in range(steps):
            out.append(obs["actor"].clone())
            obs, _, _, _ = env.step(policy(obs))
    return torch.cat(out)


def parity(path: Path, actor: torch.nn.Module, obs_mujoco: torch.Tensor, order: str, per_joint: list[str],
           terms: list[dict]) -> float:
    """Max |onnxruntime - torch| of the actions on ``obs_mujoco``: the file is fed the observations packed in its
    order, and its actions are mapped back to MuJoCo order."""
    import onnxruntime as ort

    perm = joint_permutation(order)
    idx = observation_permutation(terms, per_joint, perm)
    with torch.inference_mode():
        expected = actor(obs_mujoco).double().numpy()
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    got = sess.run(["actions"], {"obs": obs_mujoco.numpy()[:, idx].astype(np.float32)})[0]
    return float(np.abs(got[:, np.argsort(perm)] - expected).max())


def export_onnx(cfg: Config, out: Path, order: str, train_root: Path | None = None) -> dict:
    """Export ``cfg.checkpoint``'s actor to ``out`` in ``order``, write its metadata, and check onnxruntime
    against torch on recorded observations (``deploy.parity_steps``). Returns a summary."""
    import onnx

    from robonaldo.learn.policy import open_policy
    from robonaldo.results.evaluation import resolve_checkpoint

    if order not in ORDERS:
        raise DeployError(f"--joint-order {order!r}: valid orders are {', '.join(ORDERS)}")
    ckpt = resolve_checkpoint(cfg, Path(cfg.train.runs_root) if train_root is None else train_root, newest=True)
    trained = open_policy(cfg, ckpt, num_envs=min(cfg.env.num_envs, 4), device="cpu",
                          adjust=lambda c: dataclasses.replace(c, seed=c.seed + c.eval.seed_offset))
    cfg, env, runner = trained.cfg, trained.env, trained.runner
    try:
        terms = observation_terms(env, cfg)
        obs = record_observations(env, runner.get_inference_policy("cpu"), cfg.deploy.parity_steps)
        actor = runner.alg.get_policy().as_onnx(verbose=False).to("cpu").eval()
        perm = joint_permutation(order)
        per_joint = list(cfg.deploy.per_joint_terms)
        model = OrderedPolicy(actor, observation_permutation(terms, per_joint, perm), perm).eval()
        meta = metadata(env, cfg, ckpt, order, terms, trained.infos, trained.sha256)
    finally:
        env.close()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        torch.onnx.export(model, (torch.zeros(1, obs.shape[1]),), buf, dynamo=False, opset_version=OPSET,
                          input_names=["obs"], output_names=["actions"],
                          dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}})
    proto = onnx.load_from_string(buf.getvalue())
    for k, v in meta.items():
        proto.metadata_props.add(key=k, value=v)
    onnx.checker.check_model(proto)
    jsonio.write_bytes(out, proto.SerializeToString())
    diff = parity(out, actor, obs, order, per_joint, terms)
    if not diff <= cfg.deploy.parity_tolerance:
        raise DeployError(f"{out}: onnxruntime and torch differ by {diff:.3g} (> deploy.parity_tolerance "
                          f"{cfg.deploy.parity_tolerance:g}) on {len(obs)} recorded observations")
    return {"onnx": str(out), "checkpoint": str(ckpt), "joint_order": order, "observations": int(len(obs)),
            "parity_max_abs": diff, "obs_dim": int(obs.shape[1]), "normaliser": bool(cfg.method.ppo.obs_normalization)}


# -- reading a file -----------------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class PolicyFile:
    """An exported policy's metadata, checked (``read_policy_file``); per-joint arrays in the file's order."""

    path: Path
    order: str
    joint_names: list[str]
    action_scale: np.ndarray
    default_joint_pos: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    observation: dict
    control_hz: float
    motion: dict
    robot: dict
    stage: int
    planner: bool
    signature: dict
    meta: dict

    @property
    def perm(self) -> np.ndarray:
        """``x_file[i] = x_mujoco[perm[i]]``."""
        return joint_permutation(self.order)

    def to_mujoco(self, x: np.ndarray) -> np.ndarray:
        """A per-joint vector of the file's order in MuJoCo order."""
        return np.asarray(x)[..., np.argsort(self.perm)]


def read_policy_file(path: Path, expect_order: str | None = None) -> PolicyFile:
    """Read and check an exported policy's metadata: ours present, a known order whose joint names are that
    order's, and ``expect_order`` (if given) the file's. One-line ``DeployError`` otherwise."""
    import onnx

    path = Path(path)
    if expect_order is not None and expect_order not in ORDERS:
        raise DeployError(f"deploy.joint_order={expect_order!r}: valid orders are {', '.join(ORDERS)} (or null)")
    if not path.is_file():
        raise DeployError(f"{path}: no such file; export one with robonaldo export checkpoint=... --out {path.name}")
    try:
        proto = onnx.load(str(path), load_external_data=False)
    except Exception as e:  # noqa: BLE001 - protobuf raises several types
        raise DeployError(f"{path} is not an ONNX model ({type(e).__name__})") from None
    props = {p.key: p.value for p in proto.metadata_props}
    if props.get(PREFIX + "format") is None:
        raise DeployError(f"{path} carries no RoboNaldo metadata ({PREFIX}format); export it with robonaldo export")
    meta = {k[len(PREFIX):]: json.loads(v) for k, v in props.items() if k.startswith(PREFIX)}
    if meta["format"] != FORMAT:
        raise DeployError(f"{path} is in format {meta['format']!r}; this robonaldo reads {FORMAT!r}; re-export it")
    order = meta["joint_order"]
    if order not in ORDERS:
        raise DeployError(f"{path}: joint order {order!r} in its metadata is not one of {', '.join(ORDERS)}")
    if meta["joint_names"] != joint_names_in(order):
        first = next(i for i, (a, b) in enumerate(zip(meta["joint_names"], joint_names_in(order))) if a != b) \
            if len(meta["joint_names"]) == len(joint_names_in(order)) else 0
        raise DeployError(f"{path}: its joint_names are not the {order} order (index {first}: "
                          f"{meta['joint_names'][first] if meta['joint_names'] else None!r} vs "
                          f"{joint_names_in(order)[first]!r}); a wrong joint order, refusing to run it")
    if expect_order is not None and expect_order != order:
        raise DeployError(f"{path} is exported in the {order} joint order, not {expect_order}; re-export with "
                          f"--joint-order {expect_order} or drop deploy.joint_order")
    return PolicyFile(path=path, order=order, joint_names=meta["joint_names"],
                      action_scale=np.asarray(meta["action_scale"]), default_joint_pos=np.asarray(meta["default_joint_pos"]),
                      stiffness=np.asarray(meta["joint_stiffness"]), damping=np.asarray(meta["joint_damping"]),
                      observation=meta["observation"], control_hz=float(meta["control_hz"]), motion=meta["motion"],
                      robot=meta["robot"], stage=int(meta["stage"]), planner=bool(meta["planner"]),
                      signature=meta.get("signature") or {}, meta=meta)
