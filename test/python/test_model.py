"""The training package and the C++ runtime on shipped frames: one training
step, TorchScript export round trip, and C++/Python parity (features, top-k
superpoint pairs, transform)."""
import json
import subprocess
import sys
from typing import Dict

import numpy as np
import pytest
import torch
import yaml

from conftest import ROOT

sys.path.insert(0, str(ROOT))
from training.data import PairDataset, frame_inputs, FrameLoader  # noqa: E402
from training.export import export, load_checkpoint  # noqa: E402
from training.losses import encode_frame as encode, total_loss  # noqa: E402
from training.model import CMHANet  # noqa: E402
from training.registration import errors, local_to_global  # noqa: E402
from training.warm_start import warm_start  # noqa: E402

torch.set_num_threads(2)


@pytest.fixture(scope="module")
def cfg(data):
    c = yaml.safe_load(open(ROOT / "training" / "config.yaml"))
    c["data"]["sources"] = [{"frames": str(data), "pairs": str(data / "pairs.txt"), "max_frame": 699}]
    return c


def shipped_pair(data, i, j):
    pi, pj = (np.loadtxt(data / f"frame-{n:06d}.pose.txt") for n in (i, j))
    return (FrameLoader(str(data)), i, j, 0.9, np.linalg.inv(pj) @ pi)


def test_one_training_step_lowers_nothing_to_nan_and_moves_weights(cfg, data):
    torch.manual_seed(0)
    model = CMHANet(cfg)
    sample = PairDataset([shipped_pair(data, 100, 110)], cfg, augment=True, seed=3).sample(0)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    before = [p.detach().clone() for p in model.parameters()]
    loss, terms, _ = total_loss(model, sample, cfg)
    assert torch.isfinite(loss)
    assert {"coarse", "fine", "cross_modal"} <= set(terms)
    assert all(float(v) > 0 for v in terms.values())
    loss.backward()
    optimizer.step()
    moved = sum(not torch.equal(a, b) for a, b in zip(before, model.parameters()))
    assert moved > len(before) // 2


def test_probe_turns_the_source_by_exactly_its_angle(cfg, data):
    """training/probe.py and the turned held-in validation: the same pair, its source
    turned by 60 degrees about the camera, the ground truth turned with it."""
    pairs = [shipped_pair(data, 100, 110)]
    plain = PairDataset(pairs, cfg, augment=False).sample(0)
    turned = PairDataset(pairs, cfg, augment=False, probe_rotation_deg=60.0).sample(0)
    T_aug = torch.linalg.inv(turned["source"]["T_cam_points"])  # points <- camera
    rotation = T_aug[:3, :3]
    angle = torch.rad2deg(torch.arccos(torch.clamp((torch.trace(rotation) - 1) / 2, -1, 1)))
    assert abs(float(angle) - 60.0) < 1e-3
    torch.testing.assert_close(turned["T"] @ T_aug, plain["T"], atol=1e-5, rtol=1e-5)
    # About the camera's origin: the same points, turned.
    assert torch.allclose(turned["source"]["points"][0], plain["source"]["points"][0] @ rotation.T, atol=1e-4)


def test_probe_moves_only_the_absolute_positions_of_the_aggregation_attention(cfg, data):
    """training/probe.py --shift-pixels / --shift-positions: the pixel embeddings (pixels) or
    query offsets (3-D positions) change, the geometric embedding and the superpoints
    (registration) do not."""
    from training.probe import with_moved_positions
    torch.manual_seed(0)
    model = CMHANet(cfg).eval()
    sample = PairDataset([shipped_pair(data, 100, 110)], cfg, augment=False).sample(0)
    with torch.no_grad():
        enc = encode(model, sample["target"])
        plain = model.frame_memory(enc)
        same = with_moved_positions(model, enc, 0.0, 0.0)
        for pixels, positions, changed in ((0.25, 0.0, "token_features"), (0.0, 0.5, "image_query_offsets")):
            moved = with_moved_positions(model, enc, pixels, positions)
            assert not torch.allclose(moved[changed], plain[changed], atol=1e-4)
            torch.testing.assert_close(moved["geometry"], plain["geometry"])
            torch.testing.assert_close(moved["superpoints"], enc["superpoints"])
    torch.testing.assert_close(same["token_features"], plain["token_features"])


def test_ablation_switches_change_the_model(cfg, data):
    off = json.loads(json.dumps(cfg))
    off["model"]["image_branch"] = False
    sample = PairDataset([shipped_pair(data, 100, 110)], off, augment=False).sample(0)
    loss, terms, _ = total_loss(CMHANet(off), sample, off)
    assert "cross_modal" not in terms and torch.isfinite(loss)


def test_without_aggregation_the_image_trains_but_does_not_steer_the_features(cfg, data):
    """model.aggregation_attention false: the matched features no longer depend on the
    image (with it on they do), and the cross-modal loss still trains on it."""
    sample = PairDataset([shipped_pair(data, 100, 110)], cfg, augment=False).sample(0)
    blanked = {side: dict(sample[side], image=torch.zeros_like(sample[side]["image"]))
               for side in ("source", "target")}
    for aggregation in (True, False):
        variant = json.loads(json.dumps(cfg))
        variant["model"]["aggregation_attention"] = aggregation
        torch.manual_seed(6)
        model = CMHANet(variant).eval()
        with torch.no_grad():
            seen = model.attend(encode(model, sample["source"]), encode(model, sample["target"]))
            blind = model.attend(encode(model, blanked["source"]), encode(model, blanked["target"]))
            _, terms, _ = total_loss(model, sample, variant)
        differs = max(float((x - y).abs().max()) for x, y in zip(seen, blind))
        assert (differs > 1e-3) == aggregation, (aggregation, differs)
        assert "cross_modal" in terms and torch.isfinite(terms["cross_modal"])


def test_the_cross_geometry_term_starts_as_the_model_without_it_and_trains(cfg, data):
    """model.cross_geometry warm-started from a model without it: the same features at
    first (its W_g starts at zero), a training step moves every round's W_g, and with
    a W_g the features depend on where the target's superpoints sit in their frame."""
    sample = PairDataset([shipped_pair(data, 100, 110)], cfg, augment=False).sample(0)
    torch.manual_seed(6)
    plain = CMHANet(cfg).eval()
    variant_cfg = json.loads(json.dumps(cfg))
    variant_cfg["model"]["cross_geometry"] = True
    variant = CMHANet(variant_cfg)
    stages = int(cfg["pyramid"]["num_stages"])
    _, fresh = warm_start(variant, plain.state_dict(), stages, stages)
    assert fresh and all(k.startswith("attention.cross_positions.") for k in fresh), fresh
    variant.eval()
    with torch.no_grad():
        a, b = encode(plain, sample["source"]), encode(plain, sample["target"])
        same = [float((x - y).abs().max()) for x, y in zip(plain.attend(a, b), variant.attend(a, b))]
    assert max(same) < 1e-6, same

    def position_shift() -> float:
        """How far the features move when the target's superpoints move 0.5 m in its
        camera frame and nothing else does (the rest of its frame memory is kept from
        before, so only the cross-attention's offsets read the move)."""
        with torch.no_grad():
            a, b = encode(variant, sample["source"]), encode(variant, sample["target"])
            moved = variant.frame_memory(b)
            moved.pop("cross_offsets")
            moved["superpoints"] = b["superpoints"] + torch.tensor([0.5, 0.0, 0.0])
            return max(float((x - y).abs().max()) for x, y in zip(variant.attend(a, b), variant.attend(a, moved)))

    assert position_shift() < 1e-6
    variant.train()
    optimizer = torch.optim.SGD(variant.parameters(), lr=0.1)
    loss, _, _ = total_loss(variant, sample, variant_cfg)
    loss.backward()
    optimizer.step()
    assert all(float(layer.weight.abs().max()) > 0 for layer in variant.attention.cross_positions)
    with torch.no_grad():  # a W_g of trained size, to see that the offsets reach the features
        for layer in variant.attention.cross_positions:
            torch.nn.init.normal_(layer.weight, std=0.1)
    variant.eval()
    assert position_shift() > 1e-3


def test_folded_geometry_matches_the_projected_one(cfg, data):
    """With one angle neighbour the encoder caches the raw sinusoids and the keys
    fold the projections in: the same attention output as building the (M, M, D)
    embedding (compared before matching, whose top-k could flip on a 1e-6 tie)."""
    one = json.loads(json.dumps(cfg))
    one["model"]["angle_k"] = 1
    torch.manual_seed(4)
    folded = CMHANet(one).eval()
    projected = CMHANet(one).eval()
    projected.load_state_dict(folded.state_dict())
    projected.attention.embedding.linear = False
    loader = FrameLoader(str(data))
    frames = [frame_inputs(*loader.load(n), loader.K, np.eye(4), one) for n in (100, 120)]
    with torch.no_grad():
        a = [folded.frame_memory(encode(folded, f)) for f in frames]
        b = [projected.frame_memory(encode(projected, f)) for f in frames]
        assert a[0]["geometry"].shape[1] == 2 * folded.attention.embedding.raw_dim
        assert b[0]["geometry"].shape[1] == one["model"]["hidden_dim"]
        fa, fb = folded.attend(a[0], a[1]), projected.attend(b[0], b[1])
        # Without the geometry term the features differ: the comparison has teeth.
        no_geometry = [dict(e, geometry=torch.zeros_like(e["geometry"])) for e in a]
        fz = folded.attend(no_geometry[0], no_geometry[1])
    for x, y, z in zip(fa, fb, fz):
        torch.testing.assert_close(x, y, atol=1e-5, rtol=1e-5)
        assert (x - z).abs().max() > 1e-3


def test_three_angle_neighbours_script_and_match(cfg, data):
    """angle_k 3 (the paper's max over three reference neighbours) builds the full
    (M, M, D) embedding and still scripts, encodes and matches."""
    three = json.loads(json.dumps(cfg))
    three["model"]["angle_k"] = 3
    torch.manual_seed(5)
    model = torch.jit.script(CMHANet(three).eval())
    loader = FrameLoader(str(data))
    frames = [frame_inputs(*loader.load(n), loader.K, np.eye(4), three) for n in (100, 110)]
    with torch.no_grad():
        a, b = (encode(model, f) for f in frames)
        m = a["superpoints"].shape[0]
        assert model.frame_memory(a)["geometry"].shape == (m, three["model"]["hidden_dim"], m)
        match = model.match(a, b)
    assert match["source"].shape[0] > 0 and torch.isfinite(match["weight"]).all()


def test_match_rebuilds_the_frame_memory_it_no_longer_caches(shipped, data):
    """encode keeps no derived tensor; match rebuilds the geometric embedding and the
    image keys / values by the same operations: bit for bit the matches of an
    encoding that holds them precomputed, at a twelfth of the memory."""
    model, cfg, _ = shipped
    loader = FrameLoader(str(data))
    with torch.no_grad():
        a, b = (encode(model, frame_inputs(*loader.load(n), loader.K, np.eye(4), cfg)) for n in (100, 130))
        full_a, full_b = model.frame_memory(a), model.frame_memory(b)
        compact, full = model.match(a, b), model.match(full_a, full_b)
    nbytes = lambda enc: sum(t.numel() * t.element_size() for t in enc.values())  # noqa: E731
    assert nbytes(a) * 10 < nbytes(full_a)
    assert compact["source"].shape[0] > 100
    for key in compact:
        assert torch.equal(compact[key], full[key]), key


def test_warm_start_from_a_model_with_a_finer_stage(cfg):
    """A source with one more (finer) stage: stage s takes the source's s + 1, the
    attention comes across unchanged, and kernel radii stay the new model's own."""
    finer = json.loads(json.dumps(cfg))
    p, m = finer["pyramid"], finer["model"]
    p["num_stages"] += 1
    p["voxel"] /= 2
    p["dense_stage"] += 1
    p["neighbor_limits"] = p["neighbor_limits"][:1] + p["neighbor_limits"]
    m["backbone_dims"] = [m["backbone_dims"][0] // 2] + m["backbone_dims"]
    torch.manual_seed(2)
    source = CMHANet(finer)
    torch.manual_seed(3)
    model = CMHANet(cfg)
    kernel = model.backbone.down[0].conv.kernel.clone()
    copied, fresh = warm_start(model, source.state_dict(), p["num_stages"], cfg["pyramid"]["num_stages"])
    assert torch.equal(model.backbone.same[0].conv.weights, source.backbone.same[1].conv.weights)
    assert torch.equal(model.backbone.down[1].conv.weights, source.backbone.down[2].conv.weights)
    assert torch.equal(model.attention.cross_layers[0].q.weight, source.attention.cross_layers[0].q.weight)
    assert "backbone.stem.conv.weights" in fresh and "backbone.stem.conv.weights" not in copied
    assert torch.equal(model.backbone.down[0].conv.kernel, kernel)  # not the strided source block's radius
    with pytest.raises(ValueError):
        warm_start(source, model.state_dict(), cfg["pyramid"]["num_stages"], p["num_stages"])


@pytest.fixture(scope="module")
def exported(cfg, tmp_path_factory):
    torch.manual_seed(1)
    model = CMHANet(cfg).eval()
    path = tmp_path_factory.mktemp("model") / "model.pt"
    export(model.state_dict(), cfg, str(path))
    return model, path


def test_export_round_trip(cfg, data, exported):
    model, path = exported
    scripted = torch.jit.load(str(path))
    loader = FrameLoader(str(data))
    inputs = frame_inputs(*loader.load(100), loader.K, np.eye(4), cfg)
    with torch.no_grad():
        a, b = encode(model, inputs), scripted.encode(inputs["points"], inputs["neighbors"], inputs["subsampling"],
                                                     inputs["upsampling"], inputs["image"], inputs["K"],
                                                     inputs["T_cam_points"])
    for key in ("superpoint_feats", "dense_feats", "image_samples"):
        torch.testing.assert_close(a[key], b[key], atol=1e-5, rtol=1e-5)


@pytest.fixture(scope="module")
def shipped():
    """The shipped, trained model, eager in Python from the weights and config in its file."""
    path = ROOT / "models" / "cmhanet.pt"
    state, meta, _ = load_checkpoint(str(path), None)
    model = CMHANet(meta).eval()
    model.load_state_dict(state)
    return model, meta, path


def python_and_cpp(model, cfg, path, data, tool, tmp_path):
    """Runs the pair 100 -> 110 through the C++ tool (dumping its encoding and
    matches) and through the Python model; returns both sides. Both register the
    matches with the shipped LGR (training/registration.py calls it through
    cmhanet_py); the tool counts plane-to-plane matches as any other (--plane-vote 1)
    because the plane marks come from the registrar's feature grid, which the
    training side does not build."""
    proc = subprocess.run([tool("cmhanet_register"), "--frames", str(data), "--source", "100", "--target", "110",
                           "--method", "cmhanet", "--model", str(path), "--refine-icp", "false",
                           "--classical-fallback", "false", "--plane-vote", "1",
                           "--json", "--dump", str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert proc.returncode in (0, 1), proc.stderr
    cpp = json.loads(proc.stdout)
    assert cpp["front_end"] == "cmhanet"
    loader = FrameLoader(str(data))
    with torch.no_grad():
        a = encode(model, frame_inputs(*loader.load(100), loader.K, np.eye(4), cfg))
        b = encode(model, frame_inputs(*loader.load(110), loader.K, np.eye(4), cfg))
        match = model.match(a, b)
    return cpp, torch.load(tmp_path / "source.pt"), torch.load(tmp_path / "match.pt"), a, match


CACHED = ("superpoints", "superpoint_feats", "dense_feats", "image_samples", "image_pixels")


def test_cpp_and_python_agree_on_the_shipped_model(shipped, data, tool, tmp_path):
    """The two sides build their inputs separately (pyramid, image, K) and run in
    different processes, whose OpenMP / BLAS split sums in other orders: float32
    rounding of about 1e-6 relative per operation, grown through ~30 layers.
    1e-4 is a hundred times that and still far below any change that could move a
    match (features are unit vectors compared by differences of ~1e-2)."""
    model, cfg, path = shipped
    cpp, cpp_a, cpp_match, a, match = python_and_cpp(model, cfg, path, data, tool, tmp_path)
    # A keyframe keeps only what match reads (issue 10: at most 3 MB); the matches below still agree.
    assert not {"tokens", "geometry", "image_keys", "image_values"} & set(cpp_a)
    assert cpp["encoding_bytes"] <= 3_000_000
    for key in CACHED:
        torch.testing.assert_close(cpp_a[key], a[key], atol=1e-4, rtol=1e-4)
    python_pairs = set(zip(match["superpoint_rows"].tolist(), match["superpoint_cols"].tolist()))
    cpp_pairs = set(zip(cpp_match["superpoint_rows"].tolist(), cpp_match["superpoint_cols"].tolist()))
    assert python_pairs == cpp_pairs
    T_python = local_to_global(match, cfg["matching"]["acceptance_radius"])
    # Element by element: the rotation angle between two float32 matrices an ulp apart
    # is about 0.02 deg (acos near 1 cannot resolve less), so an angle threshold of
    # 0.01 deg only held when the two sides happened to round alike.
    T_cpp = torch.tensor(cpp["T_target_source"], dtype=torch.float32)
    assert float((T_cpp - T_python).abs().max()) < 1e-5
    truth = shipped_pair(data, 100, 110)[4]
    assert errors(T_python, torch.tensor(truth, dtype=torch.float32))[0] < 5  # a trained model: a right answer


def test_cpp_and_python_agree_on_a_fresh_model(cfg, data, exported, tool, tmp_path):
    """At random initialisation the features are meaningful too, as the stem is a
    KPConv (a linear stem on the constant input feeds rounding noise into a
    zero-variance GroupNorm). Untrained superpoint scores are nearly tied, so the
    top-k pairs are not compared here; the cached features are."""
    model, path = exported
    _, cpp_a, _, a, _ = python_and_cpp(model, cfg, path, data, tool, tmp_path)
    for key in CACHED:
        torch.testing.assert_close(cpp_a[key], a[key], atol=1e-4, rtol=1e-4)


def test_rejected_network_result_falls_back_to_classical(data, exported, tool):
    """An untrained network's result fails its own success test; the classical front
    end then registers the (easy) pair, and says so. With --classical-fallback false it stays rejected."""
    _, path = exported
    base = [tool("cmhanet_register"), "--frames", str(data), "--source", "100", "--target", "110",
            "--method", "cmhanet", "--model", str(path), "--json"]
    alone = subprocess.run(base + ["--classical-fallback", "false"], capture_output=True, text=True, timeout=300)
    assert alone.returncode == 1, alone.stderr
    out = json.loads(alone.stdout)
    assert out["front_end"] == "cmhanet" and not out["success"] and out["rejection"] != "none"
    rescued = subprocess.run(base, capture_output=True, text=True, timeout=300)
    assert rescued.returncode == 0, rescued.stderr
    out = json.loads(rescued.stdout)
    assert out["front_end"] == "classical (fallback)" and out["success"] and out["rejection"] == "none"
    # Every term of the success test comes with the answer (the shipped frames have colour).
    assert out["fitness"] > 0.1 and out["free_space"] <= 0.02 and out["structure_overlap"] >= 0.05
    assert 0.45 <= out["colour_agreement"] <= 1.0


def test_runtime_refuses_bad_model_files(tool, data, tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_text("not a model")
    for model, words in ((tmp_path / "missing.pt", "does not exist"), (bad, "not a TorchScript model")):
        proc = subprocess.run([tool("cmhanet_register"), "--frames", str(data), "--source", "100", "--target", "110",
                               "--method", "cmhanet", "--model", str(model)], capture_output=True, text=True)
        assert proc.returncode == 2
        assert str(model) in proc.stderr and words in proc.stderr


def test_when_both_front_ends_reject_the_better_supported_result_is_returned(data, exported, tool):
    """A success test nothing can pass: both reject, and the answer is the one whose
    transform explains more of its own matches (here the classical one, against an
    untrained network), named as such, not the network's rejected transform."""
    _, path = exported
    proc = subprocess.run([tool("cmhanet_register"), "--frames", str(data), "--source", "100", "--target", "110",
                           "--method", "cmhanet", "--model", str(path), "--min-inliers", "1000000", "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    out = json.loads(proc.stdout)
    assert not out["success"] and out["rejection"] == "failed the success test" and "inliers" in out["failed_terms"]
    assert out["front_end"] == "classical (fallback)"
    assert out["ground_truth"]["rre_deg"] < 5 and out["ground_truth"]["rte_m"] < 0.1


class WrongMatch(CMHANet):
    """A model whose match returns 1-D points of 3e6 values (read once as 3e6 x 3)."""

    @torch.jit.export
    def match(self, a: Dict[str, torch.Tensor], b: Dict[str, torch.Tensor]) -> Dict[str, torch.Tensor]:
        flat = torch.zeros(3000000)
        return {"source": flat, "target": flat, "weight": flat, "group": torch.zeros(3000000, dtype=torch.long)}


def test_runtime_refuses_a_model_whose_outputs_have_the_wrong_shape(cfg, exported, tool, data, tmp_path):
    _, good = exported
    extra = {"config.json": ""}
    torch.jit.load(str(good), _extra_files=extra)
    bad = tmp_path / "wrong-match.pt"
    torch.jit.save(torch.jit.script(WrongMatch(cfg).eval()), str(bad), _extra_files=extra)
    proc = subprocess.run([tool("cmhanet_register"), "--frames", str(data), "--source", "100", "--target", "110",
                           "--method", "cmhanet", "--model", str(bad)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert str(bad) in proc.stderr and "match output 'source'" in proc.stderr and "expected (N, 3)" in proc.stderr


def test_aggregation_without_keys_and_values_is_the_attention_with_them(cfg, data):
    """AttentionLayer.aggregation_attention never builds the (M, T, D) keys and values
    of the image tokens: the same output as building them from the tokens, their pixel
    embeddings and the layer's projections as written (a random, untrained model, whose
    biases are not zero: the dropped key biases must cancel in the softmax)."""
    import math
    from training.attention import position_embedding
    torch.manual_seed(5)
    model = CMHANet(cfg).eval()
    frame = frame_inputs(*FrameLoader(str(data)).load(100), FrameLoader(str(data)).K, np.eye(4), cfg)
    with torch.no_grad():
        enc = encode(model, frame)
        memory = model.frame_memory(enc)
        layer = model.attention.aggregation_layers[0]
        x, mask = enc["superpoint_feats"], enc["token_mask"]
        mask[:3] = False  # superpoints without a pixel keep their features
        fast = layer.aggregation_attention(x, memory["image_query_offsets"][0], enc["image_samples"],
                                           memory["token_features"], mask, model.token_proj.weight,
                                           model.token_proj.bias)
        tokens = model.tokens(enc)
        keys = layer.k(tokens) + layer.f(position_embedding(enc["image_pixels"], model.hidden, 100.0))
        values = layer.v(tokens)
        m, t, h = keys.shape[0], keys.shape[1], layer.heads
        d = layer.dim // h
        q = (layer.q(x) + memory["image_query_offsets"][0]).reshape(m, h, d)
        scores = torch.einsum("mhd,mthd->mht", q, keys.reshape(m, t, h, d)) / math.sqrt(d)
        attn = torch.softmax(scores.masked_fill(~mask.unsqueeze(1), -1e9), dim=-1) * mask.unsqueeze(1).float()
        context = torch.einsum("mht,mthd->mhd", attn, values.reshape(m, t, h, d)).reshape(m, layer.dim)
        has = mask.any(dim=1, keepdim=True).float()
        slow = has * layer.finish(x, context) + (1.0 - has) * x
    torch.testing.assert_close(fast, slow, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(fast[:3], x[:3])
    assert (fast[3:] - x[3:]).abs().max() > 1e-2  # the attention did something


def test_sinkhorn_in_the_exponential_domain_is_the_log_domain_one():
    """log_sinkhorn(scaling=True), used at inference, against the log-domain iterations
    that training differentiates: the same log assignment wherever an entry is valid,
    and masked rows and columns hold no mass."""
    from training.matching import log_sinkhorn
    torch.manual_seed(6)
    scores = torch.randn(5, 17, 15) * 4.0  # superpoint scores / temperature reach about +-10
    row = torch.rand(5, 17) > 0.2
    col = torch.rand(5, 15) > 0.2
    dustbin = torch.tensor(0.7)
    log_domain = log_sinkhorn(scores, dustbin, row, col, 20)
    scaled = log_sinkhorn(scores, dustbin, row, col, 20, scaling=True)
    valid = torch.ones(5, 18, 16, dtype=torch.bool)
    valid[:, :-1, :] &= row.unsqueeze(2)
    valid[:, :, :-1] &= col.unsqueeze(1)
    torch.testing.assert_close(scaled[valid], log_domain[valid], atol=1e-4, rtol=1e-4)
    assert scaled[~valid].exp().max() < 1e-12
    # Rows of valid entries sum to one after 20 iterations in both (the marginals).
    torch.testing.assert_close(scaled.exp()[:, :-1, :].sum(2)[row], log_domain.exp()[:, :-1, :].sum(2)[row],
                               atol=1e-4, rtol=1e-4)
