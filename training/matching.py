"""Superpoint matching (learnable dustbin, log-domain Sinkhorn, top-k pairs)
and dense matching inside each superpoint pair (Sinkhorn, mutual top-k)."""
import math
from typing import Tuple

import torch
from torch import nn

def log_sinkhorn(scores: torch.Tensor, dustbin: torch.Tensor, row_mask: torch.Tensor, col_mask: torch.Tensor,
                 iterations: int, scaling: bool = False) -> torch.Tensor:
    """scores (B, M, N), masks (B, M) / (B, N) of valid entries -> log assignment (B, M+1, N+1)
    with a dustbin row and column, as in SuperGlue: every valid row and column sums to one.

    scaling: the same iterations in the exponential domain (Sinkhorn-Knopp on
    K = exp(couplings - max), two matrix-vector products each) instead of two
    logsumexp passes over the whole matrix: they were a quarter of a match's time on
    2 cores. log(K v) = logsumexp(couplings + log v) - max, so every iterate is the
    log-domain one up to float rounding. Inference only: a masked row's scale is 0,
    and its log (clamped) has no useful gradient."""
    NEG = -1e12  # log of "impossible" (a local: TorchScript takes no float globals)
    b, m, n = scores.shape
    scores = scores.masked_fill(~(row_mask.unsqueeze(2) & col_mask.unsqueeze(1)), NEG)
    bins_r = dustbin.expand(b, m, 1).masked_fill(~row_mask.unsqueeze(2), NEG)
    bins_c = dustbin.expand(b, 1, n).masked_fill(~col_mask.unsqueeze(1), NEG)
    corner = dustbin.expand(b, 1, 1)
    couplings = torch.cat([torch.cat([scores, bins_r], 2), torch.cat([bins_c, corner], 2)], 1)
    m_valid = row_mask.float().sum(1)
    n_valid = col_mask.float().sum(1)
    norm = -torch.log(m_valid + n_valid)  # (B)
    log_mu = torch.cat([torch.where(row_mask, norm.unsqueeze(1).expand(b, m), torch.full_like(scores[:, :, 0], NEG)),
                        (torch.log(n_valid) + norm).unsqueeze(1)], 1)
    log_nu = torch.cat([torch.where(col_mask, norm.unsqueeze(1).expand(b, n), torch.full_like(scores[:, 0, :], NEG)),
                        (torch.log(m_valid) + norm).unsqueeze(1)], 1)
    if scaling:
        shift = couplings.amax(dim=(1, 2), keepdim=True)  # couplings are bounded: no overflow, K's range is theirs
        kernel = torch.exp(couplings - shift)
        mu, nu = torch.exp(log_mu), torch.exp(log_nu)
        su = torch.ones_like(mu)
        sv = torch.ones_like(nu)
        for _ in range(iterations):
            su = mu / torch.bmm(kernel, sv.unsqueeze(2)).squeeze(2).clamp_min(1e-30)
            sv = nu / torch.bmm(kernel.transpose(1, 2), su.unsqueeze(2)).squeeze(2).clamp_min(1e-30)
        log_u = torch.log(su.clamp_min(1e-30)) - shift.view(b, 1)
        log_v = torch.log(sv.clamp_min(1e-30))
        return couplings + log_u.unsqueeze(2) + log_v.unsqueeze(1) - norm.view(b, 1, 1)
    u = torch.zeros_like(log_mu)
    v = torch.zeros_like(log_nu)
    for _ in range(iterations):
        u = log_mu - torch.logsumexp(couplings + v.unsqueeze(1), dim=2)
        v = log_nu - torch.logsumexp(couplings + u.unsqueeze(2), dim=1)
    return couplings + u.unsqueeze(2) + v.unsqueeze(1) - norm.view(b, 1, 1)


class SuperpointMatching(nn.Module):
    def __init__(self, num_matches: int, iterations: int, temperature: float):
        super().__init__()
        self.dustbin = nn.Parameter(torch.tensor(0.0))
        self.num_matches = num_matches
        self.iterations = iterations
        self.temperature = temperature

    def forward(self, a: torch.Tensor, b: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Normalised features (M, D), (N, D) -> top-k pairs (K,), (K,) and their scores."""
        scores = torch.matmul(a, b.t()).unsqueeze(0) / self.temperature
        row = torch.ones(1, a.shape[0], dtype=torch.bool, device=a.device)
        col = torch.ones(1, b.shape[0], dtype=torch.bool, device=a.device)
        log_z = log_sinkhorn(scores, self.dustbin, row, col, self.iterations, not self.training)[0, :-1, :-1]
        k = min(self.num_matches, log_z.numel())
        values, flat = log_z.reshape(-1).topk(k)
        return flat // b.shape[0], flat % b.shape[0], values.exp()


class DenseMatching(nn.Module):
    def __init__(self, iterations: int, topk: int, confidence: float):
        super().__init__()
        self.dustbin = nn.Parameter(torch.tensor(1.0))
        self.iterations = iterations
        self.topk = topk
        self.confidence = confidence

    def log_assignment(self, a_feats: torch.Tensor, a_mask: torch.Tensor, b_feats: torch.Tensor,
                       b_mask: torch.Tensor) -> torch.Tensor:
        """Patch features (P, T, C) with masks (P, T) -> log assignment (P, T+1, T+1)."""
        scores = torch.matmul(a_feats, b_feats.transpose(1, 2)) / math.sqrt(a_feats.shape[2])
        return log_sinkhorn(scores, self.dustbin, a_mask, b_mask, self.iterations, not self.training)

    def correspondences(self, log_z: torch.Tensor, a_mask: torch.Tensor,
                        b_mask: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """Mutual top-k inside each pair, above the confidence: (pair, row, col, confidence)."""
        z = log_z[:, :-1, :-1].exp()
        k = min(self.topk, min(z.shape[1], z.shape[2]))
        # k-th largest per row / column as thresholds: mutual top-k without scatter
        row_top = z >= z.topk(k, dim=2)[0][:, :, k - 1:k]
        col_top = z >= z.topk(k, dim=1)[0][:, k - 1:k, :]
        keep = row_top & col_top & (z > self.confidence) & a_mask.unsqueeze(2) & b_mask.unsqueeze(1)
        idx = torch.nonzero(keep)
        pair, row, col = idx[:, 0], idx[:, 1], idx[:, 2]
        return pair, row, col, z[pair, row, col]
