"""The paper's metrics (section "Setup and metrics") of evaluation episodes, from numpy and pandas only (no torch,
no environment), so the report reads them without the simulator.

Per episode:
- ``contact``: a valid kick-foot/ball contact happened;
- ``shot_error``: the nearest ball-target distance after the first valid contact. An episode without
  contact counts with the nearest distance of the (untouched) ball to the target, so a policy that never
  kicks scores the ~4-5 m of a resting ball, as the paper's PPO row (shot error 4.721 m at 0% contact);
- ``success_0.5`` / ``success_1.0``: contact and shot error within 0.5 / 1.0 m;
- ``peak_speed``: the peak ball speed over the episode (the paper's PPO rows report ball speed without
  foot contact, so it is not gated on contact; ``peak_speed_post`` is the post-contact one);
- ``alive``: the episode ended by time-out, not by a termination (fall);
- ``kick_gap`` / ``kick_gap_drift``: the closest kick-ankle/ball-surface gap, and the anchor's horizontal offset
  from the reference's at that step (why a ball was missed: the foot's path, or the robot standing off it);
- ``action_rate``: the episode's mean |a_t - a_{t-1}|^2 per step (Table "Reward terms", unweighted; how jerky
  the policy is, whether or not its stage penalises it);
- the target, the goal-plane crossing point, a failure label and PAiD's ball-direction cosine.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from robonaldo.core.config import Config

METRICS = ("success_05", "success_10", "shot_error", "peak_speed", "contact", "alive")
UNITS = {"success_05": "%", "success_10": "%", "contact": "%", "alive": "%", "shot_error": "m", "peak_speed": "m/s",
         "peak_speed_post": "m/s", "action_rate": "per step"}


def metrics_line(summary: dict) -> str:
    """The metrics with their units, one line (summary.json has the numbers)."""
    def fmt(k: str) -> str:
        v = summary.get(k)
        return f"{k} --" if v is None or v != v else f"{k} {v:.3g} {UNITS[k]}"

    return f"{summary['episodes']} episodes: " + ", ".join(fmt(k) for k in UNITS if k in summary)


def missed_line(summary: dict) -> str:
    """The episodes without contact, one line: how close the kick foot came and how far the robot stood off its
    reference then (summary.json's ``missed_balls``); "" where none missed or the records predate it."""
    m = summary.get("missed_balls") or {}
    if not m.get("kick_gap_quartiles"):
        return ""
    (g1, g2, g3), (d1, d2, d3) = m["kick_gap_quartiles"], m["drift_quartiles"] or [float("nan")] * 3
    return (f"{m['episodes']} episodes without contact ({m['alive']} alive): closest kick-ankle to ball gap {g2:.2f} m "
            f"(quartiles {g1:.2f}-{g3:.2f}), the anchor {d2:.2f} m ({d1:.2f}-{d3:.2f}) off the reference's then")


def termination_names(codes: np.ndarray, names: list[str], fell: np.ndarray) -> np.ndarray:
    """Each episode's ending as a name: the first termination term that fired (``TerminationManager.first_fired``),
    "instability" for a world ended by the simulation check alone, "" for an episode no termination ended."""
    named = np.array([*names, ""], dtype=object)[np.where(codes >= 0, codes, len(names))]
    return np.where((codes < 0) & fell.astype(bool), "instability", named).astype(object)


def episode_table(rec: dict[str, np.ndarray], cfg: Config) -> pd.DataFrame:
    """Per-episode metrics from the environment's episode records."""
    contacted = rec["contacted"].astype(bool)
    shot_error = np.where(contacted, rec["min_dist_post"], rec["min_dist_all"])
    lo, hi = cfg.eval.success_thresholds
    fell = rec["fell"].astype(bool)
    failure = np.select([fell, ~contacted, rec["peak_speed_post"] < cfg.eval.weak_shot_speed, shot_error > hi],
                        ["fell", "no_contact", "weak_shot", "missed"], default="ok")
    cross = rec["cross_point"]
    crossed = rec["crossed"].astype(bool)
    return pd.DataFrame({
        "success_05": contacted & (shot_error <= lo), "success_10": contacted & (shot_error <= hi),
        "shot_error": shot_error, "peak_speed": rec["peak_speed"], "peak_speed_post": rec["peak_speed_post"],
        "contact": contacted, "alive": ~fell, "failure": failure,
        "target_x": rec["target"][:, 0], "target_y": rec["target"][:, 1], "target_z": rec["target"][:, 2],
        "crossed": crossed, "cross_y": np.where(crossed, cross[:, 1], np.nan),
        "cross_z": np.where(crossed, cross[:, 2], np.nan), "direction_cos": rec["direction_cos"],
        "length_steps": rec["length"], "trigger_step": rec.get("trigger_step", np.full(len(contacted), -1)),   # Stage 3's kick trigger (-1: none)
        "contact_step": rec.get("contact_step", np.full(len(contacted), -1)),   # first ball contact (-1: none)
        "ended_by": rec.get("ended_by", np.full(len(contacted), "", dtype=object)),   # the termination ("": none)
        **end_effector_columns(rec, cfg.robot.ee_bodies), **ball_start_columns(rec), **kick_gap_columns(rec),
        **({"action_rate": rec["action_rate"]} if "action_rate" in rec else {}),   # absent in older records
    })


def ball_start_columns(rec: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Where each episode's ball was at its start (world frame, m; the free kick's square around the nominal
    ball); absent in records from before they were kept."""
    if "ball_start" not in rec:
        return {}
    return {"ball_x": rec["ball_start"][:, 0], "ball_y": rec["ball_start"][:, 1]}


def kick_gap_columns(rec: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The episode's closest kick-ankle to ball-surface gap (``kick_gap``, m) and the anchor's horizontal offset
    from the reference's at that step (``kick_gap_drift``, m): how far a missed ball was missed, and whether the
    robot stood off its reference then; absent in records from before they were kept."""
    if "min_kick_gap" not in rec:
        return {}
    return {"kick_gap": rec["min_kick_gap"], "kick_gap_drift": rec["drift_at_min_kick_gap"]}


def end_effector_columns(rec: dict[str, np.ndarray], ee_bodies: list[str]) -> dict[str, np.ndarray]:
    """The reference frame each episode ended on, and its end effector farthest in height from the reference then
    (``worst_ee``) with that z^relref - z (``worst_ee_dz``, m; > 0: below the reference); absent in records
    from before they were kept."""
    if "worst_ee" not in rec:
        return {}
    return {"end_frame": rec["end_frame"], "worst_ee": np.array(ee_bodies, dtype=object)[rec["worst_ee"]],
            "worst_ee_dz": rec["worst_ee_dz"]}


def summarize(df: pd.DataFrame) -> dict:
    """Table 1's metrics: rates in %, shot error (m) and peak speed (m/s) as means; ``direction_cos`` is
    NaN (written as null) when no episode has a ball direction."""
    out = {"episodes": int(len(df))}
    for m in ("success_05", "success_10", "contact", "alive"):
        out[m] = float(100.0 * df[m].mean())
    out["shot_error"] = float(df.shot_error.mean())
    out["peak_speed"] = float(df.peak_speed.mean())
    if "peak_speed_post" in df:   # the peak after the first kick-foot contact (0 without contact)
        out["peak_speed_post"] = float(df.peak_speed_post.mean())
    if "action_rate" in df:
        out["action_rate"] = float(df.action_rate.mean())
    out["direction_cos"] = float(np.nanmean(df.direction_cos)) if df.direction_cos.notna().any() else float("nan")
    out["failures"] = {k: int(v) for k, v in df.failure.value_counts().items()}
    if "ended_by" in df:   # which termination ended the episodes that did not live (the alive rule's terms)
        out["ended_by"] = {k: int(v) for k, v in df.ended_by[df.ended_by != ""].value_counts().items()}
    if "worst_ee" in df and "ended_by" in df:
        out["end_effector_ends"] = end_effector_ends(df)
    if "kick_gap" in df:
        out["missed_balls"] = missed_balls(df)
    return out


def missed_balls(df: pd.DataFrame) -> dict:
    """Of the episodes without a kick-foot contact: how many, how many of them lived, and the quartiles of their
    closest kick-ankle/ball-surface gap (``kick_gap``) and of the anchor's offset from the reference's then
    (``kick_gap_drift``), in m; empty quartiles where every episode touched."""
    missed = df[~df.contact.astype(bool)]
    q = lambda col: np.percentile(missed[col].dropna(), [25, 50, 75]).tolist() if missed[col].notna().any() else []
    return {"episodes": int(len(missed)), "alive": int(missed.alive.sum()), "kick_gap_quartiles": q("kick_gap"),
            "drift_quartiles": q("kick_gap_drift")}


def end_effector_side(dz) -> np.ndarray:
    """"below" where z^relref - z > 0 (the end effector under the reference's), else "above"."""
    return np.where(np.asarray(dz) > 0, "below", "above")


def end_effector_ends(df: pd.DataFrame) -> dict[str, dict]:
    """Of the episodes the EEF Delta p_z termination ended: per end effector and side ("below" or "above" the
    reference), how many, and the quartiles of the reference frame they ended on."""
    ended = df[df.ended_by == "end_effector_height"]
    side = end_effector_side(ended.worst_ee_dz)
    out = {}
    for (body, where), g in ended.groupby([ended.worst_ee.to_numpy(), side]):
        out[f"{body} {where}"] = {"episodes": int(len(g)),
                                  "end_frame_quartiles": np.percentile(g.end_frame, [25, 50, 75]).tolist()}
    return dict(sorted(out.items(), key=lambda kv: -kv[1]["episodes"]))


