"""What is built. A feature that a config enables but that has no implementation yet is refused by name when
the environment or a run is built, never run as a look-alike (the paper's Stage 3 and baselines arrive with
their issues)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from robonaldo.config import Config

# What the code implements today; a stage, method or ablation is added here when its code lands.
IMPLEMENTED_STAGES = (1, 2, 3)
IMPLEMENTED_METHODS = ("robonaldo",)
IMPLEMENTED_ABLATIONS = ("none", "no_planner", "no_stabilization", "no_adaptive_sampling")
IMPLEMENTED = {
    "stage": set(IMPLEMENTED_STAGES),
    "method": set(IMPLEMENTED_METHODS),
    "ablation": set(IMPLEMENTED_ABLATIONS),
    "sim.backend": {"cpu", "warp"},
    "motion.after_last_frame": {"hold"},
}


class NotImplementedFeature(NotImplementedError):
    pass


def missing_features(cfg: "Config") -> list[str]:
    """Names of the features ``cfg`` configures that are not implemented, with what would be needed."""
    values = {"stage": cfg.stage.id, "method": cfg.method.name, "ablation": cfg.ablation.name,
              "sim.backend": cfg.sim.backend, "motion.after_last_frame": cfg.motion.after_last_frame}
    missing = [f"{k}={v} (implemented: {sorted(IMPLEMENTED[k])})" for k, v in values.items() if v not in IMPLEMENTED[k]]
    if not cfg.method.use_reference:
        missing.append("method.use_reference=false (observations without the reference cue)")
    return missing + experiment_mismatch(cfg)


def experiment_mismatch(cfg: "Config") -> list[str]:
    """What an ``experiment=<row>`` needs that the code lacks, or that the composed config does not carry: the
    config must train or evaluate one step of the row's chain (its stage, method and ablation)."""
    from robonaldo.experiments import chain_key, describe_chain, missing_features as chain_missing

    exp = cfg.experiment
    if exp.row == "none":
        return []
    out = [f"experiment={exp.row} needs {m}" for m in chain_missing(exp.chain)]
    step = (cfg.stage.id, cfg.method.name, cfg.ablation.name)
    if not out and step not in chain_key(exp.chain):
        out.append(f"experiment={exp.row} is {describe_chain(exp.chain)}, but this config is stage {step[0]} with "
                   f"method {step[1]} and ablation {step[2]}")
    return out


class InvalidCombination(ValueError):
    pass


def combination_problems(cfg: "Config") -> list[str]:
    """Config groups that do not go together: an ablation given to a stage it does not apply to, or one that
    removes what the method does not have."""
    from robonaldo.modes import REMOVABLE

    ab, out = cfg.ablation, []
    if cfg.stage.id not in ab.stages:
        out.append(f"ablation={ab.name} applies to stage {' or '.join(map(str, ab.stages))}, not stage={cfg.stage.id}")
    unknown = sorted(set(ab.removes) - set(REMOVABLE))
    if unknown:
        out.append(f"ablation={ab.name} removes {unknown}; what an ablation may remove: {list(REMOVABLE)}")
    return out


def require_implemented(cfg: "Config") -> None:
    missing = missing_features(cfg)
    if missing:
        built = ", ".join(f"{k} in {sorted(v)}" for k, v in IMPLEMENTED.items())
        raise NotImplementedFeature("configured but not implemented yet: " + "; ".join(missing)
                                    + f". Nothing was run; implemented: {built}")
    problems = combination_problems(cfg)
    if problems:
        raise InvalidCombination("; ".join(problems) + ". Nothing was run")
