"""The chain vocabulary, on the ground floor: a trained policy's *chain* is its stages from the root, each a
``(stage, method, ablation)``; runs record it, Table-1 rows name it, and a result belongs to a row when the two are
equal. Also the registry of what the code implements, which says whether a chain can be trained. Imports nothing
of the package.
"""

from __future__ import annotations

# What the code implements today; a stage, method or ablation is added here when its code lands.
IMPLEMENTED_STAGES = (1, 2, 3)
# methods: RoboNaldo and the baselines of Table 1 (baselines.md section 5): pure PPO, AMP, PAiD
IMPLEMENTED_METHODS = ("robonaldo", "ppo", "amp", "paid")
IMPLEMENTED_ABLATIONS = ("none", "no_planner", "no_stabilization", "no_adaptive_sampling", "hdmi_reward")

ChainKey = tuple[tuple[int, str, str], ...]


def unbuilt_steps(chain: list) -> list[str]:
    """The features a chain needs that the code does not implement, e.g. ``["stage 3", "method amp"]``.
    ``chain``: ``ChainStepCfg`` objects or dicts with ``stage``, ``method``, ``ablation``."""
    missing: list[str] = []
    for stage, method, ablation in chain_key(chain):
        for what, value, known in (("stage", stage, IMPLEMENTED_STAGES), ("method", method, IMPLEMENTED_METHODS),
                                   ("ablation", ablation, IMPLEMENTED_ABLATIONS)):
            name = f"{what} {value}"
            if value not in known and name not in missing:
                missing.append(name)
    return missing


def chain_key(chain: list) -> ChainKey:
    """The comparable form of a chain: ``((stage, method, ablation), ...)`` from the root."""
    def get(step, k):
        return step[k] if isinstance(step, dict) else getattr(step, k)

    return tuple((int(get(s, "stage")), str(get(s, "method")), str(get(s, "ablation"))) for s in chain)


def describe_chain(chain: list) -> str:
    """``S1 -> S2`` for RoboNaldo without ablation, else ``S1 -> S2 (amp, hdmi_reward)`` per step."""
    parts = []
    for stage, method, ablation in chain_key(chain):
        extra = [x for x, default in ((method, "robonaldo"), (ablation, "none")) if x != default]
        parts.append(f"S{stage}" + (f" ({', '.join(extra)})" if extra else ""))
    return " -> ".join(parts) if parts else "(no chain)"
