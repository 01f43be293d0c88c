"""Local-to-global registration over the network's grouped correspondences (the
Python twin of the C++ core's localToGlobal, for validation during training)."""
from typing import Dict, Optional

import torch


def weighted_svd(src: torch.Tensor, tgt: torch.Tensor, w: torch.Tensor) -> Optional[torch.Tensor]:
    """Same rules as the C++ core's weightedSvd: only positive weights count, at least
    3 of them, and collinear points (rotation about their line undefined) give None."""
    keep = w > 0
    if int(keep.sum()) < 3:
        return None
    src, tgt, w = src[keep].double(), tgt[keep].double(), w[keep].double()
    w = w / w.sum()
    cs, ct = (w.unsqueeze(1) * src).sum(0), (w.unsqueeze(1) * tgt).sum(0)
    H = ((src - cs) * w.unsqueeze(1)).t() @ (tgt - ct)
    U, S, Vt = torch.linalg.svd(H)
    if not bool(S[1] > 1e-9 * max(1.0, float(S[0]))):
        return None
    D = torch.eye(3, dtype=torch.float64, device=src.device)
    D[2, 2] = -1.0 if float(torch.det(Vt.t() @ U.t())) < 0 else 1.0
    R = (Vt.t() @ D @ U.t()).float()
    cs, ct = cs.float(), ct.float()
    T = torch.eye(4, device=src.device)
    T[:3, :3] = R
    T[:3, 3] = ct - R @ cs
    return T


def local_to_global(corr: Dict[str, torch.Tensor], acceptance_radius: float, min_group: int = 3,
                    refinement_steps: int = 5) -> torch.Tensor:
    src, tgt, w, group = corr["source"], corr["target"], corr["weight"], corr["group"]
    best, best_count = torch.eye(4, device=src.device), -1
    for g in torch.unique(group):
        sel = group == g
        if int(sel.sum()) < min_group:
            continue
        T = weighted_svd(src[sel], tgt[sel], w[sel])
        if T is None:
            continue
        count = int(((src @ T[:3, :3].t() + T[:3, 3] - tgt).norm(dim=1) < acceptance_radius).sum())
        if count > best_count:
            best, best_count = T, count
    for _ in range(refinement_steps):
        inl = (src @ best[:3, :3].t() + best[:3, 3] - tgt).norm(dim=1) < acceptance_radius
        if int(inl.sum()) < 3:
            break
        refit = weighted_svd(src[inl], tgt[inl], w[inl])
        if refit is None:
            break
        best = refit
    return best


def errors(T: torch.Tensor, truth: torch.Tensor):
    T, truth = T.cpu(), truth.cpu()
    cos = ((torch.trace(T[:3, :3].t() @ truth[:3, :3]) - 1) / 2).clamp(-1, 1)
    return float(torch.rad2deg(torch.acos(cos))), float((T[:3, 3] - truth[:3, 3]).norm())
