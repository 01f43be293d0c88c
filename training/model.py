"""CMHANet: KPConv-FPN + ResUNet encoders, hybrid attention, superpoint and
dense matching. `encode` runs once per frame (its output can be cached, e.g.
for a keyframe); `match` takes two encodings and returns weighted
correspondences grouped by superpoint pair, for LGR."""
from typing import Dict, List, Tuple

import torch
from torch import nn

from .attention import HybridAttention
from .image_encoder import ResUNet
from .kpconv import KPConvFPN, gather
from .matching import DenseMatching, SuperpointMatching


class CMHANet(nn.Module):
    def __init__(self, cfg: Dict):
        super().__init__()
        m, p, mt = cfg["model"], cfg["pyramid"], cfg["matching"]
        self.dense_stage = int(p["dense_stage"])
        self.patch_size = int(m["patch_size"])
        self.image_width = int(cfg["image"]["width"])
        self.image_height = int(cfg["image"]["height"])
        self.image_branch = bool(m["image_branch"])
        self.hybrid_attention = bool(m["hybrid_attention"])
        # Model files without the key (older exports): aggregation on.
        self.aggregation_attention = bool(m.get("aggregation_attention", True))
        self.cross_geometry = bool(m.get("cross_geometry", False))
        self.hidden = int(m["hidden_dim"])
        self.backbone = KPConvFPN(m["backbone_dims"], int(m["dense_dim"]), float(p["voxel"]),
                                  float(p["radius_factor"]), float(m["kpconv_sigma"]),
                                  int(m["kpconv_kernel_points"]), self.dense_stage,
                                  m.get("stem", "linear") == "kpconv")
        self.superpoint_proj = nn.Linear(m["backbone_dims"][-1], self.hidden)
        self.image_encoder = ResUNet(m["image_dims"], int(m["image_dim"]))
        self.token_proj = nn.Linear(int(m["image_dim"]), self.hidden)
        self.attention = HybridAttention(self.hidden, int(m["num_heads"]), int(m["rounds"]), float(m["sigma_d"]),
                                         float(m["sigma_a"]), int(m["angle_k"]), self.image_branch,
                                         self.aggregation_attention, self.cross_geometry)
        self.superpoint_matching = SuperpointMatching(int(mt["superpoint_matches"]), int(mt["sinkhorn_iterations"]),
                                                      float(cfg["loss"]["temperature"]))
        self.dense_matching = DenseMatching(int(mt["sinkhorn_iterations"]), int(mt["fine_topk"]),
                                            float(mt["fine_confidence"]))
        # Heads of the cross-modal contrastive loss (training only).
        self.geometry_head = nn.Linear(self.hidden, self.hidden)
        self.image_head = nn.Linear(self.hidden, self.hidden)

    def patches(self, dense_points: torch.Tensor, superpoints: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        """Every dense point belongs to its nearest superpoint; a patch holds up to
        patch_size of a superpoint's points, nearest first. -> indices (M, T), mask (M, T)."""
        dist = torch.cdist(superpoints, dense_points)  # (M, N)
        owner = dist.argmin(dim=0)  # (N,)
        own = owner.unsqueeze(0) == torch.arange(superpoints.shape[0], device=dist.device).unsqueeze(1)
        dist = dist.masked_fill(~own, 1e6)
        k = min(self.patch_size, dense_points.shape[0])
        d, idx = dist.topk(k, dim=1, largest=False)
        mask = d < 1e5
        return idx.masked_fill(~mask, dense_points.shape[0]), mask

    def image_samples(self, image: torch.Tensor, K: torch.Tensor, T_cam_points: torch.Tensor,
                      patch_points: torch.Tensor,
                      patch_mask: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Image features sampled at the pixels of each superpoint's patch points
        (M, T, image_dim), those pixels (M, T, 2, normalised to [0, 1]) and a validity
        mask: points behind the camera or outside the image are masked out."""
        h0, w0 = image.shape[1], image.shape[2]
        small = nn.functional.interpolate(image.unsqueeze(0), size=(self.image_height, self.image_width),
                                          mode="area")
        fmap = self.image_encoder(small)  # (1, C, h, w)
        cam = torch.matmul(patch_points, T_cam_points[:3, :3].t()) + T_cam_points[:3, 3]
        z = cam[:, :, 2]
        in_front = z > 1e-3
        zs = torch.where(in_front, z, torch.ones_like(z))
        u = (K[0, 0] * cam[:, :, 0] / zs + K[0, 2]) / w0  # normalised [0, 1]
        v = (K[1, 1] * cam[:, :, 1] / zs + K[1, 2]) / h0
        inside = (u >= 0) & (u < 1) & (v >= 0) & (v < 1)
        mask = patch_mask & in_front & inside
        grid = torch.stack([u * 2 - 1, v * 2 - 1], dim=-1).unsqueeze(0)  # (1, M, T, 2)
        sampled = nn.functional.grid_sample(fmap, grid, mode="bilinear", align_corners=False)  # (1, C, M, T)
        return sampled[0].permute(1, 2, 0).contiguous(), torch.stack([u, v], dim=-1), mask

    def tokens(self, enc: Dict[str, torch.Tensor]) -> torch.Tensor:
        """The patch image tokens (M, T, hidden) of an encoding with the image branch."""
        return self.token_proj(enc["image_samples"])

    @torch.jit.export
    def encode(self, points: List[torch.Tensor], neighbors: List[torch.Tensor], subsampling: List[torch.Tensor],
               upsampling: List[torch.Tensor], image: torch.Tensor, K: torch.Tensor,
               T_cam_points: torch.Tensor) -> Dict[str, torch.Tensor]:
        coarse, dense = self.backbone(points, neighbors, subsampling, upsampling)
        superpoints = points[len(points) - 1]
        dense_points = points[self.dense_stage]
        patch_idx, patch_mask = self.patches(dense_points, superpoints)
        out = {"superpoints": superpoints, "superpoint_feats": self.superpoint_proj(coarse),
               "dense_points": dense_points, "dense_feats": dense, "patch_idx": patch_idx,
               "patch_mask": patch_mask}
        # A keyframe's cached encoding keeps no tensor that match can derive (the
        # (M, M, 32) geometric embedding alone is several MB); frame_memory() rebuilds
        # what the attention reads in match, by the same operations on the same inputs,
        # from the superpoints, the image samples and their pixels (~1 MB kept; the
        # image keys and values themselves are never built).
        if self.image_branch:
            samples, pixels, token_mask = self.image_samples(image, K, T_cam_points, gather(dense_points, patch_idx),
                                                             patch_mask)
            out.update({"image_samples": samples, "image_pixels": pixels, "token_mask": token_mask})
        return out

    def frame_memory(self, enc: Dict[str, torch.Tensor]) -> Dict[str, torch.Tensor]:
        """The attention's per-frame inputs that encode does not keep: the geometric
        embedding, the cross-attention's position offsets (model.cross_geometry) and,
        with the image branch, the aggregation layers' query offsets and
        the token features (HybridAttention.image_memory).
        What the encoding already holds is used as it is (a test swaps one in)."""
        if not self.hybrid_attention:
            return enc
        memory = enc.copy()
        if "geometry" not in enc:
            memory["geometry"] = self.attention.embedding(enc["superpoints"])
        if self.attention.cross_geometry and "cross_offsets" not in enc:
            memory["cross_offsets"] = self.attention.cross_offsets(enc["superpoints"])
        if self.attention.image_branch and "token_features" not in enc:
            memory.update(self.attention.image_memory(enc["superpoints"], enc["image_pixels"], enc["image_samples"]))
        return memory

    @torch.jit.export
    def memory(self, enc: Dict[str, torch.Tensor]) -> Dict[str, torch.Tensor]:
        """The encoding with its frame memory (frame_memory): the C++ runtime calls this
        once per frame, after encode, so that no match builds the same frame's memory
        again (several ms a frame), and drops it again from a keyframe it
        keeps for later (~10 MB a frame against ~1 MB)."""
        return self.frame_memory(enc)

    def attend(self, a: Dict[str, torch.Tensor], b: Dict[str, torch.Tensor]) -> Tuple[torch.Tensor, torch.Tensor]:
        fa, fb = a["superpoint_feats"], b["superpoint_feats"]
        if self.hybrid_attention:
            fa, fb = self.attention(fa, self.frame_memory(a), fb, self.frame_memory(b), self.token_proj.weight,
                                    self.token_proj.bias)
        return nn.functional.normalize(fa, dim=1), nn.functional.normalize(fb, dim=1)

    def patch_features(self, enc: Dict[str, torch.Tensor],
                       nodes: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        idx = enc["patch_idx"][nodes]
        feats = nn.functional.normalize(gather(enc["dense_feats"], idx), dim=2)
        return feats, enc["patch_mask"][nodes], idx

    def forward(self, points: List[torch.Tensor], neighbors: List[torch.Tensor], subsampling: List[torch.Tensor],
                upsampling: List[torch.Tensor], image: torch.Tensor, K: torch.Tensor,
                T_cam_points: torch.Tensor) -> Dict[str, torch.Tensor]:
        return self.encode(points, neighbors, subsampling, upsampling, image, K, T_cam_points)

    @torch.jit.export
    def match(self, a: Dict[str, torch.Tensor], b: Dict[str, torch.Tensor]) -> Dict[str, torch.Tensor]:
        """Correspondences source (a) -> target (b): points, confidences, superpoint-pair group."""
        fa, fb = self.attend(a, b)
        rows, cols, scores = self.superpoint_matching(fa, fb)
        a_feats, a_mask, a_idx = self.patch_features(a, rows)
        b_feats, b_mask, b_idx = self.patch_features(b, cols)
        log_z = self.dense_matching.log_assignment(a_feats, a_mask, b_feats, b_mask)
        pair, r, c, conf = self.dense_matching.correspondences(log_z, a_mask, b_mask)
        a_pts = gather(a["dense_points"], a_idx)[pair, r]
        b_pts = gather(b["dense_points"], b_idx)[pair, c]
        return {"source": a_pts, "target": b_pts, "weight": conf, "group": pair,
                "superpoint_rows": rows, "superpoint_cols": cols, "superpoint_scores": scores}
