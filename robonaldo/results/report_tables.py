"""The paper's other tables for ``robonaldo report``: the real-world table (``tab:hardware``) and the related-work
table (``tab:related``) in the paper's layout, and the appendix tables (rewards with effective weights per stage,
curriculum, proximity relaxation, observation layout, PPO, domain randomization) generated from the configs the
reported checkpoints were trained with, so a run's settings can be diffed against the paper's.

Cells are formatted with pandas Styler; the paper's group rows, indents and grouped headers are added to its
LaTeX afterwards.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from robonaldo.core.config import Config
from robonaldo.core.tex import escape

RW_COLUMNS = [r"$n_\text{total}$", r"$n_\text{valid}$", r"0.5m suc. (\%) $\uparrow$", r"1.0m suc. (\%) $\uparrow$",
              r"Shot err. (m) $\downarrow$", r"$v_\text{ball}$ (m/s) $\uparrow$", r"Contact (\%) $\uparrow$",
              r"Alive (\%) $\uparrow$"]
SIDES = ("Left", "Center", "Right")


def _pm(mean: float, std: float) -> str:
    return "--" if mean != mean else f"${mean:.2f}\\pm{std:.2f}$"


def real_world_rows(free_kick: pd.DataFrame | None, moving: pd.DataFrame | None, launch_speed: float,
                    width: float) -> pd.DataFrame:
    """Table "Real-world shooting results": free-kick overall and by target side (left / centre / right thirds of
    the target width), and moving-ball; success, shot error and speed over valid launches (contact with at least
    ``launch_speed`` post-contact), contact and alive over all attempts. Numbers only (NaN: no valid launch);
    ``real_world_latex`` writes the mean +- std cells."""
    groups: dict[str, pd.DataFrame] = {}
    if free_kick is not None:
        side = np.where(free_kick.target_y > width / 6, "Left",
                        np.where(free_kick.target_y < -width / 6, "Right", "Center"))
        groups["Overall"] = free_kick
        groups.update({s: free_kick[side == s] for s in SIDES})
    if moving is not None:
        groups["Moving-ball"] = moving
    rows = {}
    for name, t in groups.items():
        valid = t[t.contact.astype(bool) & (t.peak_speed_post >= launch_speed)]
        rate = (lambda v: 100 * v.mean()) if len(valid) else (lambda v: np.nan)
        rows[name] = {"n_total": len(t), "n_valid": len(valid), "success_05": rate(valid.shot_error.le(0.5)),
                      "success_10": rate(valid.shot_error.le(1.0)),
                      **{f"{k}{tail}": (fn(v) if len(v) else np.nan) for k, v in (("shot_error", valid.shot_error),
                         ("speed", valid.peak_speed_post)) for tail, fn in (("", np.mean), ("_std", np.std))},
                      "contact": 100 * t.contact.astype(bool).mean() if len(t) else np.nan,
                      "alive": 100 * t.alive.astype(bool).mean() if len(t) else np.nan}
    return pd.DataFrame(rows).T.astype({"n_total": int, "n_valid": int}) if rows else pd.DataFrame()


TRIAL_TITLES = {"hardware": r"\textbf{Real-world shooting results.}",
                "sim2sim": r"\textbf{Simulated shooting trials (sim-to-sim through the deploy loop; not hardware).}",
                "simulation": r"\textbf{Simulated shooting results in the hardware table's layout (Table-1 evaluation "
                              r"episodes, not the hardware protocol; not hardware).}",
                "unstated": r"\textbf{Shooting trials (the CSV does not say whether they are simulated or real).}"}


def real_world_latex(rw: pd.DataFrame, source: str, kind: str) -> str:
    """``tab:hardware`` in the paper's layout (Free-kick group with indented sides, the Moving-ball row), titled by
    what the trials are (``TRIAL_TITLES``: hardware, sim2sim, simulation, unstated); ``source`` is LaTeX."""
    labels = {"Overall": r"\quad Overall", **{s: rf"\quad\quad {s}" for s in SIDES}, "Moving-ball": r"\textit{Moving-ball}"}
    df = rw.rename(index=labels).copy()
    for k in ("shot_error", "speed"):
        df[k] = [_pm(m, sd) for m, sd in zip(df[k], df[f"{k}_std"])]
    df = df.drop(columns=["shot_error_std", "speed_std"])
    df.columns = RW_COLUMNS
    tex = df.style.format(precision=1, na_rep="--").to_latex(
        hrules=True, column_format="@{}lcccccccc@{}", position="t", position_float="centering",
        caption=TRIAL_TITLES[kind] + r" Metrics follow \cref{tab:main}; moving-ball targets are random. Here: "
                + source + ".", label="tab:hardware")
    out = []
    for line in tex.splitlines():
        if line.startswith(r"\quad Overall") and r"\midrule" in out[-1]:
            out.append(r"\textit{Free-kick} \\")
        if line.startswith(r"\quad\quad Left"):
            out.append(r"\addlinespace[2pt]")
        if line.startswith(r"\textit{Moving-ball}") and any(x.startswith(r"\quad") for x in out):
            out.append(r"\addlinespace[4pt]")
        out.append(line)
    tex = "\n".join(out).replace(r"\begin{tabular}", "\\footnotesize\n\\resizebox{\\linewidth}{!}{%\n\\begin{tabular}")
    return tex.replace(r"\end{tabular}", r"\end{tabular}}") + "\n"


def related_work_latex(rows: dict[str, list[bool]], concurrent: list[str], ours: str) -> str:
    """``tab:related``: shooting capability and deployment groups, daggers on concurrent work, ours in bold."""
    cols = ["Point-acc", "Speed", "Moving", "Ego", "Out"]
    def name(k: str) -> str:
        if k == ours:
            return r"\textbf{" + k + "}"
        return k + (r"$^\dagger$" if k in concurrent else "")
    df = pd.DataFrame({name(k): [r"\cmark" if v else r"\xmark" for v in vals] for k, vals in rows.items()},
                      index=cols).T
    tex = df.style.to_latex(hrules=True, column_format="@{}lccccc@{}", position_float="centering",
                            caption=r"\textbf{Comparison of different humanoid soccer systems.} We compare target-point "
                                    r"accuracy (Point-acc), reported ball speed (Speed), moving-ball shooting (Moving), "
                                    r"egocentric sensing (Ego), and outdoor demonstration (Out). $\dagger$ denotes "
                                    r"concurrent work.", label="tab:related")
    header = " & " + " & ".join(cols) + r" \\"
    # the paper's \multirow Method cell, without the multirow package (not in TeX Live's recommended set)
    grouped = (r" & \multicolumn{3}{c}{Shooting capability} & \multicolumn{2}{c}{Deployment} \\"
               "\n" r"\cmidrule(lr){2-4}\cmidrule(lr){5-6}" "\n" "Method" + header)
    return tex.replace(header, grouped, 1)


def perception_latex(modules: dict[str, list], perception) -> str:
    """``tab:perception``: the paper's perception modules (``report.perception_modules``), then the simulated
    perception that ``robonaldo sim2sim`` runs (``deploy.perception``), so the table says what the simulated
    hardware trials saw."""
    mark = {True: r"\cmark", False: r"\xmark", None: "--"}
    rows = {escape(k): [escape(v[0]), escape(v[1]), mark[v[2]], mark[v[3]]] for k, v in modules.items()}
    sim = (rf"Simulated (sim2sim): {perception.rate_hz:g}\,Hz, noise {perception.noise_m:g}\,m, dropout "
           rf"{perception.dropout:g}, stale after {perception.stale_s:g}\,s" if perception.enabled
           else "Simulated (sim2sim): off, the true ball every step")
    rows[sim] = ["--", f"{1000 / perception.rate_hz:.0f} (period)" if perception.enabled else "--", "--", r"\cmark"]
    df = pd.DataFrame(rows, index=["Range", "Lat. (ms)", "Fast ball", "Onboard"]).T
    df.index.name = "Module"
    return df.style.to_latex(hrules=True, column_format="lcccc", position="h", position_float="centering",
                             caption=r"\textbf{Perception modules.} The paper's, and (last row) the simulated "
                                     r"perception of robonaldo sim2sim (conf/deploy: deploy.perception).",
                             label="tab:perception") + "\n"


# -- appendix tables from the trained configs ------------------------------------------------------------------

def with_ancestors(checkpoints: list[Path], models_root: Path | None = None) -> list[Path]:
    """The checkpoints and, through their lineage records, the parent checkpoints they were initialised from: each
    parent's recorded file, or, with ``models_root``, the shipped model of the same run and iteration where that file
    is of another machine (``models.parent_file``)."""
    from robonaldo.lineage import runs
    from robonaldo.lineage.models import ShipError, parent_file

    out: list[Path] = []
    todo = [Path(c) for c in checkpoints]
    while todo:
        c = todo.pop(0)
        if c in out:
            continue
        out.append(c)
        try:
            parent = (runs.checkpoint_lineage(c) or {}).get("parent")
        except Exception:  # noqa: BLE001 - unreadable: no ancestors
            parent = None
        if not (parent and parent.get("checkpoint")):
            continue
        try:
            found = parent_file(parent, models_root) if models_root is not None else None
        except ShipError as e:   # a damaged models/<name>/model.json: said, not skipped
            raise AppendixError(f"the parent of {c}: {e}") from None
        todo.append(found or Path(parent["checkpoint"]))
    return out


def stage_ids() -> list[int]:
    """The stages of the packaged config (``conf/stage/<id>.yaml``)."""
    from importlib import resources

    return sorted(int(f.name[:-5]) for f in resources.files("robonaldo.conf").joinpath("stage").iterdir()
                  if f.name.endswith(".yaml"))


def _nominal(chain: list[dict]) -> bool:
    """A chain of the full method: every step RoboNaldo without ablation (the runs the appendix describes)."""
    return bool(chain) and all(s.get("method") == "robonaldo" and s.get("ablation") == "none" for s in chain)


class AppendixError(ValueError):
    """A reported run's config cannot be laid over its stage's default (another version's, or damaged)."""


def stage_configs(checkpoints: list[Path], defaults: dict[int, Config] | None = None,
                  models_root: Path | None = None) -> dict[int, tuple[Config, str]]:
    """The training config of each stage from the reported checkpoints and their ancestors (``with_ancestors``,
    shipped parents found in ``models_root``) whose chain is the full
    method's (RoboNaldo, no ablation: the method the appendix tables describe; a baseline's or an ablation's run
    never stands for a stage), else the stage's entry of ``defaults`` (the packaged configs): ``{stage: (config,
    source)}``, the source naming the run and its method. A saved config is laid over its stage's default, so keys
    a newer version added keep their defaults; one that does not fit raises ``AppendixError``."""
    from omegaconf import OmegaConf

    from robonaldo.lineage import runs

    defaults = defaults or {}
    found: dict[int, tuple[Config, str]] = {}
    for ckpt in with_ancestors(checkpoints, models_root):
        try:
            infos = runs.load_infos(Path(ckpt))
        except (OSError, runs.UnsafeCheckpoint):  # not on this machine, or damaged: its stage falls back (named)
            continue
        saved, lineage = infos.get("config"), infos.get("lineage") or {}
        if not saved or not _nominal(lineage.get("chain") or []) or saved.get("stage", {}).get("id") in found:
            continue
        stage = int(saved["stage"]["id"])
        base = OmegaConf.structured(defaults[stage] if stage in defaults else Config)
        try:
            merged = OmegaConf.to_object(OmegaConf.merge(base, {k: v for k, v in saved.items() if k in base}))
        except Exception as e:  # noqa: BLE001 - OmegaConf raises several kinds; say which checkpoint
            raise AppendixError(f"{ckpt}: its stage-{stage} config does not fit this version's schema "
                                f"({type(e).__name__}: {str(e).splitlines()[0]})") from None
        found[stage] = (merged, f"run {lineage.get('run', Path(ckpt).parent.name)} (method {lineage.get('method')}, "
                                f"ablation {lineage.get('ablation')})")
    for stage, cfg in defaults.items():
        if stage not in found:
            found[stage] = (cfg, "packaged default (no reported run of the full method)")
    return dict(sorted(found.items()))


def _latex(df: pd.DataFrame, caption: str, label: str, precision: int = 3) -> str:
    """Plain-text cells, index and header escaped for LaTeX."""
    st = df.style.format(precision=precision, na_rep="--", escape="latex")
    st = st.format_index(escape="latex", axis=0).format_index(escape="latex", axis=1)
    return st.to_latex(hrules=True, position="h", position_float="centering", caption=escape(caption),
                       label=label) + "\n"


def appendix_tables(configs: dict[int, tuple[Config, str]]) -> str:
    """Appendix tables from ``stage_configs``: each says which run (or default) each stage column comes from."""
    from robonaldo.task.managers import effective_reward_terms

    if not configs:
        return "% no configs: no reported run and no defaults\n"
    sources = "; ".join(f"S{s}: {src}" for s, (_, src) in configs.items())
    out = []
    # rewards: effective weights per stage (x the group weight and stage scale, before dt)
    weights: dict[str, dict[str, float]] = {}
    groups: dict[str, str] = {}
    for s, (cfg, _) in configs.items():
        for t in effective_reward_terms(cfg, 1.0):
            weights.setdefault(t.name, {})[f"S{s}"] = t.weight
            groups[t.name] = t.group
    any_cfg = next(iter(configs.values()))[0]
    order = [n for g in ("motion", "task", "reg", "loco") for n in getattr(any_cfg.reward, g)]
    rw = pd.DataFrame([{"term": n, "group": groups.get(n, "-"),
                        **{f"S{s}": weights.get(n, {}).get(f"S{s}", 0.0) for s in configs}} for n in order]).set_index("term")
    out.append(_latex(rw, "Reward terms: effective weights per stage (weight x group weight x stage scale, before "
                          f"dt). {sources}.", "tab:app_rewards", precision=6))
    cur = pd.DataFrame({f"S{s}": {"w_motion": c.stage.w_motion, "w_motion (locomotion)": c.stage.w_motion_loco,
                                  "w_task": c.stage.w_task, "w_reg": c.stage.w_reg, "w_loco": c.stage.w_loco,
                                  "sigma alpha": c.stage.sigma_alpha, "ball spawn xy (m)": c.stage.ball_spawn_xy,
                                  "ball speed xy (m/s)": c.stage.ball_speed_xy,
                                  "EEF dz termination (m)": c.stage.eef_dz_termination,
                                  "shot threshold (m)": c.stage.shot_threshold}
                        for s, (c, _) in configs.items()})
    out.append(_latex(cur, f"Three-stage curriculum. {sources}.", "tab:app_curriculum"))
    s3 = configs.get(3, (None, ""))[0]
    if s3 is not None and s3.stage.proximity_relaxation is not None:
        pr = s3.stage.proximity_relaxation
        mu = pd.DataFrame({"mu": pr.mu}).T
        out.append(_latex(mu, f"Proximity-based tracking relaxation scales (d near {pr.d_near} m, d far {pr.d_far} m, "
                              f"enabled {pr.enabled}). {configs[3][1]}.", "tab:app_prox"))
    cfg = configs[max(configs)][0]
    obs = pd.DataFrame([{"view": view, "term": k, "history": cfg.observation.history if t.history else 1,
                         "noise": t.noise} for view, table in (("actor", cfg.observation.actor),
                                                                ("critic extra", cfg.observation.critic_extra))
                        for k, t in table.items()]).set_index("term")
    out.append(_latex(obs, f"Observation terms (actor {cfg.observation.actor_dim} dims, critic "
                           f"{cfg.observation.critic_dim}). S{max(configs)}: {configs[max(configs)][1]}.",
                      "tab:app_obs"))
    ppo = pd.DataFrame({f"S{s}": {k: str(v) for k, v in dataclasses.asdict(c.method.ppo).items()}
                        for s, (c, _) in configs.items()})
    out.append(_latex(ppo, f"PPO (RSL-RL). {sources}.", "tab:app_ppo"))
    dr = pd.DataFrame([{"kind": kind, "term": k, "params": ", ".join(f"{p}={v}" for p, v in t.params.items())}
                       for kind, table in (("per episode", cfg.dr.reset), ("interval", cfg.dr.interval))
                       for k, t in table.items()]).set_index("term") if (cfg.dr.reset or cfg.dr.interval) else \
        pd.DataFrame({"kind": ["none"]}, index=["(dr=none)"])
    out.append(_latex(dr, f"Domain randomization. S{max(configs)}: {configs[max(configs)][1]}.", "tab:app_dr"))
    return "\n".join(out)
