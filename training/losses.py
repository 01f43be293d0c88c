"""Training losses: overlap-aware circle loss on superpoints, fine matching NLL
with dustbin, and the cross-modal InfoNCE between superpoint geometry and image
features."""
from typing import Dict

import torch
from torch import nn

from .kpconv import gather


def transform(points: torch.Tensor, T: torch.Tensor) -> torch.Tensor:
    return points @ T[:3, :3].t() + T[:3, 3]


def owners(dense_points: torch.Tensor, superpoints: torch.Tensor) -> torch.Tensor:
    return torch.cdist(dense_points, superpoints).argmin(dim=1)


def superpoint_overlap(a: Dict[str, torch.Tensor], b: Dict[str, torch.Tensor], T: torch.Tensor,
                       radius: float) -> torch.Tensor:
    """Overlap of each superpoint pair's patches under the true T: the share of patch
    points with a true match (within radius) in the other patch, averaged both ways."""
    pa, pb = transform(a["dense_points"], T), b["dense_points"]
    oa, ob = owners(a["dense_points"], a["superpoints"]), owners(pb, b["superpoints"])
    ma, mb = a["superpoints"].shape[0], b["superpoints"].shape[0]
    d = torch.cdist(pa, pb)
    da, ja = d.min(dim=1)
    db, ib = d.min(dim=0)
    ab = torch.zeros(ma, mb, device=d.device)
    va = da < radius
    ab.index_put_((oa[va], ob[ja[va]]), torch.ones(int(va.sum()), device=d.device), accumulate=True)
    ba = torch.zeros(ma, mb, device=d.device)
    vb = db < radius
    ba.index_put_((oa[ib[vb]], ob[vb]), torch.ones(int(vb.sum()), device=d.device), accumulate=True)
    size_a = torch.bincount(oa, minlength=ma).float().clamp(min=1)
    size_b = torch.bincount(ob, minlength=mb).float().clamp(min=1)
    return (0.5 * (ab / size_a.unsqueeze(1) + ba / size_b.unsqueeze(0))).clamp(max=1.0)


def circle_loss(fa: torch.Tensor, fb: torch.Tensor, overlap: torch.Tensor, cfg: Dict) -> torch.Tensor:
    pos_margin, neg_margin, scale = cfg["positive_margin"], cfg["negative_margin"], cfg["log_scale"]
    dist = torch.sqrt((2.0 - 2.0 * fa @ fb.t()).clamp(min=1e-8))
    pos = overlap > cfg["positive_overlap"]
    neg = overlap == 0
    pos_scale = torch.sqrt(overlap * pos.float())
    pos_w = ((dist - 1e5 * (~pos).float()) - pos_margin).clamp(min=0).detach() * pos_scale
    neg_w = (neg_margin - (dist + 1e5 * (~neg).float())).clamp(min=0).detach()
    lp_row = torch.logsumexp(scale * (dist - pos_margin) * pos_w, dim=1)
    ln_row = torch.logsumexp(scale * (neg_margin - dist) * neg_w, dim=1)
    lp_col = torch.logsumexp(scale * (dist - pos_margin) * pos_w, dim=0)
    ln_col = torch.logsumexp(scale * (neg_margin - dist) * neg_w, dim=0)
    rows, cols = pos.any(dim=1), pos.any(dim=0)
    if not bool(rows.any()):
        return fa.sum() * 0.0
    loss_row = nn.functional.softplus(lp_row + ln_row)[rows].mean() / scale
    loss_col = nn.functional.softplus(lp_col + ln_col)[cols].mean() / scale
    return 0.5 * (loss_row + loss_col)


def fine_loss(model, a, b, T: torch.Tensor, overlap: torch.Tensor, cfg: Dict) -> torch.Tensor:
    """NLL of the true point matches (and dustbin for unmatched points) inside the
    superpoint pairs of highest true overlap."""
    flat = overlap.reshape(-1)
    k = min(int(cfg["fine_pairs"]), int((flat > cfg["positive_overlap"]).sum()))
    if k == 0:
        return overlap.sum() * 0.0
    top = flat.topk(k)[1]
    rows, cols = top // overlap.shape[1], top % overlap.shape[1]
    a_feats, a_mask, a_idx = model.patch_features(a, rows)
    b_feats, b_mask, b_idx = model.patch_features(b, cols)
    log_z = model.dense_matching.log_assignment(a_feats, a_mask, b_feats, b_mask)
    pa = transform(gather(a["dense_points"], a_idx), T)
    pb = gather(b["dense_points"], b_idx)
    d = torch.cdist(pa, pb)
    valid = a_mask.unsqueeze(2) & b_mask.unsqueeze(1)
    matches = (d < cfg["positive_radius"]) & valid
    labels = torch.zeros_like(log_z, dtype=torch.bool)
    labels[:, :-1, :-1] = matches
    labels[:, :-1, -1] = (~matches.any(dim=2)) & a_mask
    labels[:, -1, :-1] = (~matches.any(dim=1)) & b_mask
    return -log_z[labels].mean()


def cross_modal_loss(model, enc: Dict[str, torch.Tensor], temperature: float) -> torch.Tensor:
    """InfoNCE between each superpoint's geometric feature and the mean image feature
    of its patch pixels; superpoints without a visible pixel take no part."""
    mask = enc["token_mask"].float()
    visible = mask.sum(1) > 0
    if int(visible.sum()) < 2:
        return enc["superpoint_feats"].sum() * 0.0
    image = (model.tokens(enc) * mask.unsqueeze(2)).sum(1) / mask.sum(1, keepdim=True).clamp(min=1)
    g = nn.functional.normalize(model.geometry_head(enc["superpoint_feats"][visible]), dim=1)
    im = nn.functional.normalize(model.image_head(image[visible]), dim=1)
    logits = g @ im.t() / temperature
    labels = torch.arange(g.shape[0], device=g.device)
    return nn.functional.cross_entropy(logits, labels)


def encode_frame(model, inputs: Dict):
    """model.encode on one frame's inputs as data.frame_inputs builds them."""
    return model.encode(inputs["points"], inputs["neighbors"], inputs["subsampling"], inputs["upsampling"],
                        inputs["image"], inputs["K"], inputs["T_cam_points"])


def total_loss(model, sample: Dict, cfg: Dict):
    a, b = encode_frame(model, sample["source"]), encode_frame(model, sample["target"])
    fa, fb = model.attend(a, b)
    lc = cfg["loss"]
    overlap = superpoint_overlap(a, b, sample["T"], lc["positive_radius"])
    coarse = circle_loss(fa, fb, overlap, lc)
    fine = fine_loss(model, a, b, sample["T"], overlap, lc)
    terms = {"coarse": coarse, "fine": fine}
    loss = coarse + fine
    if model.image_branch:
        cmc = 0.5 * (cross_modal_loss(model, a, lc["temperature"]) + cross_modal_loss(model, b, lc["temperature"]))
        terms["cross_modal"] = cmc
        loss = loss + lc["cross_modal_weight"] * cmc
    terms["total"] = loss
    return loss, terms, (a, b)
