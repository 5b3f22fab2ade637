"""Actor and critic ensemble. The ensemble is stacked weights (one batched matmul for all ten
critics: 2x faster than a loop at batch 1, which the 15 Hz success check needs); `LoopCritics`
is the plain per-critic version kept to prove the stacked one computes the same function."""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor, nn


class Actor(nn.Module):
    """MLP 2 x hidden ReLU -> tanh-Gaussian over actions in [-1, 1]."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: int, log_std: tuple[float, float]):
        super().__init__()
        self.trunk = nn.Sequential(
            nn.Linear(obs_dim, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU()
        )
        self.mean = nn.Linear(hidden, act_dim)
        self.log_std = nn.Linear(hidden, act_dim)
        self.log_std_range = log_std

    def forward(self, obs: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """(sampled action, its log-probability (B,), deterministic action tanh(mean))."""
        h = self.trunk(obs)
        mean = self.mean(h)
        lo, hi = self.log_std_range
        log_std = lo + 0.5 * (hi - lo) * (torch.tanh(self.log_std(h)) + 1.0)
        std = log_std.exp()
        u = mean + std * torch.randn_like(mean)
        a = torch.tanh(u)
        # log N(u) - log|d tanh/du|, the numerically stable form of log(1 - tanh(u)^2).
        log_n = -0.5 * ((u - mean) / std).pow(2) - log_std - 0.5 * math.log(2 * math.pi)
        log_jac = 2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))
        return a, (log_n - log_jac).sum(-1), torch.tanh(mean)


class StackedCritics(nn.Module):
    """N critics Q_i(s, a), each MLP 2 x hidden with LayerNorm + ReLU, as (N, in, out) weights."""

    def __init__(self, n: int, in_dim: int, hidden: int):
        super().__init__()
        self.n = n
        dims = [(in_dim, hidden), (hidden, hidden), (hidden, 1)]
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in dims:  # nn.Linear's default init, per critic
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(
                nn.Parameter(torch.empty(n, fan_in, fan_out).uniform_(-bound, bound))
            )
            self.biases.append(nn.Parameter(torch.empty(n, 1, fan_out).uniform_(-bound, bound)))
        self.ln_weights = nn.ParameterList(
            [nn.Parameter(torch.ones(n, 1, hidden)) for _ in range(2)]
        )
        self.ln_biases = nn.ParameterList(
            [nn.Parameter(torch.zeros(n, 1, hidden)) for _ in range(2)]
        )

    def forward(self, obs: Tensor, act: Tensor, idx: Tensor | None = None) -> Tensor:
        """Q of the critics `idx` (all by default): (len(idx), B). Only those critics run."""
        x = torch.cat([obs, act], -1)
        sel = (lambda p: p) if idx is None else (lambda p: p[idx])
        k = self.n if idx is None else len(idx)
        h = x.unsqueeze(0).expand(k, *x.shape)
        for layer in range(3):
            h = torch.baddbmm(sel(self.biases[layer]), h, sel(self.weights[layer]))
            if layer < 2:
                h = F.layer_norm(h, h.shape[-1:])
                h = F.relu(h * sel(self.ln_weights[layer]) + sel(self.ln_biases[layer]))
        return h.squeeze(-1)


class LoopCritics(nn.Module):
    """The same ensemble as a ModuleList of ordinary MLPs (reference for the parity test)."""

    def __init__(self, n: int, in_dim: int, hidden: int):
        super().__init__()
        self.nets = nn.ModuleList(
            nn.Sequential(
                nn.Linear(in_dim, hidden),
                nn.LayerNorm(hidden),
                nn.ReLU(),
                nn.Linear(hidden, hidden),
                nn.LayerNorm(hidden),
                nn.ReLU(),
                nn.Linear(hidden, 1),
            )
            for _ in range(n)
        )

    def forward(self, obs: Tensor, act: Tensor) -> Tensor:
        x = torch.cat([obs, act], -1)
        return torch.stack([net(x).squeeze(-1) for net in self.nets])

    @torch.no_grad()
    def copy_from(self, stacked: StackedCritics) -> None:
        """Load critic i of `stacked` into net i (Linear stores its weight transposed)."""
        for i, net in enumerate(self.nets):
            assert isinstance(net, nn.Sequential)  # built so in __init__
            linears = [m for m in net if isinstance(m, nn.Linear)]  # net[0], net[3], net[6]
            for layer, lin in enumerate(linears):
                lin.weight.copy_(stacked.weights[layer][i].T)
                lin.bias.copy_(stacked.biases[layer][i, 0])
            for layer, ln in enumerate([m for m in net if isinstance(m, nn.LayerNorm)]):
                ln.weight.copy_(stacked.ln_weights[layer][i, 0])
                ln.bias.copy_(stacked.ln_biases[layer][i, 0])
