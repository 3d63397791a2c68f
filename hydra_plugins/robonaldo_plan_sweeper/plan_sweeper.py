"""``hydra/sweeper=plan``: launch the jobs listed in ``hydra.sweeper.jobs`` (a JSON file: one list of overrides per
job) through the configured launcher (basic, joblib, submitit), the command line's overrides first (a job's own
value of a key replaces the command line's). The basic
sweeper builds the cartesian product of parameter values; ``robonaldo reproduce`` needs jobs whose overrides
differ (stage, method, ablation, parent), so it writes them and lets Hydra's launcher run them as one sweep."""

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, List

from hydra.core.config_store import ConfigStore
from hydra.core.plugins import Plugins
from hydra.plugins.sweeper import Sweeper
from omegaconf import MISSING, OmegaConf


@dataclass
class PlanSweeperConf:
    _target_: str = "hydra_plugins.robonaldo_plan_sweeper.plan_sweeper.PlanSweeper"
    jobs: str = MISSING   # JSON file: [[override, ...], ...], one list per job


ConfigStore.instance().store(group="hydra/sweeper", name="plan", node=PlanSweeperConf, provider="robonaldo")


def _key(override: str) -> str:
    return override.partition("=")[0].lstrip("+~")


class PlanSweeper(Sweeper):
    def __init__(self, jobs: str) -> None:
        super().__init__()
        self.jobs_file = Path(jobs)
        self.config = self.launcher = self.hydra_context = None

    def setup(self, *, hydra_context, task_function, config) -> None:
        self.config, self.hydra_context = config, hydra_context
        self.launcher = Plugins.instance().instantiate_launcher(hydra_context=hydra_context,
                                                                task_function=task_function, config=config)

    def sweep(self, arguments: List[str]) -> Any:
        jobs = json.loads(self.jobs_file.read_text())
        if not isinstance(jobs, list) or not all(isinstance(j, list) for j in jobs):
            raise ValueError(f"{self.jobs_file}: expected a JSON list of override lists, one per job")
        sweep_dir = Path(self.config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        batch = [[*(a for a in arguments if _key(a) not in {_key(o) for o in job}), *job] for job in jobs]
        results = self.launcher.launch(batch, initial_job_idx=0) if batch else []
        for r in results:
            _ = r.return_value   # raises for a failed job
        return [results]
