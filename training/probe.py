"""Held-in pairs of the training scenes, as recorded and with the source turned by a
fixed large angle: does a checkpoint expect small motions?

    python3 -m training.probe --checkpoint models/checkpoint.pt --turn-deg 45 --pairs 49

Prints loss and RR (LGR, no ICP; RRE < 15 deg, RTE < 0.3 m) for each angle. Never reads
a validation frame: the held-in pairs are every data.held_in_every-th training pair.

--shift-pixels D / --shift-positions M: does the network match by where a point sits in
its frame rather than by what it looks like? The target's absolute positions, as the
aggregation attention sees them, are moved (image pixels by D, normalised to the image
size; superpoints by M metres in x) without moving the geometry or the image content;
RR (no loss) is printed with and without, and how many answers sit near the identity
(< 5 deg, < 0.1 m) while the truth is not (> 15 deg).
    python3 -m training.probe --checkpoint models/checkpoint.pt --turn-deg 0 60 --shift-pixels 0.25"""
import argparse
import json
import os

import torch

from .data import PairDataset, split_held_in, training_pairs
from .losses import encode_frame
from .model import CMHANet
from .registration import errors, local_to_global, registered
from .train import HERE, load_config, spread, validate


def with_moved_positions(model, enc, pixels: float, positions: float):
    """The frame's attention memory with the absolute positions the aggregation
    attention embeds moved (pixels: normalised image coordinates; positions: metres in
    x), and nothing else: the geometric embedding is relative (unmoved) and the
    superpoints keep their place for matching and registration."""
    moved = dict(enc)
    moved["geometry"] = model.attention.embedding(enc["superpoints"])
    moved["image_pixels"] = enc["image_pixels"] + pixels
    moved["superpoints"] = enc["superpoints"] + torch.tensor([positions, 0.0, 0.0])
    memory = model.frame_memory(moved)
    memory["superpoints"] = enc["superpoints"]
    memory["image_pixels"] = enc["image_pixels"]
    return memory


def shifted_rr(model, dataset, cfg, limit, pixels, positions):
    """RR with the target's absolute positions moved for the aggregation attention only."""
    model.eval()
    hits = near = 0
    n = min(limit, len(dataset))
    with torch.no_grad():
        for k in spread(len(dataset), limit):
            sample = dataset.sample(k)
            a, b = encode_frame(model, sample["source"]), encode_frame(model, sample["target"])
            if model.attention.image_branch and (pixels or positions):
                b = with_moved_positions(model, b, pixels, positions)
            T = local_to_global(model.match(a, b), cfg["matching"]["acceptance_radius"])
            hits += registered(T, sample["T"])
            to_identity = errors(T, torch.eye(4))
            truth_angle = errors(sample["T"], torch.eye(4))[0]
            near += to_identity[0] < 5 and to_identity[1] < 0.1 and truth_angle > 15
    return hits / max(n, 1), near


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--config", default=os.path.join(HERE, "config.yaml"))
    parser.add_argument("--root", default=os.path.dirname(HERE))
    parser.add_argument("--turn-deg", type=float, nargs="+", default=[0.0, 45.0])
    parser.add_argument("--pairs", type=int, default=49)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--shift-pixels", type=float, default=0.0)
    parser.add_argument("--shift-positions", type=float, default=0.0)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cfg = load_config(args.config, args.root)
    state = torch.load(args.checkpoint, map_location="cpu")
    for section in ("pyramid", "image", "model", "matching", "loss"):
        cfg[section] = state["config"][section]
    model = CMHANet(cfg)
    model.load_state_dict(state["model"])
    _, held = split_held_in(training_pairs(cfg), cfg["data"]["held_in_every"])
    if args.shift_pixels or args.shift_positions:
        for deg in args.turn_deg:
            dataset = PairDataset(held, cfg, augment=False, probe_rotation_deg=deg)
            for pixels, positions in ((0.0, 0.0), (args.shift_pixels, args.shift_positions)):
                rr, near = shifted_rr(model, dataset, cfg, args.pairs, pixels, positions)
                print(json.dumps({"checkpoint": args.checkpoint, "step": state.get("step"), "turn_deg": deg,
                                  "pairs": min(args.pairs, len(held)), "shift_pixels": pixels,
                                  "shift_positions_m": positions, "rr": round(rr, 4), "near_identity": near}))
        return
    for deg in args.turn_deg:
        loss, rr = validate(model, PairDataset(held, cfg, augment=False, probe_rotation_deg=deg), cfg, args.pairs,
                            torch.device("cpu"))
        print(json.dumps({"checkpoint": args.checkpoint, "step": state.get("step"), "turn_deg": deg,
                          "pairs": min(args.pairs, len(held)), "loss": round(loss, 4), "rr": round(rr, 4)}))


if __name__ == "__main__":
    main()
