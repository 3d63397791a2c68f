"""Adversarial motion priors (Peng et al. 2021, arXiv 2104.02180; baselines.md section 4.1) on rsl-rl's PPO.

A discriminator D scores state transitions (Phi(s), Phi(s')) of the reference kick (label +1) against the
policy's (label -1) with the least-squares GAN loss and a gradient penalty on the reference samples:

    L_D = E_M[(D - 1)^2] + E_pi[(D + 1)^2] + (w_gp / 2) E_M[|grad_phi D(phi)|^2]

and the policy is rewarded with r = w_G r_task + w_S r_S, r_S = max(0, 1 - 0.25 (D - 1)^2) (x dt when the task
reward is, ``reward.scale_by_dt``). Phi is a list of feature functions of ``robonaldo.task.phi`` (``observation.amp``);
the environment computes it for the robot (the ``amp`` observation group, and ``extras["amp_next"]`` before a
reset) and for every reference frame (``SoccerEnv.amp_reference``). Written from the paper's formulas; no code of
amp-rsl-rl or any AMP implementation.
"""

from __future__ import annotations

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.modules import MLP, EmpiricalNormalization
from torch import Tensor, nn


# -- the discriminator and its losses ---------------------------------------------------------------------------------

def lsgan_loss(d_reference: Tensor, d_policy: Tensor) -> Tensor:
    """E_M[(D - 1)^2] + E_pi[(D + 1)^2] (least-squares GAN, targets +1 / -1)."""
    return (d_reference - 1.0).square().mean() + (d_policy + 1.0).square().mean()


def gradient_penalty(d_reference: Tensor, phi_reference: Tensor) -> Tensor:
    """E_M[|grad_phi D(phi)|^2] on reference samples; ``phi_reference`` must require grad and ``d_reference`` be
    computed from it."""
    (grad,) = torch.autograd.grad(d_reference.sum(), phi_reference, create_graph=True)
    return grad.square().sum(-1).mean()


def style_reward(d: Tensor) -> Tensor:
    """r_S = max(0, 1 - 0.25 (D - 1)^2), in [0, 1]."""
    return (1.0 - 0.25 * (d - 1.0).square()).clamp(min=0.0)


class Discriminator(nn.Module):
    """D(Phi(s), Phi(s')): a running mean/std normaliser on Phi, then a ReLU MLP to one logit."""

    def __init__(self, feature_dim: int, hidden_dims: list[int], normalize: bool):
        super().__init__()
        self.normalizer = EmpiricalNormalization(feature_dim) if normalize else nn.Identity()
        self.net = MLP(2 * feature_dim, 1, list(hidden_dims), activation="relu")

    def phi(self, s: Tensor, s_next: Tensor) -> Tensor:
        """The normalised transition, the discriminator's input."""
        return torch.cat([self.normalizer(s), self.normalizer(s_next)], dim=-1)

    def score(self, phi: Tensor) -> Tensor:
        return self.net(phi).squeeze(-1)

    def forward(self, s: Tensor, s_next: Tensor) -> Tensor:
        return self.score(self.phi(s, s_next))

    def update_normalization(self, x: Tensor) -> None:
        if isinstance(self.normalizer, EmpiricalNormalization):
            self.normalizer.update(x)


class ReplayBuffer:
    """The policy's most recent ``size`` transitions [size, 2, D] (grown until full, then circular)."""

    def __init__(self, size: int, device):
        if size <= 0:
            raise ValueError(f"method.amp.replay_size must be > 0, got {size}")
        self.size, self.device, self.data, self.next = size, device, None, 0

    def __len__(self) -> int:
        return 0 if self.data is None else self.data.shape[0]

    def add(self, s: Tensor, s_next: Tensor) -> None:
        x = torch.stack([s, s_next], dim=1).to(self.device).clone()[-self.size:]
        if self.data is None or self.data.shape[0] < self.size:
            self.data = x if self.data is None else torch.cat([self.data, x])[-self.size:]
            self.next = self.data.shape[0] % self.size
            return
        idx = (self.next + torch.arange(x.shape[0], device=self.device)) % self.size
        self.data[idx] = x
        self.next = int((self.next + x.shape[0]) % self.size)

    def sample(self, n: int) -> Tensor:
        """``n`` transitions drawn uniformly, as a normal tensor (the buffer fills in rollouts' inference mode)."""
        return self.data[torch.randint(0, len(self), (n,), device=self.device)].clone()


class AMPPPO(PPO):
    """rsl-rl's PPO with AMP: the style reward is mixed into every stored reward (``process_env_step``) and the
    discriminator takes as many minibatch steps as PPO after each PPO update (its own Adam). Its weights, normaliser
    and optimizer are saved with the checkpoint (tensors and plain data only)."""

    def __init__(self, *args, amp_cfg: dict, **kwargs):
        super().__init__(*args, **kwargs)
        self.amp_cfg = dict(amp_cfg)
        self.discriminator: Discriminator | None = None
        self._phi_s: Tensor | None = None
        self._style_sum, self._style_count = 0.0, 0

    @staticmethod
    def construct_algorithm(obs, env, cfg: dict, device: str) -> "AMPPPO":
        alg = PPO.construct_algorithm(obs, env, cfg, device)
        alg.setup_discriminator(env.amp_reference().to(device))
        return alg

    def setup_discriminator(self, reference: Tensor) -> None:
        """``reference``: Phi of every reference frame in order [F, D]; transitions are consecutive frames."""
        c = self.amp_cfg
        if reference.shape[0] < 2:
            raise ValueError("AMP needs a reference of at least two frames")
        self.reference = reference
        self.discriminator = Discriminator(reference.shape[-1], c["hidden_dims"], c["obs_normalization"]).to(self.device)
        self.disc_optimizer = torch.optim.Adam(self.discriminator.parameters(), lr=c["learning_rate"],
                                               weight_decay=c["weight_decay"])
        self.replay = ReplayBuffer(c["replay_size"], self.device)

    def sample_reference(self, n: int) -> tuple[Tensor, Tensor]:
        i = torch.randint(0, self.reference.shape[0] - 1, (n,), device=self.reference.device)
        return self.reference[i], self.reference[i + 1]

    def act(self, obs):
        self._phi_s = obs["amp"]
        return super().act(obs)

    def process_env_step(self, obs, rewards, dones, extras) -> None:
        s, s_next = self._phi_s, extras["amp_next"].to(self.device)
        r_style = style_reward(self.discriminator(s, s_next))
        self._style_sum += float(r_style.sum())
        self._style_count += r_style.numel()
        c = self.amp_cfg
        mixed = c["task_weight"] * rewards + c["style_weight"] * c["reward_dt"] * r_style
        self.replay.add(s, s_next)
        super().process_env_step(obs, mixed, dones, extras)

    def update(self) -> dict[str, float]:
        batch = self.storage.num_envs * self.storage.num_transitions_per_env // self.num_mini_batches
        losses = super().update()
        d, w_gp = self.discriminator, self.amp_cfg["grad_penalty"]
        sums = {"amp_discriminator": 0.0, "amp_grad_penalty": 0.0, "amp_d_reference": 0.0, "amp_d_policy": 0.0}
        steps = self.num_learning_epochs * self.num_mini_batches
        for _ in range(steps):
            policy = self.replay.sample(batch)
            ref_s, ref_next = self.sample_reference(batch)
            phi_ref = d.phi(ref_s, ref_next).detach().requires_grad_(True)
            d_ref, d_pol = d.score(phi_ref), d(policy[:, 0], policy[:, 1])
            gp = gradient_penalty(d_ref, phi_ref)
            loss = lsgan_loss(d_ref, d_pol) + 0.5 * w_gp * gp
            self.disc_optimizer.zero_grad()
            loss.backward()
            self.disc_optimizer.step()
            d.update_normalization(torch.cat([policy[:, 0], ref_s]))
            for k, v in zip(sums, (loss, gp, d_ref.mean(), d_pol.mean())):
                sums[k] += float(v.detach())
        losses.update({k: v / steps for k, v in sums.items()})
        losses["amp_style_reward"] = self._style_sum / max(self._style_count, 1)
        self._style_sum, self._style_count = 0.0, 0
        return losses

    def train_mode(self) -> None:
        super().train_mode()
        if self.discriminator is not None:
            self.discriminator.train()

    def eval_mode(self) -> None:
        super().eval_mode()
        if self.discriminator is not None:
            self.discriminator.eval()

    def save(self) -> dict:
        saved = super().save()
        saved["discriminator_state_dict"] = self.discriminator.state_dict()
        saved["discriminator_optimizer_state_dict"] = self.disc_optimizer.state_dict()
        return saved

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        iteration = super().load(loaded_dict, load_cfg, strict)
        if (load_cfg is None or load_cfg.get("discriminator")) and "discriminator_state_dict" in loaded_dict:
            self.discriminator.load_state_dict(loaded_dict["discriminator_state_dict"], strict=strict)
            if load_cfg is None or load_cfg.get("optimizer"):
                self.disc_optimizer.load_state_dict(loaded_dict["discriminator_optimizer_state_dict"])
        return iteration
