"""``robonaldo report``: the paper's Table "Simulation results and ablations" (LaTeX, paper layout and row
order), our figures beside the paper's, target-conditioned heatmaps, the real-world table's format and the
related-work capability table, from ``robonaldo eval`` run directories.

A result enters a row only when the lineage chain of the checkpoint it evaluated (stages, methods, ablations
from the root, recorded by ``robonaldo train``) and its regime are exactly the row's (``conf/experiment/``);
results that fit no row are listed as such. A row's +- is the std over training seeds (distinct training
lineages); the episodes of several eval seeds of one checkpoint are pooled into one sample."""

from __future__ import annotations

import glob
import io
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from robonaldo.core import jsonio, tex
from robonaldo.core.config import AliveRule, ExperimentCfg, ReportCfg
from robonaldo.results.metrics import METRICS, summarize
from robonaldo.core.chain import describe_chain
from robonaldo.lineage import runs
from robonaldo.lineage.experiments import plain_label, row_of, table_rows

SECTIONS = {"main_free_kick": "Main comparison: free-kick", "main_moving": "Main comparison: moving-ball shooting",
            "ablation_curriculum": "Ablations: curriculum", "ablation_mechanism": "Ablations: mechanism",
            "ablation_interaction": "Ablations: interaction reward"}
BOLD_SECTIONS = ("main_free_kick", "main_moving")
HIGHER_IS_BETTER = {"success_05": True, "success_10": True, "shot_error": False, "peak_speed": True,
                    "contact": True, "alive": True}
HEADER = [r"0.5m suc. (\%) $\uparrow$", r"1.0m suc. (\%) $\uparrow$", r"Shot err. (m) $\downarrow$",
          r"$v^{max}_\text{ball}$ (m/s) $\uparrow$", r"Contact (\%) $\uparrow$", r"Alive (\%) $\uparrow$"]
DECIMALS = {"success_05": 1, "success_10": 1, "shot_error": 3, "peak_speed": 3, "contact": 1, "alive": 1}
REGIME_LABEL = {"free_kick": "Free-kick", "moving": "Moving"}
# Keys of an eval run's config that may differ between the results of one row: seeds, paths, compute, and
# what the checkpoint overrides (its stage and motion) or the row itself decides (experiment, regime).
IGNORED_KEYS = ("seed", "checkpoint", "hydra", "eval", "env", "bench", "sim", "device", "logger", "experiment",
                "stage", "motion", "train", "resume", "init_from", "report")
CAPTION = (r"\textbf{Simulation results and ablations.} Shot err. is nearest ball--target distance; suc. denotes "
           r"success rates with shot error less than 0.5/1.0\,m; $v_\mathrm{ball}^{max}$ is the peak ball speed over "
           r"the whole episode (as in the paper's free-kick PPO row, it is not only post-contact; paper\_comparison.csv "
           r"gives the post-contact peak beside it). Free-kick uses a stationary ball; moving-ball shooting redirects a "
           r"ground ball launched at 0--5 m/s. Contact denotes the ratio of envs where the kicking foot touches the "
           r"ball. Ablated variants warm-start from the corresponding \method{} stage checkpoint. Nominal policies and "
           r"metrics are bold. Here: mean $\pm$ std over training seeds ($n$ per row: distinct training lineages, no "
           r"$\pm$ for one; the episodes of several evaluation seeds of one checkpoint are pooled into one sample); rows "
           r"without results are --.")


class ReportError(ValueError):
    pass


@dataclass
class Result:
    """One eval run: its summary, config and the lineage of the checkpoint it evaluated."""

    path: Path
    summary: dict
    config: dict

    @property
    def regime(self) -> str:
        return self.summary.get("regime")

    @property
    def chain(self) -> list | None:
        lineage = self.summary.get("lineage")
        return None if not lineage else lineage["chain"]

    @property
    def training(self) -> str | None:
        """The training lineage: the runs of its chain from the root (one training seed)."""
        return None if self.chain is None else " -> ".join(str(step["run"]) for step in self.chain)


@dataclass
class Placement:
    """Results by Table 1 row, and those that fit no row (by chain and regime), with the reason."""

    rows: dict[str, list[Result]] = field(default_factory=dict)
    unmatched: dict[str, list[Result]] = field(default_factory=dict)
    why: dict[str, str] = field(default_factory=dict)

    @property
    def groups(self) -> dict[str, list[Result]]:
        return {**self.rows, **self.unmatched}


def find_results(patterns: list[str]) -> list[Result]:
    import yaml

    dirs: list[Path] = []
    for pat in patterns:
        matches = [Path(p) for p in glob.glob(pat, recursive=True)] or [Path(pat)]
        for m in matches:
            if m.is_file() and m.name == "summary.json":
                dirs.append(m.parent)
            elif m.is_dir():
                dirs += [p.parent for p in m.rglob("summary.json")]
    results = []
    for d in sorted(set(dirs)):
        try:
            summary = json.loads((d / "summary.json").read_text())
        except json.JSONDecodeError as e:
            raise ReportError(f"{d / 'summary.json'} is not valid JSON ({e})") from None
        cfg_file = d / ".hydra" / "config.yaml"
        config = yaml.safe_load(cfg_file.read_text()) if cfg_file.exists() else {}
        results.append(Result(d, summary, config))
    if not results:
        raise ReportError(f"no results: no summary.json under {patterns}; run `robonaldo eval checkpoint=...` "
                          "first and pass its run or sweep directories")
    return results


def place(results: list[Result], rows: list[ExperimentCfg] | None = None) -> Placement:
    """A result enters a row only when its checkpoint's chain (stages, methods, ablations) and its regime are
    exactly the row's; the others are grouped by chain and regime as results that fit no row."""
    rows = table_rows() if rows is None else rows
    out = Placement()
    for r in results:
        if r.chain is None:
            name = f"no lineage / {r.regime}"
            out.why[name] = "the checkpoint records no lineage (an older robonaldo train)"
            out.unmatched.setdefault(name, []).append(r)
            continue
        row = row_of(r.chain, r.regime, rows)
        controller = r.summary.get("controller")
        if row is not None and row.controller is not None and controller not in (None, row.controller):
            name = f"{describe_chain(r.chain)} / {r.regime} / controller {controller}"
            out.why[name] = (f"evaluated with controller={controller}; row {row.row} is driven by the "
                             f"{row.controller} planner (its experiment.controller)")
            out.unmatched.setdefault(name, []).append(r)
        elif row is not None:
            out.rows.setdefault(row.row, []).append(r)
        else:
            name = f"{describe_chain(r.chain)} / {r.regime}"
            out.why[name] = f"no Table 1 row is chain {describe_chain(r.chain)} in regime {r.regime}"
            out.unmatched.setdefault(name, []).append(r)
    return out


def _config_key(config: dict) -> dict:
    return {k: v for k, v in config.items() if k not in IGNORED_KEYS}


def check_consistent(name: str, results: list[Result]) -> None:
    """All results of one row share their eval config up to seeds, paths and compute."""
    ref = _config_key(results[0].config)
    for r in results[1:]:
        other = _config_key(r.config)
        diff = sorted(k for k in set(ref) | set(other) if ref.get(k) != other.get(k))
        if diff:
            raise ReportError(f"row {name!r} mixes results of different configs: {results[0].path} and {r.path} "
                              f"differ in {diff}; report them separately or fix the sweep")


def samples(name: str, results: list[Result]) -> list[list[Result]]:
    """One sample per training lineage (training seed): the eval runs of its checkpoint, to be pooled.
    Two checkpoints of one training in one row are refused: they are not independent seeds."""
    by_training: dict[str, list[Result]] = {}
    for r in results:
        by_training.setdefault(r.training or str(r.path), []).append(r)
    for training, rs in by_training.items():
        ckpts = sorted({r.summary.get("checkpoint") for r in rs})
        if len(ckpts) > 1:
            raise ReportError(f"row {name!r} has results of {len(ckpts)} checkpoints of one training ({training}): "
                              f"{', '.join(map(str, ckpts))}; report one checkpoint per training seed")
    return list(by_training.values())


def pooled_metrics(sample: list[Result]) -> dict:
    """Table 1's metrics of the concatenated episodes of one checkpoint's eval runs."""
    return summarize(pd.concat([load_episodes(r) for r in sample], ignore_index=True))


def aggregate(groups: dict[str, list[Result]]) -> pd.DataFrame:
    """Per group (row): mean and std (ddof 0) over training seeds of the pooled metrics, and n seeds."""
    recs, scale = [], []
    for name, results in groups.items():
        check_consistent(name, results)
        for sample in samples(name, results):
            metrics = pooled_metrics(sample)
            recs.append({"row": name, **{m: metrics.get(m, math.nan) for m in (*METRICS, *EXTRA_METRICS)}})
            trained = [(r.summary.get("training") or {}) for r in sample]
            scale.append({"row": name, "env_steps": min((t.get("env_steps", math.nan) for t in trained), default=math.nan),
                          "paper_env_steps": max((t.get("paper_env_steps", math.nan) for t in trained), default=math.nan),
                          "device": {t["device"] for t in trained if t.get("device")},
                          "deviations": {runs.deviation_text(k, d)
                                         for t in trained for k, d in (t.get("deviations") or {}).items()}
                          | {e for t in trained for e in t.get("earlier_stages", [])}
                          | {judged_otherwise(r.summary) for r in sample} - {""},
                          "unrecorded": any(t.get("deviations") is None or t.get("deviations_unrecorded_pieces")
                                            for t in trained),
                          "motion": {(r.summary.get("lineage") or {}).get("motion") for r in sample} - {None}})
    df = pd.DataFrame(recs)
    g = df.groupby("row", sort=False)
    mean, std = g.mean(), g.std(ddof=0).fillna(0.0)
    out = pd.concat({"mean": mean, "std": std}, axis=1)
    out[("n", "")] = g.size()
    trained = pd.DataFrame(scale).groupby("row", sort=False)   # the least-trained sample of each row
    out[("env_steps", "")] = trained.env_steps.min()
    out[("paper_env_steps", "")] = trained.paper_env_steps.max()
    out[("device", "")] = trained.device.agg(lambda sets: "/".join(sorted(set().union(*sets))))
    out[("deviations", "")] = trained.deviations.agg(lambda sets: "; ".join(sorted(set().union(*sets))))
    out[("deviations_unrecorded", "")] = trained.unrecorded.any()
    out[("motion", "")] = trained.motion.agg(lambda sets: "/".join(sorted(set().union(*sets))))
    return out


def other_motion(agg: pd.DataFrame, paper_motion: str | None) -> dict[str, str]:
    """Rows whose checkpoints were trained on a reference motion other than the paper's (``report.paper_motion``),
    each with it. The motion decides much of a row: Stage 1's contact is bounded by where its kick foot sweeps
    (``benchmarks/contact_ceiling.py``)."""
    if paper_motion is None or ("motion", "") not in agg.columns:
        return {}
    return {row: m for row, m in agg[("motion", "")].items() if m and m != paper_motion}


def judged_otherwise(summary: dict) -> str:
    """What an eval's episodes were ended by other than the composed config's terminations (the checkpoint's, as
    ``eval.terminations=checkpoint`` takes them), or ""."""
    other = (summary.get("terminations") or {}).get("other_than_conf")
    return f"evaluated with terminations other than conf's: {', '.join(other)}" if other else ""


def off_conf(agg: pd.DataFrame) -> dict[str, str]:
    """Rows trained or evaluated with values other than conf/'s (the paper's), each with them, or saying they were
    not recorded (a piece trained by an older robonaldo, or not through the CLI)."""
    if ("deviations", "") not in agg.columns:
        return {}
    out = {}
    for row in agg.index:
        found, unrecorded = agg.loc[row, ("deviations", "")], bool(agg.loc[row, ("deviations_unrecorded", "")])
        what = [found] if found else []
        what += ["what part of its training set otherwise was not recorded"] if unrecorded else []
        if what:
            out[row] = "; ".join(what)
    return out


EXTRA_METRICS = ("peak_speed_post",)   # in the comparison CSV, not in Table 1


def below_scale(agg: pd.DataFrame) -> dict[str, str]:
    """Rows trained below the paper's scale (or whose scale was not recorded), each with what it was trained."""
    out = {}
    scaled = ("env_steps", "") in agg.columns   # an aggregate without the scale columns records none
    for row in agg.index:
        steps, paper = (agg.loc[row, ("env_steps", "")], agg.loc[row, ("paper_env_steps", "")]) if scaled else \
            (math.nan, math.nan)
        if steps != steps or paper != paper:
            out[row] = "training scale not recorded"
        elif steps < paper:
            device = agg.loc[row, ("device", "")] if ("device", "") in agg.columns else ""
            on = f" on a {device}" if device else ""
            out[row] = rf"{steps:.2g} env steps{on}, {100 * steps / paper:.2g}\,\% of the paper's {paper:.2g}"
    return out


def _labels_by_text(found: dict[str, str], labels: dict[str, str]) -> dict[str, list[str]]:
    """The row labels that share each footnote text (rows of ``found`` that the table shows)."""
    out: dict[str, list[str]] = {}
    for row, what in found.items():
        if row in labels:
            out.setdefault(what, []).append(labels[row])
    return out


def _footnote(mark: str, lead: str, found: dict[str, str], labels: dict[str, str], escape: bool = True) -> str:
    """`` $^mark$ lead: what (rows); ...`` for the rows of ``found`` that the table shows, or "" without any."""
    grouped = _labels_by_text(found, labels)
    if not grouped:
        return ""
    said = "; ".join(f"{tex.escape(what) if escape else what} ({', '.join(rows)})" for what, rows in grouped.items())
    return f" $^{mark}$ {lead}: {said}."


def table1(agg: pd.DataFrame, reg: list[ExperimentCfg] | None = None,
           paper_motion: str | None = None) -> tuple[str, list[str]]:
    """LaTeX Table 1 in the paper's layout, with n training seeds per row; returns the .tex and the rows
    without results. ``paper_motion`` (conf's report.paper_motion): rows trained on another motion are marked."""
    reg = table_rows() if reg is None else reg
    missing, cells = [], []
    for r in reg:
        if r.row in agg.index:
            n = int(agg.loc[r.row, ("n", "")])
            spread = {m: f"\\pm{agg.loc[r.row, ('std', m)]:.{DECIMALS[m]}f}" if n > 1 else "" for m in METRICS}
            cells.append([REGIME_LABEL[r.regime]] + [
                f"${agg.loc[r.row, ('mean', m)]:.{DECIMALS[m]}f}{spread[m]}$" for m in METRICS] + [str(n)])
        else:
            missing.append(r.row)
            cells.append([REGIME_LABEL[r.regime]] + ["--"] * len(METRICS) + ["--"])
    keys = [r.row for r in reg]
    df = pd.DataFrame(cells, index=keys, columns=["Regime", *HEADER, "$n$"])
    bold = pd.DataFrame(False, index=df.index, columns=df.columns)
    for sec in BOLD_SECTIONS:
        idx = [i for i, r in enumerate(reg) if r.section == sec and r.row in agg.index]
        for j, m in enumerate(METRICS):
            if not idx:
                continue
            vals = [round(agg.loc[reg[i].row, ("mean", m)], DECIMALS[m]) for i in idx]
            best = max(vals) if HIGHER_IS_BETTER[m] else min(vals)
            if len(idx) > 1 and vals.count(best) == len(vals):
                continue  # a tie of every method (all 0.0) marks nothing
            for i, v in zip(idx, vals):
                bold.iloc[i, j + 1] = v == best
    styler = df.style.apply(lambda _: np.where(bold, "boldmath:--wrap;", ""), axis=None)
    small = below_scale(agg)
    labels = {r.row: tex.escape(plain_label(r.label)) for r in reg}
    marked = off_conf(agg)
    moved = other_motion(agg, paper_motion)
    falls = [labels[r.row] for r in reg if AliveRule(r.alive) is AliveRule.fall]
    caption = CAPTION + (" Alive: the episode is not ended by its stage's terminations (anchor and end-effector "
                         "height against the reference)" + (f"; by the fall rule (anchor height and tilt, "
                         f"eval.fall\\_terminations) for {', '.join(falls)}" if falls else "") + ".") \
        + _footnote("\\dagger", "Trained below the paper's scale, not comparable with its rows", small, labels,
                    escape=False) \
        + _footnote("\\ddagger", "Trained or evaluated with values other than the packaged config's (the paper's)",
                    marked, labels) \
        + _footnote("\\S", f"Trained on a reference motion other than the paper's ({tex.escape(str(paper_motion))})",
                    moved, labels)
    latex = styler.to_latex(hrules=True, column_format="llccccccc", position="!t", position_float="centering",
                            caption=caption, label="tab:main")
    latex = latex.replace(r"\boldmath{", r"{\boldmath").replace("\\centering\n", "\\centering\\small\n", 1)
    latex = latex.replace(r"\label{tab:main}", r"\label{tab:main}\label{tab:ablation}")
    out, seen = [], set()
    for line in latex.splitlines():
        for r in reg:
            if line.startswith(f"{r.row} &"):
                if r.section not in seen:
                    if seen:
                        out.append(r"\addlinespace[3pt]")
                    out.append(f"\\multicolumn{{9}}{{l}}{{\\emph{{{SECTIONS[r.section]}}}}} \\\\")
                    seen.add(r.section)
                label = (f"\\textbf{{{r.label}}}" if r.nominal else r.label) + ("$^\\dagger$" if r.row in small else "") \
                    + ("$^\\ddagger$" if r.row in marked else "") + ("$^\\S$" if r.row in moved else "")
                line = f"\\quad {label}" + line[len(r.row):]
        out.append(line)
    latex = "\n".join(out).replace(r"\begin{tabular}", r"\resizebox{\linewidth}{!}{%" + "\n" + r"\begin{tabular}")
    latex = latex.replace(r"\end{tabular}", r"\end{tabular}}")
    latex = latex.replace(" & Regime &", r"Entry & Regime &")
    return latex + "\n", missing


def comparison(agg: pd.DataFrame, paper_motion: str | None = None) -> pd.DataFrame:
    """Ours next to the paper's figures, and the difference, per row and metric."""
    out, other, moved = [], off_conf(agg), other_motion(agg, paper_motion)
    for r in table_rows():
        if r.row not in agg.index:
            continue
        scale = {"env_steps": agg.loc[r.row, ("env_steps", "")], "paper_env_steps": agg.loc[r.row, ("paper_env_steps", "")],
                 "other_than_conf": other.get(r.row, ""), "motion_other_than_paper": moved.get(r.row, "")}
        for m in (*METRICS, *EXTRA_METRICS):
            ours = float(agg.loc[r.row, ("mean", m)])
            paper = float(r.paper[m]) if m in r.paper else math.nan
            out.append({"row": r.row, "metric": m, "ours": ours, "paper": paper, "difference": ours - paper,
                        "n_training_seeds": int(agg.loc[r.row, ("n", "")]), **scale})
    return pd.DataFrame(out)


HEATMAP_PANELS = [("shot_error", "shot error (m)", "viridis_r", None),
                  ("peak_speed", "peak ball speed (m/s)", "magma", None),
                  ("success_10", "1.0 m success (%)", "Greens", (0, 100)),
                  ("success_05", "0.5 m success (%)", "Greens", (0, 100))]


def _heatmap_row(fig, axes, episodes: pd.DataFrame | None, bins: list[int], area: tuple[float, float]) -> None:
    """One row of the four target-conditioned panels; ``episodes`` None: the row is marked as without results."""
    ny, nz = bins
    w, h = area
    ey, ez = np.linspace(-w / 2, w / 2, ny + 1), np.linspace(0.0, h, nz + 1)
    if episodes is not None:
        iy = np.clip(np.digitize(episodes.target_y, ey) - 1, 0, ny - 1)
        iz = np.clip(np.digitize(episodes.target_z, ez) - 1, 0, nz - 1)
    for ax, (col, name, cmap, lim) in zip(axes, HEATMAP_PANELS):
        ax.set(title=name, xlabel="target y (m), robot's left <- -> right", ylabel="target z (m)")
        if episodes is None:
            ax.text(0.5, 0.5, "no results", ha="center", va="center", transform=ax.transAxes, color="0.4")
            ax.set(xlim=(w / 2, -w / 2), ylim=(0, h))
            continue
        grid = np.full((nz, ny), np.nan)
        vals = episodes[col].astype(float) * (100.0 if col.startswith("success") else 1.0)
        for a in range(ny):
            for b in range(nz):
                sel = (iy == a) & (iz == b)
                if sel.any():
                    grid[b, a] = vals[sel].mean()
        im = ax.imshow(grid, origin="lower", extent=[w / 2, -w / 2, 0, h], cmap=cmap, aspect="auto",
                       vmin=None if lim is None else lim[0], vmax=None if lim is None else lim[1])
        for a in range(ny):
            for b in range(nz):
                if not np.isnan(grid[b, a]):
                    r, g, bl, _ = im.cmap(im.norm(grid[b, a]))
                    ax.text(w / 2 - (a + 0.5) * w / ny, (b + 0.5) * h / nz, f"{grid[b, a]:.1f}", ha="center",
                            va="center", fontsize=7, color="black" if 0.3 * r + 0.6 * g + 0.1 * bl > 0.5 else "white")
        fig.colorbar(im, ax=ax, shrink=0.85)


def _save_figure(fig, out_base: Path) -> list[Path]:
    paths = [out_base.with_suffix(".png"), out_base.with_suffix(".pdf")]
    for p in paths:
        buf = io.BytesIO()
        fig.savefig(buf, dpi=130, format=p.suffix[1:])
        jsonio.write_bytes(p, buf.getvalue())
    return paths


def heatmaps(episodes: pd.DataFrame, bins: list[int], title: str, out_base: Path,
             area: tuple[float, float]) -> list[Path]:
    """Target-conditioned heatmaps over the goal plane: shot error, peak speed, 1.0 m and 0.5 m success."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 4, figsize=(18, 3.4), constrained_layout=True)
    _heatmap_row(fig, axes, episodes, bins, area)
    fig.suptitle(f"{title}: {len(episodes)} episodes")
    paths = _save_figure(fig, out_base)
    plt.close(fig)
    return paths


def paper_heatmaps(episodes: dict[str, pd.DataFrame], rows: list[str], bins: list[int], out_base: Path,
                   area: tuple[float, float]) -> list[Path]:
    """Appendix Figure "Target-conditioned shooting heatmaps" in its layout: one row per Table-1 row of ``rows``
    (Stage 2 free-kick, Stage 3 free-kick, Stage 3 moving), four metrics each; a row without results says so."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = {r.row: r.label for r in table_rows()}
    fig, axes = plt.subplots(len(rows), 4, figsize=(18, 3.2 * len(rows)), constrained_layout=True, squeeze=False)
    for row, ax_row in zip(rows, axes):
        eps = episodes.get(row)
        _heatmap_row(fig, ax_row, eps, bins, area)
        label = plain_label(labels.get(row, row))
        ax_row[0].annotate(f"{label}\n({row}, {0 if eps is None else len(eps)} episodes)", xy=(-0.35, 0.5),
                           xycoords="axes fraction", rotation=90, ha="center", va="center", fontsize=10)
    fig.suptitle("Target-conditioned shooting heatmaps")
    paths = _save_figure(fig, out_base)
    plt.close(fig)
    return paths


def read_trials_csv(path: Path) -> pd.DataFrame:
    """A CSV of real trials: target_y, contact, alive, shot_error, peak_speed_post (one row per attempt), and
    optionally regime (free_kick | moving; default free_kick)."""
    need = ["target_y", "contact", "alive", "shot_error", "peak_speed_post"]
    if not Path(path).is_file():
        raise ReportError(f"--trials {path}: no such file; a trials CSV has the columns {need} (+ regime)")
    try:
        df = pd.read_csv(path)
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as e:
        raise ReportError(f"--trials {path} is not a readable CSV ({e}); it needs the columns {need}") from None
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise ReportError(f"{path}: missing columns {missing}; a trials CSV has {need}")
    for c in ("target_y", "shot_error", "peak_speed_post"):
        values = pd.to_numeric(df[c], errors="coerce")
        bad = df.index[values.isna() & df[c].notna()]
        if len(bad):
            raise ReportError(f"{path}: column {c} needs numbers; row {bad[0] + 2} has {df[c][bad[0]]!r}")
        df[c] = values
    for c in ("contact", "alive"):
        words = df[c].map(lambda v: TRUTH.get(str(v).strip().lower()))
        bad = df.index[words.isna()]
        if len(bad):
            raise ReportError(f"{path}: column {c} needs true/false (or 1/0); row {bad[0] + 2} has {df[c][bad[0]]!r}")
        df[c] = words.astype(bool)
    if "regime" not in df.columns:
        df["regime"] = "free_kick"
    if "source" in df.columns:
        odd = sorted(set(df.source.astype(str)) - set(TRIAL_SOURCES))
        if odd:
            raise ReportError(f"{path}: unknown source {odd[0]!r} in column source; valid: {', '.join(TRIAL_SOURCES)}")
    unknown = sorted(set(df.regime.astype(str)) - set(TRIAL_REGIMES))
    if unknown:
        raise ReportError(f"{path}: unknown regime {unknown[0]!r} in column regime; valid: {', '.join(TRIAL_REGIMES)}")
    return df


TRUTH = {"true": True, "1": True, "1.0": True, "yes": True, "false": False, "0": False, "0.0": False, "no": False}
TRIAL_REGIMES = ("free_kick", "moving")
TRIAL_SOURCES = ("hardware", "sim2sim")   # column source of a trials CSV: real trials, or robonaldo sim2sim's


def load_episodes(run: Result) -> pd.DataFrame:
    path = run.path / "episodes.parquet"
    if problem := jsonio.hash_problem(path, required=False):
        raise ReportError(f"{path}: {problem}; re-run that eval")
    try:
        return pd.read_parquet(path)
    except Exception as e:  # noqa: BLE001 - a truncated or foreign file: say which
        raise ReportError(f"{path} cannot be read ({type(e).__name__}: {e}); re-run that eval") from None


PREAMBLE = r"""\documentclass{article}
\usepackage[margin=1.5cm,landscape]{geometry}
\usepackage{booktabs}
\usepackage{amsmath}
\usepackage{amssymb}
\usepackage{graphicx}
\usepackage{hyperref}
\newcommand{\method}{RoboNaldo}
\newcommand{\cref}[1]{Table~\ref{#1}}
\newcommand{\cmark}{\checkmark}
\newcommand{\xmark}{$\times$}
\begin{document}
"""


def find_videos(patterns: list[str]) -> list[Path]:
    """Videos of ``robonaldo play`` runs recorded under the report's inputs (their play.json)."""
    seen = []
    for pat in patterns:
        for m in [Path(p) for p in glob.glob(pat, recursive=True)] or [Path(pat)]:
            if m.is_dir():
                for pj in sorted(m.rglob("play.json")):
                    try:
                        v = json.loads(pj.read_text()).get("video")
                    except (OSError, json.JSONDecodeError):
                        continue
                    if v and Path(v).exists() and Path(v).resolve() not in seen:
                        seen.append(Path(v).resolve())
    return seen


def figure_caption(stem: str, paper_rows: list[str]) -> str:
    """A heatmap figure's caption (LaTeX) from its file stem: the Table-1 row it shows, in words."""
    labels = {r.row: (plain_label(r.label), REGIME_LABEL[r.regime].lower()) for r in table_rows()}
    name = stem.removeprefix("heatmaps_")
    if name == "paper":
        shown = ", ".join(f"{labels[r][0]} ({labels[r][1]})" for r in paper_rows if r in labels)
        return tex.escape(f"Target-conditioned shooting heatmaps in the paper's layout: {shown}.")
    if name in labels:
        return tex.escape(f"Target-conditioned heatmaps: {labels[name][0]} ({labels[name][1]}).")
    return tex.escape(f"Target-conditioned heatmaps of results that fit no Table 1 row: "
                      f"{name.removeprefix('unmatched_')}.")


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_")


def make_report(patterns: list[str], out: Path, settings: ReportCfg, target_area: list[float],
                trials_csv: Path | None = None, stage_defaults: dict | None = None, perception=None,
                models_root: Path | None = None) -> dict:
    """Everything ``robonaldo report`` writes into ``out``. ``settings``: conf's ``report``; ``target_area``:
    the goal-plane target area (``scene.target_area``, width and height in m); ``stage_defaults``: the packaged
    config of each stage, for the appendix tables' stages without a reported run; ``perception``: conf's
    ``deploy.perception`` (the simulated perception of sim2sim, in the perception table); ``models_root``: the
    shipped models, where a reported run's parent trained on another machine is found."""
    trials = read_trials_csv(trials_csv) if trials_csv is not None else None   # before any work
    jsonio.make_dir(out)
    results = find_results(patterns)
    placement = place(results)
    agg = aggregate(placement.groups)
    tex_table, missing = table1(agg, paper_motion=settings.paper_motion)
    jsonio.write_text(out / "table1.tex", tex_table)
    jsonio.write_text(out / "table1.csv", agg.to_csv())
    comp = comparison(agg, settings.paper_motion)
    jsonio.write_text(out / "paper_comparison.csv", comp.to_csv(index=False))
    figures, by_row = [], {}
    for name, group in placement.groups.items():
        eps = pd.concat([load_episodes(r) for r in group], ignore_index=True)
        base = name if name in placement.rows else "unmatched_" + _slug(name)
        if name in placement.rows:
            by_row[name] = eps
        figures += heatmaps(eps, list(settings.heatmap_bins), name, out / f"heatmaps_{base}", tuple(target_area))
    figures += paper_heatmaps(by_row, list(settings.heatmap_rows), list(settings.heatmap_bins), out / "heatmaps_paper",
                              tuple(target_area))
    if trials is not None:
        free, moving = trials[trials.regime == "free_kick"], trials[trials.regime == "moving"]
        source = f"the trials of {trials_csv}"
        kinds = set(trials.source) if "source" in trials else {"unstated"}
        kind = kinds.pop() if len(kinds) == 1 else "unstated"
    else:   # the simulated episodes of the nominal row of each regime, not every run pooled
        nominal = {r.regime: r.row for r in table_rows() if r.nominal}
        free, moving = by_row.get(nominal.get("free_kick")), by_row.get(nominal.get("moving"))
        source = (f"simulated episodes of the rows {nominal.get('free_kick')} (free-kick) and {nominal.get('moving')} "
                  "(moving-ball)")
        kind = "simulation"
    from robonaldo.results.report_tables import (AppendixError, appendix_tables, perception_latex, real_world_latex,
                                         real_world_rows, related_work_latex, stage_configs)

    rw = real_world_rows(None if free is None or not len(free) else free,
                         None if moving is None or not len(moving) else moving, settings.launch_speed, target_area[0])
    jsonio.write_text(out / "real_world_format.csv", rw.to_csv())
    rw_tex = real_world_latex(rw, tex.escape(source), kind) if len(rw) else "% no free-kick or moving-ball results for tab:hardware\n"
    related = related_work_latex(dict(settings.related_work), list(settings.related_concurrent),
                                 settings.related_ours)
    if perception is not None:
        related += "\n" + perception_latex(dict(settings.perception_modules), perception)
    try:
        appendix = appendix_tables(stage_configs([r.summary.get("checkpoint") for r in results
                                                  if r.summary.get("checkpoint")], stage_defaults, models_root))
    except AppendixError as e:
        raise ReportError(str(e)) from None
    jsonio.write_text(out / "appendix_tables.tex", appendix)
    comp_tex = comp.style.format(precision=3, escape="latex").format_index(escape="latex", axis=1).hide(
        axis="index").to_latex(hrules=True, caption="Ours vs the paper.", label="tab:comparison") if len(comp) else ""
    figs = "".join(f"\\begin{{figure}}[h!]\\centering\\includegraphics[width=\\linewidth]{{{Path(f).name}}}"
                   f"\\caption{{{figure_caption(Path(f).stem, list(settings.heatmap_rows))}}}\\end{{figure}}\n"
                   for f in figures if str(f).endswith(".pdf"))
    videos = find_videos(patterns)
    video_tex = ("\\section*{Videos}\n\\begin{itemize}\n" + "".join(
        f"\\item {tex.href(v)}\n" for v in videos) + "\\end{itemize}\n"
        if videos else "")
    doc = PREAMBLE + tex_table + "\n" + comp_tex + "\n" + rw_tex + "\n" + related + "\n" \
        + "\\clearpage\n\\section*{Heatmaps}\n" + figs + video_tex \
        + "\\clearpage\n\\section*{Appendix tables (from the reported runs' configs)}\n" + appendix \
        + "\n\\end{document}\n"
    jsonio.write_text(out / "report.tex", doc)
    try:
        compiled, failed = tex.compile_pdf(out / "report.tex") or "pdflatex not found: .tex written, not compiled", None
    except tex.TexError as e:
        compiled, failed = str(e), e
    with_results = [r.row for r in table_rows() if r.row in placement.rows]
    result = {"runs": len(results), "rows_with_results": with_results, "rows_missing": missing,
              "n_training_seeds": {name: int(agg.loc[name, ("n", "")]) for name in placement.groups},
              "unmatched": [{"name": name, "why": placement.why[name], "results": [str(r.path) for r in rs]}
                            for name, rs in placement.unmatched.items()],
              "figures": [str(p) for p in figures], "latex": compiled}
    jsonio.write(out / "report.json", result)
    if failed is not None:   # everything else is written
        raise ReportError(str(failed))
    return result
