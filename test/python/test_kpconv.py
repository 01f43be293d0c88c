"""KPConv's sparse aggregation (training/kpconv.py) against the dense formula it
replaced, on the pyramid of a shipped frame: same values and same gradients."""
import sys

import numpy as np
import torch
import yaml

from conftest import ROOT

sys.path.insert(0, str(ROOT))
from training.data import FrameLoader, frame_inputs  # noqa: E402
from training.kpconv import KPConv, gather  # noqa: E402

torch.set_num_threads(2)


def dense_kpconv(conv: KPConv, q_points, s_points, s_feats, neighbors):
    """The dense form: per query a (K, H) x (H, C) product, then the kernel weights."""
    s_padded = torch.cat([s_points, torch.full_like(s_points[:1], 1e6)], dim=0)
    offsets = s_padded[neighbors] - q_points.unsqueeze(1)
    m, h = neighbors.shape
    dist = torch.cdist(offsets.reshape(m * h, 3), conv.kernel).reshape(m, h, -1)
    influence = torch.clamp(1.0 - dist / conv.sigma, min=0.0)
    weighted = torch.matmul(influence.transpose(1, 2), gather(s_feats, neighbors))
    out = torch.einsum("mkc,kcd->md", weighted, conv.weights)
    return out / (neighbors < s_points.shape[0]).sum(1, keepdim=True).clamp(min=1).float()


def shipped_pyramid(data):
    cfg = yaml.safe_load(open(ROOT / "training" / "config.yaml"))
    loader = FrameLoader(str(data))
    depth, color = loader.load(100)
    return frame_inputs(depth, color, loader.K, np.eye(4), cfg), cfg


def test_sparse_aggregation_is_the_dense_kpconv_with_the_same_gradients(data):
    inputs, cfg = shipped_pyramid(data)
    voxel = float(cfg["pyramid"]["voxel"])
    torch.manual_seed(0)
    points, neighbors, subsampling = inputs["points"], inputs["neighbors"], inputs["subsampling"]
    # A stage-0 convolution and a strided one (queries on stage 1, support on stage 0).
    for q, s, nbr in [(points[0], points[0], neighbors[0]), (points[1], points[0], subsampling[0])]:
        conv = KPConv(16, 16, 15, 2.5 * voxel, voxel)
        feats = torch.randn(s.shape[0], 16, requires_grad=True)
        sparse = conv(q, s, feats, nbr)
        dense = dense_kpconv(conv, q, s, feats, nbr)
        assert sparse.shape == dense.shape == (q.shape[0], 16)
        assert (dense.abs() > 1e-3).float().mean() > 0.5  # most neighbourhoods reach a kernel point
        assert torch.allclose(sparse, dense, rtol=1e-4, atol=1e-6)
        upstream = torch.randn_like(dense)
        (g_sparse,) = torch.autograd.grad((sparse * upstream).sum(), feats)
        (g_dense,) = torch.autograd.grad((dense * upstream).sum(), feats)
        assert torch.allclose(g_sparse, g_dense, rtol=1e-4, atol=1e-6)

