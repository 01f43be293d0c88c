"""KPConv-FPN point encoder (rigid kernel points), TorchScript-friendly.

Inputs are the pyramid built by the C++ core (cmhanet_py.build_pyramid): per
stage points and neighbour / subsampling / upsampling index lists padded with
the size of the support set they index."""
import math
from typing import List, Tuple

import torch
from torch import nn

# A KPConv's geometry over one neighbour set, kept sparse (about 5 % of the
# (query, neighbour, kernel point) weights are non-zero): for each non-zero weight
# the row (support point * K + kernel point) of the kernel features it takes and the
# weight; where each query's weights start; each query's count of real neighbours.
# It depends on the points alone, so the convolutions that share a neighbour set
# share it (KPConvFPN: the three at stage 0).
Influence = Tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]


def kernel_points(count: int) -> torch.Tensor:
    """One point at the centre and the rest spread over the unit sphere
    (Fibonacci lattice): a deterministic, well-spread rigid kernel."""
    points = [[0.0, 0.0, 0.0]]
    n = count - 1
    golden = math.pi * (3.0 - math.sqrt(5.0))
    for i in range(n):
        y = 1.0 - 2.0 * (i + 0.5) / n
        r = math.sqrt(max(0.0, 1.0 - y * y))
        points.append([math.cos(golden * i) * r, y, math.sin(golden * i) * r])
    return torch.tensor(points, dtype=torch.float32) * 0.66  # inside the neighbourhood ball


def gather(features: torch.Tensor, indices: torch.Tensor) -> torch.Tensor:
    """features (N, C), indices (M, H) with padding index N -> (M, H, C), padded rows zero."""
    padded = torch.cat([features, torch.zeros_like(features[:1])], dim=0)
    return padded[indices]


class PointGroupNorm(nn.GroupNorm):
    """GroupNorm over all points of a cloud: x (N, C) is one sample of C channels
    and N positions. Same parameters (and state_dict keys) as nn.GroupNorm."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = nn.functional.group_norm(x.transpose(0, 1).unsqueeze(0), self.num_groups, self.weight, self.bias, self.eps)
        return y.squeeze(0).transpose(0, 1)  # nn.GroupNorm.forward's call; TorchScript has no super()


class KPConv(nn.Module):
    def __init__(self, in_dim: int, out_dim: int, num_kernel_points: int, radius: float, sigma: float):
        super().__init__()
        self.register_buffer("kernel", kernel_points(num_kernel_points) * radius)
        self.weights = nn.Parameter(torch.empty(num_kernel_points, in_dim, out_dim))
        nn.init.kaiming_uniform_(self.weights, a=math.sqrt(5))
        self.sigma = sigma
        self.out_dim = out_dim

    def influence(self, q_points: torch.Tensor, s_points: torch.Tensor, neighbors: torch.Tensor) -> Influence:
        """Each neighbour's weight for each kernel point, 1 - distance / sigma, clamped at
        0 (padding neighbours sit far away and weigh 0)."""
        far = torch.full_like(s_points[:1], 1e6)
        s_padded = torch.cat([s_points, far], dim=0)
        offsets = s_padded[neighbors] - q_points.unsqueeze(1)  # (M, H, 3)
        m, h, k = neighbors.shape[0], neighbors.shape[1], self.kernel.shape[0]
        dist = torch.cdist(offsets.reshape(m * h, 3), self.kernel).reshape(m, h * k)
        weights = torch.clamp(1.0 - dist / self.sigma, min=0.0)
        nonzero = weights.nonzero()  # row-major: grouped by query
        rows, cols = nonzero[:, 0], nonzero[:, 1]
        neighbor = neighbors.reshape(-1)[rows * h + torch.div(cols, k, rounding_mode="floor")]
        counts = torch.bincount(rows, minlength=m)
        valid = (neighbors < s_points.shape[0]).sum(1, keepdim=True).clamp(min=1).float()
        return neighbor * k + cols % k, weights[rows, cols], counts.cumsum(0) - counts, valid

    def aggregate(self, s_feats: torch.Tensor, influence: Influence) -> torch.Tensor:
        """sum over neighbours and kernel points of weight * (feature @ W[kernel point]),
        over the real neighbours: the support features go through every kernel point's
        W in one matmul, and embedding_bag sums the weighted rows each query takes.
        The dense form (a (K, H) x (H, C) product per query) costs per-query calls that
        made the KPConvs most of the encoder's time on 2 cores."""
        rows, weights, starts, valid = influence
        k, c, d = self.weights.shape[0], self.weights.shape[1], self.weights.shape[2]
        kernel_feats = torch.matmul(s_feats, self.weights.permute(1, 0, 2).reshape(c, k * d)).reshape(-1, d)
        out = nn.functional.embedding_bag(rows, kernel_feats, starts, mode="sum", per_sample_weights=weights)
        return out / valid

    def forward(self, q_points: torch.Tensor, s_points: torch.Tensor, s_feats: torch.Tensor,
                neighbors: torch.Tensor) -> torch.Tensor:
        return self.aggregate(s_feats, self.influence(q_points, s_points, neighbors))


class UnaryBlock(nn.Module):
    def __init__(self, in_dim: int, out_dim: int, activation: bool = True):
        super().__init__()
        self.linear = nn.Linear(in_dim, out_dim)
        self.norm = PointGroupNorm(min(8, out_dim), out_dim)
        self.activation = activation

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.norm(self.linear(x))
        return nn.functional.leaky_relu(x, 0.1) if self.activation else x


class ConvBlock(nn.Module):
    """KPConv + GroupNorm + LeakyReLU: the stem, as in KPConv-FPN / GeoTransformer.
    Fed the constant input feature, a KPConv returns the point layout around each
    point seen through its kernel, which differs from point to point. A Linear of a
    constant is the same at every point, and the per-channel normalisation after it
    scaled rounding noise up to O(1): features that changed with the BLAS."""

    def __init__(self, in_dim: int, out_dim: int, num_kernel_points: int, radius: float, sigma: float):
        super().__init__()
        self.conv = KPConv(in_dim, out_dim, num_kernel_points, radius, sigma)
        self.norm = PointGroupNorm(min(8, out_dim), out_dim)

    def forward(self, feats: torch.Tensor, influence: Influence) -> torch.Tensor:
        x = self.conv.aggregate(feats, influence)
        return nn.functional.leaky_relu(self.norm(x), 0.1)


class LinearStem(nn.Module):
    """The first models' stem: a Linear of the constant input, then GroupNorm."""

    def __init__(self, out_dim: int):
        super().__init__()
        self.linear = nn.Linear(1, out_dim)
        self.norm = PointGroupNorm(min(8, out_dim), out_dim)

    def forward(self, feats: torch.Tensor, influence: Influence) -> torch.Tensor:
        x = self.norm(self.linear(feats))
        return nn.functional.leaky_relu(x, 0.1)


class ResidualBlock(nn.Module):
    """KPConv bottleneck residual block; strided when it maps stage s to s+1."""

    def __init__(self, in_dim: int, out_dim: int, num_kernel_points: int, radius: float, sigma: float,
                 strided: bool):
        super().__init__()
        mid = max(out_dim // 4, 8)
        self.reduce = UnaryBlock(in_dim, mid)
        self.conv = KPConv(mid, mid, num_kernel_points, radius, sigma)
        self.conv_norm = PointGroupNorm(min(8, mid), mid)
        self.expand = UnaryBlock(mid, out_dim, activation=False)
        self.shortcut = UnaryBlock(in_dim, out_dim, activation=False) if in_dim != out_dim else nn.Identity()
        self.strided = strided

    def forward(self, s_feats: torch.Tensor, neighbors: torch.Tensor, influence: Influence) -> torch.Tensor:
        """influence: self.conv's over `neighbors` (queries on this block's output stage)."""
        x = self.reduce(s_feats)
        x = self.conv.aggregate(x, influence)
        x = nn.functional.leaky_relu(self.conv_norm(x), 0.1)
        x = self.expand(x)
        shortcut = s_feats
        if self.strided:  # max-pool the input over the neighbourhood
            shortcut = gather(s_feats, neighbors).max(dim=1)[0]
        return nn.functional.leaky_relu(x + self.shortcut(shortcut), 0.1)


class KPConvFPN(nn.Module):
    """Encoder: one (strided) residual block and one plain one per stage.
    Decoder: nearest upsampling + skip + unary, from the coarsest stage down to
    `dense_stage`. Returns (coarse features at the last stage, dense features)."""

    def __init__(self, dims: List[int], dense_dim: int, voxel: float, radius_factor: float, sigma: float,
                 num_kernel_points: int, dense_stage: int, kpconv_stem: bool = True):
        super().__init__()
        self.num_stages = len(dims)
        self.dense_stage = dense_stage
        # Older model files carry a linear stem; it stays so that they still load
        # (export, ablations, the parity test).
        self.stem = (ConvBlock(1, dims[0], num_kernel_points, radius_factor * voxel, sigma * voxel)
                     if kpconv_stem else LinearStem(dims[0]))
        down, same = [], []
        for s, dim in enumerate(dims):
            voxel_s = voxel * (2 ** s)
            radius = radius_factor * voxel_s
            kp_sigma = sigma * voxel_s
            if s == 0:
                down.append(ResidualBlock(dims[0], dim, num_kernel_points, radius, kp_sigma, False))
            else:
                # strided: queries on stage s, support on stage s-1 (its radius)
                down.append(ResidualBlock(dims[s - 1], dim, num_kernel_points, radius / 2, kp_sigma / 2, True))
            same.append(ResidualBlock(dim, dim, num_kernel_points, radius, kp_sigma, False))
        self.down = nn.ModuleList(down)
        self.same = nn.ModuleList(same)
        stage0 = [down[0].conv, same[0].conv] + ([self.stem.conv] if kpconv_stem else [])
        assert all(torch.equal(c.kernel, down[0].conv.kernel) and c.sigma == down[0].conv.sigma for c in stage0)
        ups = []
        for s in range(self.num_stages - 2, dense_stage - 1, -1):
            ups.append(UnaryBlock(dims[s + 1] + dims[s], dims[s]))
        self.ups = nn.ModuleList(ups)
        self.dense_head = nn.Linear(dims[dense_stage], dense_dim)

    def forward(self, points: List[torch.Tensor], neighbors: List[torch.Tensor], subsampling: List[torch.Tensor],
                upsampling: List[torch.Tensor]):
        # The stem, down[0] and same[0] convolve over the same neighbours with equal
        # kernels (__init__): one geometry for the three.
        stage0 = self.down[0].conv.influence(points[0], points[0], neighbors[0])
        feats = self.stem(torch.ones_like(points[0][:, :1]), stage0)
        skips: List[torch.Tensor] = []
        s = 0
        for down, same in zip(self.down, self.same):
            if s == 0:
                feats = down(feats, neighbors[0], stage0)
                feats = same(feats, neighbors[0], stage0)
            else:
                strided = down.conv.influence(points[s], points[s - 1], subsampling[s - 1])
                feats = down(feats, subsampling[s - 1], strided)
                feats = same(feats, neighbors[s], same.conv.influence(points[s], points[s], neighbors[s]))
            skips.append(feats)
            s += 1
        coarse = feats
        x = feats
        s = self.num_stages - 2
        for up in self.ups:
            nearest = upsampling[s][:, 0]
            x = up(torch.cat([gather(x, nearest.unsqueeze(1)).squeeze(1), skips[s]], dim=1))
            s -= 1
        return coarse, self.dense_head(x)
