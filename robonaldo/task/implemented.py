"""What is built. A feature that a config enables but that has no implementation yet is refused by name when
the environment or a run is built, never run as a look-alike (``core.chain``'s registry says which stages, methods and ablations are built)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from robonaldo.core.chain import (IMPLEMENTED_ABLATIONS, IMPLEMENTED_METHODS, IMPLEMENTED_STAGES, chain_key, describe_chain,
                             unbuilt_steps)

if TYPE_CHECKING:
    from robonaldo.core.config import Config

# term tables with an option name: a run's (stage, method, ablation) must say which one it trained with
NAMED_TABLES = ("observation", "reward", "events")
IMPLEMENTED = {
    "stage": set(IMPLEMENTED_STAGES),
    "method": set(IMPLEMENTED_METHODS),
    "ablation": set(IMPLEMENTED_ABLATIONS),
    "sim.backend": {"cpu", "warp"},
    "motion.after_last_frame": {"hold"},
}


class NotImplementedFeature(NotImplementedError):
    pass


def unbuilt_features(cfg: "Config") -> list[str]:
    """Names of the features ``cfg`` configures that are not implemented, with what would be needed."""
    values = {"stage": cfg.stage.id, "method": cfg.method.name, "ablation": cfg.ablation.name,
              "sim.backend": cfg.sim.backend, "motion.after_last_frame": cfg.motion.after_last_frame}
    missing = [f"{k}={v} (implemented: {sorted(IMPLEMENTED[k])})" for k, v in values.items() if v not in IMPLEMENTED[k]]
    return missing + experiment_mismatch(cfg)


def experiment_mismatch(cfg: "Config") -> list[str]:
    """What an ``experiment=<row>`` needs that the code lacks, or that the composed config does not carry: the
    config must train or evaluate one step of the row's chain (its stage, method and ablation)."""
    exp = cfg.experiment
    if exp.row == "none":
        return []
    out = [f"experiment={exp.row} needs {m}" for m in unbuilt_steps(exp.chain)]
    step = (cfg.stage.id, cfg.method.name, cfg.ablation.name)
    if not out and step not in chain_key(exp.chain):
        out.append(f"experiment={exp.row} is {describe_chain(exp.chain)}, but this config is stage {step[0]} with "
                   f"method {step[1]} and ablation {step[2]}")
    return out


class InvalidCombination(ValueError):
    pass


def combination_problems(cfg: "Config") -> list[str]:
    """Config groups that do not go together: an ablation given to a stage it does not apply to, one that
    removes what the method does not have, a term table that the run's method and ablation do not select (the
    run would enter another Table-1 row than the one it trained as), or a method without a reference cue whose
    observation table shows the reference."""
    from robonaldo.task.observations import REFERENCE_TERMS

    ab, m, out = cfg.ablation, cfg.method, []
    if cfg.stage.id not in ab.stages:
        out.append(f"ablation={ab.name} applies to stage {' or '.join(map(str, ab.stages))}, not stage={cfg.stage.id}")
    if m.name == "amp" and m.amp is None:
        out.append("method=amp needs method.amp (the discriminator and style reward settings)")
    if (m.amp is None) != (cfg.observation.amp is None):
        out.append(f"method={m.name} {'has no' if m.amp is None else 'has a'} discriminator (method.amp) but "
                   f"observation={cfg.observation.name} {'has' if cfg.observation.amp else 'has no'} AMP Phi group "
                   "(observation.amp): they come together (observation=amp with method=amp)")
    expected = {g: "default" for g in NAMED_TABLES} | dict(m.groups) | dict(ab.groups)
    unknown = sorted((set(m.groups) | set(ab.groups)) - set(NAMED_TABLES))
    if unknown:
        out.append(f"method={m.name} / ablation={ab.name} select {unknown}; named term tables: {list(NAMED_TABLES)}")
    for g in NAMED_TABLES:
        actual = getattr(cfg, g).name
        if actual != expected[g]:
            out.append(f"{g}={actual} does not go with method={m.name} and ablation={ab.name}, which train with "
                       f"{g}={expected[g]}: the run would be recorded as something it is not")
    if not m.use_reference:
        shown = [k for k, t in cfg.observation.actor.items() if t is not None and (t.fn or k) in REFERENCE_TERMS]
        if shown:
            out.append(f"method={m.name} observes no reference (method.use_reference=false), but "
                       f"observation={cfg.observation.name} shows {shown}")
    return out


def require_implemented(cfg: "Config") -> None:
    missing = unbuilt_features(cfg)
    if missing:
        built = ", ".join(f"{k} in {sorted(v)}" for k, v in IMPLEMENTED.items())
        raise NotImplementedFeature("configured but not implemented yet: " + "; ".join(missing)
                                    + f". Nothing was run; implemented: {built}")
    problems = combination_problems(cfg)
    if problems:
        raise InvalidCombination("; ".join(problems) + ". Nothing was run")
