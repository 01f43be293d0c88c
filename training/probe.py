"""Held-in pairs of the training scenes, as recorded and with the source turned by a
fixed large angle: does a checkpoint expect small motions?

    python3 -m training.probe --checkpoint models/checkpoint.pt --turn-deg 45 --pairs 49

Prints loss and RR (LGR, no ICP; RRE < 15 deg, RTE < 0.3 m) for each angle. Never reads
a validation frame: the held-in pairs are every data.held_in_every-th training pair."""
import argparse
import json
import os

import torch

from .data import PairDataset, split_held_in, training_pairs
from .model import CMHANet
from .train import HERE, load_config, validate


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--config", default=os.path.join(HERE, "config.yaml"))
    parser.add_argument("--root", default=os.path.dirname(HERE))
    parser.add_argument("--turn-deg", type=float, nargs="+", default=[0.0, 45.0])
    parser.add_argument("--pairs", type=int, default=49)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cfg = load_config(args.config, args.root)
    state = torch.load(args.checkpoint, map_location="cpu")
    for section in ("pyramid", "image", "model", "matching", "loss"):
        cfg[section] = state["config"][section]
    model = CMHANet(cfg)
    model.load_state_dict(state["model"])
    _, held = split_held_in(training_pairs(cfg), cfg["data"]["held_in_every"])
    for deg in args.turn_deg:
        loss, rr = validate(model, PairDataset(held, cfg, augment=False, probe_rotation_deg=deg), cfg, args.pairs,
                            torch.device("cpu"))
        print(json.dumps({"checkpoint": args.checkpoint, "step": state.get("step"), "turn_deg": deg,
                          "pairs": min(args.pairs, len(held)), "loss": round(loss, 4), "rr": round(rr, 4)}))


if __name__ == "__main__":
    main()
