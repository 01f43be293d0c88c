"""Hybrid attention: geometric self-attention (distance and angle embeddings in
the key), geometric aggregation-attention (superpoints query the image features
at their patch pixels, with 3-D and 2-D positional embeddings; invalid pixels
are masked out) and cross-attention between source and target (optionally with
the paper's geometric term: absolute 3-D position embeddings in its queries and
keys, model.cross_geometry)."""
import math
from typing import Dict, List, Optional, Tuple

import torch
from torch import nn


def frequencies(half: int, device: torch.device) -> torch.Tensor:
    """(half,) the sinusoids' frequencies, 1 down to 10000^(-(half - 1) / half)."""
    return torch.exp(torch.arange(half, dtype=torch.float32, device=device) * (-math.log(10000.0) / half))


def sinusoidal(x: torch.Tensor, dim: int) -> torch.Tensor:
    """x (...) -> (..., dim) sin/cos embedding."""
    half = dim // 2
    angles = x.unsqueeze(-1) * frequencies(half, x.device)
    return torch.cat([torch.sin(angles), torch.cos(angles)], dim=-1)


def position_embedding(coords: torch.Tensor, dim: int, scale: float) -> torch.Tensor:
    """coords (..., c) -> (..., dim): a sinusoidal embedding per coordinate, concatenated, zero-padded."""
    c = coords.shape[-1]
    per = (dim // c) // 2 * 2
    parts = sinusoidal(coords * scale, per)  # (..., c, per)
    shape = list(coords.shape[:-1])
    shape.append(c * per)
    flat = parts.reshape(shape)
    return nn.functional.pad(flat, (0, dim - c * per))


class GeometricEmbedding(nn.Module):
    """E_ij = E^D_ij W_D + max_r E^A_ijr W_A over the angle_k nearest neighbours of i.

    With one reference neighbour (angle_k <= 1) there is no max and E is linear in
    the raw sinusoids, so forward() returns those (M, 2 raw_dim, M) and the
    attention layers fold W_D, W_A into their key projection (key_projection()):
    the same scores without ever building the (M, M, dim) tensors, which cost
    about a third of the encoder's time on a 2-core CPU (~250 superpoints)."""

    def __init__(self, dim: int, sigma_d: float, sigma_a_deg: float, angle_k: int, raw_dim: int = 16):
        super().__init__()
        self.dim = dim
        self.raw_dim = raw_dim  # sinusoid width before the projections (speed)
        self.sigma_d = sigma_d
        self.factor_a = 180.0 / (sigma_a_deg * math.pi)
        self.angle_k = angle_k
        self.linear = angle_k <= 1
        self.proj_d = nn.Linear(raw_dim, dim)
        self.proj_a = nn.Linear(raw_dim, dim)

    def angles(self, points: torch.Tensor, dist: torch.Tensor, k: int) -> List[torch.Tensor]:
        """(M, M) angles between p_j - p_i and each of the k reference vectors r = p_r - p_i.

        From dot products alone, in float64: cos ~ r . (p_j - p_i) and, by Lagrange's
        identity, sin ~ |r x (p_j - p_i)| = sqrt(|r|^2 |p_j - p_i|^2 - (r . (p_j - p_i))^2).
        The same angles as the (M, M, 3) cross product (to 2e-5 rad) at a quarter of the
        memory traffic; float64 keeps the difference of squares exact enough where
        p_j - p_i is nearly along r."""
        m = points.shape[0]
        knn = dist.topk(k + 1, dim=1, largest=False)[1][:, 1:]  # (M, k), skip itself
        p = points.double()
        gram = torch.matmul(p, p.t())
        sq = gram.diagonal()
        anchor_sq = (sq.unsqueeze(1) + sq.unsqueeze(0) - 2.0 * gram).clamp_min(0.0)  # |p_j - p_i|^2
        self_pair = torch.eye(m, dtype=torch.bool, device=points.device)
        out: List[torch.Tensor] = []
        for r in range(k):
            ref = p[knn[:, r]] - p  # (M, 3)
            cos = torch.matmul(ref, p.t()) - (ref * p).sum(1, keepdim=True)  # r_i . (p_j - p_i)
            cos = cos.masked_fill(self_pair, 0.0)  # p_i - p_i: exactly 0, as the cross product has it
            sin_sq = ((ref * ref).sum(1, keepdim=True) * anchor_sq - cos * cos).clamp_min(0.0)
            out.append(torch.atan2(torch.sqrt(sin_sq), cos).float())
        return out

    def raw_sinusoids(self, dist: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
        """(M, 2 raw_dim, M) = [sinusoidal(dist / sigma_d), sinusoidal(angle * factor_a)] as
        one sin pass over the whole tensor (cos x = sin(x + pi / 2)): sin and cos are scalar
        here (1.5 ns an element), and the four halves and two concatenations were ~2/5
        of the embedding's time. The same values to float rounding of the phase (2e-6)."""
        half = self.raw_dim // 2
        freq = frequencies(half, dist.device)
        both = torch.cat([freq, freq])
        scale = torch.stack([both / self.sigma_d, both * self.factor_a]).unsqueeze(-1)  # (2, raw_dim, 1)
        phase = torch.cat([torch.zeros(half, device=dist.device), torch.full([half], math.pi / 2, device=dist.device)])
        phases = torch.addcmul(phase.unsqueeze(-1), torch.stack([dist, angle], dim=1).unsqueeze(2), scale)  # (M, 2, raw_dim, M)
        return torch.sin(phases).reshape(dist.shape[0], 2 * self.raw_dim, dist.shape[1])

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """(M, G, M): E_ij (or with one reference neighbour its raw sinusoids) at [i, :, j],
        the key index last, as the self-attention's batched product reads it fastest."""
        dist = torch.cdist(points, points)  # (M, M)
        k = min(self.angle_k, points.shape[0] - 1)
        angles = self.angles(points, dist, k) if k > 0 else []
        if self.linear:
            if k > 0:
                return self.raw_sinusoids(dist, angles[0])
            return torch.cat([sinusoidal(dist / self.sigma_d, self.raw_dim),
                              torch.zeros(dist.shape[0], dist.shape[1], self.raw_dim, device=dist.device)],
                             dim=-1).transpose(1, 2).contiguous()
        embedding = self.proj_d(sinusoidal(dist / self.sigma_d, self.raw_dim))
        # One reference neighbour at a time and an elementwise running maximum:
        # the same max over r as one (M, M, k, D) tensor, without its slow reduction.
        best = torch.empty(0)
        for r, angle in enumerate(angles):
            angle_embedding = self.proj_a(sinusoidal(angle * self.factor_a, self.raw_dim))
            best = angle_embedding if r == 0 else torch.maximum(best, angle_embedding)
        embedding = embedding + best if k > 0 else embedding
        return embedding.transpose(1, 2).contiguous()

    def key_projection(self) -> torch.Tensor:
        """W (dim, G) with E = forward(points) W^T + b. The bias b is left out: the
        self-attention's scores do not depend on it (AttentionLayer.self_attention)."""
        if self.linear:
            return torch.cat([self.proj_d.weight, self.proj_a.weight], dim=1)
        return torch.eye(self.dim, device=self.proj_d.weight.device)


class AttentionLayer(nn.Module):
    """Multi-head attention + residual + LayerNorm + feed-forward."""

    def __init__(self, dim: int, heads: int):
        super().__init__()
        self.heads = heads
        self.dim = dim
        self.q = nn.Linear(dim, dim)
        self.k = nn.Linear(dim, dim)
        self.v = nn.Linear(dim, dim)
        self.g = nn.Linear(dim, dim)  # pairwise (self) or positional (aggregation) embedding projection
        self.f = nn.Linear(dim, dim)  # key-side positional projection (aggregation)
        self.out = nn.Linear(dim, dim)
        self.norm1 = nn.LayerNorm(dim)
        self.ffn = nn.Sequential(nn.Linear(dim, 2 * dim), nn.ReLU(), nn.Linear(2 * dim, dim))
        self.norm2 = nn.LayerNorm(dim)

    def split(self, x: torch.Tensor) -> torch.Tensor:  # (N, D) -> (H, N, D/H)
        return x.reshape(x.shape[0], self.heads, self.dim // self.heads).transpose(0, 1)

    def finish(self, x: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        x = self.norm1(x + self.out(context))
        return self.norm2(x + self.ffn(x))

    def self_attention(self, x: torch.Tensor, pairwise: Optional[torch.Tensor],
                       pairwise_weight: torch.Tensor) -> torch.Tensor:
        """x (M, D); the pairwise embedding E = pairwise (M, G, M) pairwise_weight^T + b
        is added to the key (geometric self-attention). Its bias b adds q_i . W_g b to
        every score of query i alike, which a softmax row ignores: it is not needed."""
        h, d = self.heads, self.dim // self.heads
        # The query scaled by 1/sqrt(d) up front: every score term is linear in it, and
        # an (H, M, M) pass fewer.
        q = self.split(self.q(x) * (1.0 / math.sqrt(d)))
        k, v = self.split(self.k(x)), self.split(self.v(x))  # (H, M, d)
        if pairwise is None:
            scores = torch.matmul(q, k.transpose(-1, -2))
        else:
            # q . E W_g^T per head, as (W^T W_g,h^T q) . pairwise: no (M, M, D) projection
            w = torch.matmul(self.g.weight, pairwise_weight).reshape(h, d, pairwise.shape[1])  # (H, d, G)
            q_e = torch.matmul(q, w)  # (H, M, G)
            # No bias term (docstring): an (H, M, M) pass fewer.
            # (M, H, G) x (M, G, N): one batched product, with pairwise in the layout the
            # frame memory builds it in, so that each of its M products is a wide one
            # (the (M, N, G) x (M, G, H) form is slower at 300 superpoints); q k^T
            # is added into it by the GEMM itself (baddbmm).
            geometric = torch.bmm(q_e.transpose(0, 1), pairwise).transpose(0, 1)
            scores = torch.baddbmm(geometric, q, k.transpose(-1, -2))
        attn = torch.softmax(scores, dim=-1)
        context = torch.matmul(attn, v).transpose(0, 1).reshape(x.shape[0], self.dim)
        return self.finish(x, context)

    def cross_attention(self, x: torch.Tensor, memory: torch.Tensor, x_offset: Optional[torch.Tensor] = None,
                        memory_offset: Optional[torch.Tensor] = None) -> torch.Tensor:
        """x (M, D) attends to memory (N, D). The offsets (E W_g, the paper's geometric
        term) are added to the query and to the key when given."""
        q, k = self.q(x), self.k(memory)
        if x_offset is not None and memory_offset is not None:
            q, k = q + x_offset, k + memory_offset
        q, k, v = self.split(q * (1.0 / math.sqrt(self.dim // self.heads))), self.split(k), self.split(self.v(memory))
        attn = torch.softmax(torch.matmul(q, k.transpose(-1, -2)), dim=-1)
        context = torch.matmul(attn, v).transpose(0, 1).reshape(x.shape[0], self.dim)
        return self.finish(x, context)

    def aggregation_attention(self, x: torch.Tensor, query_offset: torch.Tensor, samples: torch.Tensor,
                              token_features: torch.Tensor, mask: torch.Tensor, token_weight: torch.Tensor,
                              token_bias: torch.Tensor) -> torch.Tensor:
        """Each superpoint (x (M, D)) attends to its own image tokens, with 3-D query
        offsets query_offset (M, D); mask (M, T) marks valid pixels. A superpoint
        without a valid pixel keeps its features (no fill value).

        The tokens are token_proj(samples) = samples token_weight^T + token_bias
        (samples (M, T, C)), keyed k(tokens) + f(token_pos) and valued v(tokens);
        token_features (M, T, C + D) is [samples, token_pos] (HybridAttention.image_memory).
        Those keys and values (M, T, D) are never built: the query is carried into the
        samples' and positions' own spaces instead (q . W x = (W^T q) . x), the key
        biases dropped (constant over a softmax row) and the value projection applied
        after the weighted sum. The same attention as the (M, T, D) form (to 1e-6) with
        a tenth of the products: building keys and values per frame would be a sixth
        of a match."""
        m = samples.shape[0]
        h, d = self.heads, self.dim // self.heads
        q = (self.q(x) + query_offset).reshape(m, h, d)
        # (H, d, C + D): the key projection of the samples (k after token_proj) beside f's.
        w_key = torch.cat([torch.matmul(self.k.weight, token_weight), self.f.weight], dim=1).reshape(h, d, -1)
        query = torch.bmm(q.transpose(0, 1), w_key).transpose(0, 1) * (1.0 / math.sqrt(d))  # (M, H, C + D)
        # The two products per superpoint as broadcast multiply-and-sum, not bmm: a batch
        # of M tiny matrices is a serial loop of M GEMM calls on the CPU, 2-4x slower.
        scores = (query.unsqueeze(2) * token_features.unsqueeze(1)).sum(-1)  # (M, H, T)
        scores = scores.masked_fill(~mask.unsqueeze(1), -1e9)
        attn = torch.softmax(scores, dim=-1) * mask.unsqueeze(1).float()
        pooled = (attn.unsqueeze(-1) * samples.unsqueeze(1)).sum(2)  # (M, H, C)
        w_v = torch.matmul(self.v.weight, token_weight).reshape(h, d, -1)  # (H, d, C)
        b_v = (torch.matmul(self.v.weight, token_bias) + self.v.bias).reshape(h, d)
        values = torch.bmm(pooled.transpose(0, 1), w_v.transpose(1, 2)).transpose(0, 1)  # (M, H, d)
        context = (values + attn.sum(-1, keepdim=True) * b_v).reshape(m, self.dim)
        has_pixels = mask.any(dim=1, keepdim=True).float()
        updated = self.finish(x, context)
        return has_pixels * updated + (1.0 - has_pixels) * x


class HybridAttention(nn.Module):
    def __init__(self, dim: int, heads: int, rounds: int, sigma_d: float, sigma_a: float, angle_k: int,
                 image_branch: bool, aggregation: bool = True, cross_geometry: bool = False):
        super().__init__()
        self.embedding = GeometricEmbedding(dim, sigma_d, sigma_a, angle_k)
        self.self_layers = nn.ModuleList([AttentionLayer(dim, heads) for _ in range(rounds)])
        self.aggregation_layers = nn.ModuleList([AttentionLayer(dim, heads) for _ in range(rounds)])
        self.cross_layers = nn.ModuleList([AttentionLayer(dim, heads) for _ in range(rounds)])
        # The superpoints attend to the image only when both are on: without the
        # aggregation the image still trains the geometry (the cross-modal loss).
        self.image_branch = image_branch and aggregation
        self.dim = dim
        # The paper's cross-attention term (E^P W_g in the query, E^Q W_g in the key,
        # one W_g per round for both frames). The two frames share no coordinates, so
        # E can only be each superpoint's absolute position in its own camera frame.
        # Zero-initialised: a model warm-started with it on begins as the one without.
        self.cross_geometry = cross_geometry
        self.cross_positions = nn.ModuleList([nn.Linear(dim, dim) for _ in range(rounds if cross_geometry else 0)])
        for layer in self.cross_positions:
            nn.init.zeros_(layer.weight)
            nn.init.zeros_(layer.bias)

    def point_positions(self, points: torch.Tensor) -> torch.Tensor:
        """(M, D): the absolute position embedding of superpoints in camera-frame
        coordinates (cm scale), the E^P of both the aggregation and the cross-attention."""
        return position_embedding(points, self.dim, 100.0)

    def cross_offsets(self, points: torch.Tensor) -> torch.Tensor:
        """(rounds, M, D): E W_g per round for superpoints in camera-frame coordinates."""
        positions = self.point_positions(points)
        return torch.stack([layer(positions) for layer in self.cross_positions])

    def image_memory(self, points: torch.Tensor, pixels: torch.Tensor, samples: torch.Tensor) -> Dict[str, torch.Tensor]:
        """The aggregation layers' per-frame inputs: the superpoints' 3-D query offsets,
        stacked over rounds (points: superpoints in camera-frame coordinates), and
        their tokens' features: the image samples (M, T, C) beside the 2-D embeddings
        of their pixels (M, T, 2, normalised)."""
        positions = self.point_positions(points)
        offsets = [layer.g(positions) for layer in self.aggregation_layers]
        token_pos = position_embedding(pixels, self.dim, 100.0)
        return {"image_query_offsets": torch.stack(offsets), "token_features": torch.cat([samples, token_pos], dim=2)}

    def forward(self, a: torch.Tensor, a_frame: Dict[str, torch.Tensor], b: torch.Tensor,
                b_frame: Dict[str, torch.Tensor], token_weight: torch.Tensor,
                token_bias: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
        """a, b: superpoint features; a_frame, b_frame: the frames' encodings (the
        geometric embedding and, with the image branch, image_memory and the image
        samples); token_weight, token_bias: the image samples' projection to tokens."""
        ea, eb = a_frame["geometry"], b_frame["geometry"]
        geometry_weight = self.embedding.key_projection()
        for r, (self_layer, aggregation_layer, cross_layer) in enumerate(
                zip(self.self_layers, self.aggregation_layers, self.cross_layers)):
            a = self_layer.self_attention(a, ea, geometry_weight)
            b = self_layer.self_attention(b, eb, geometry_weight)
            if self.image_branch:
                a = aggregation_layer.aggregation_attention(a, a_frame["image_query_offsets"][r],
                                                            a_frame["image_samples"], a_frame["token_features"],
                                                            a_frame["token_mask"], token_weight, token_bias)
                b = aggregation_layer.aggregation_attention(b, b_frame["image_query_offsets"][r],
                                                            b_frame["image_samples"], b_frame["token_features"],
                                                            b_frame["token_mask"], token_weight, token_bias)
            oa: Optional[torch.Tensor] = a_frame["cross_offsets"][r] if self.cross_geometry else None
            ob: Optional[torch.Tensor] = b_frame["cross_offsets"][r] if self.cross_geometry else None
            a, b = cross_layer.cross_attention(a, b, oa, ob), cross_layer.cross_attention(b, a, ob, oa)
        return a, b
