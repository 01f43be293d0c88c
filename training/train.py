"""Train CMHANet on the training scenes of config.yaml (data.sources).

    python3 -m training.train                 # start (or continue: --resume)
    python3 -m training.train --resume        # continue from <run>/last.pt

Writes <run>/last.pt, <run>/best.pt (lowest held-in loss), <run>/log.jsonl and
<run>/loss_curve.png. Runs on CPU (Debian torch 1.13) or CUDA (torch 2.x)."""
import argparse
import json
import os
import random
import time

import numpy as np
import torch
import yaml
from tqdm import tqdm

from .data import PairDataset, split_held_in, training_pairs
from .losses import total_loss
from .model import CMHANet
from .registration import local_to_global, registered
from .warm_start import warm_start

HERE = os.path.dirname(os.path.abspath(__file__))


def load_config(path, root):
    cfg = yaml.safe_load(open(path))
    for src in cfg["data"]["sources"]:
        for key in ("frames", "pairs"):
            src[key] = os.path.normpath(os.path.join(root, src[key]))
    return cfg


def to_device(sample, device):
    def move(x):
        if isinstance(x, torch.Tensor):
            return x.to(device)
        if isinstance(x, list):
            return [move(v) for v in x]
        if isinstance(x, dict):
            return {k: move(v) for k, v in x.items()}
        return x
    return move(sample)


@torch.no_grad()
def spread(count, limit):
    """Up to `limit` indices spread over a held-in list of `count`, which holds every
    training scene in turn."""
    return np.linspace(0, count - 1, min(limit, count)).round().astype(int).tolist()


def validate(model, dataset, cfg, limit, device):
    model.eval()
    losses, hits = [], 0
    n = min(limit, len(dataset))
    for k in spread(len(dataset), limit):
        sample = to_device(dataset.sample(k), device)
        loss, _, (a, b) = total_loss(model, sample, cfg)
        losses.append(float(loss))
        corr = model.match(a, b)
        T = local_to_global(corr, cfg["matching"]["acceptance_radius"])
        hits += registered(T, sample["T"])
    model.train()
    return float(np.mean(losses)), hits / max(n, 1)


def epoch_order(count, seed, step):
    """The pair order of the epoch that `step` falls in, the same for a fresh and a
    resumed run (resuming in the file's order would feed hundreds of neighbouring,
    near-identical pairs in a row)."""
    order = list(range(count))
    random.Random(seed + step - step % count).shuffle(order)
    return order


def plot(log_path, png_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [json.loads(line) for line in open(log_path)]
    train = [r for r in rows if r["kind"] == "train"]
    val = [r for r in rows if r["kind"] == "val"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    if train:
        steps = [r["step"] for r in train]
        for key in ("total", "coarse", "fine", "cross_modal"):
            if key in train[0]:
                ax[0].plot(steps, [r[key] for r in train], label=key)
    if val:
        ax[0].plot([r["step"] for r in val], [r["loss"] for r in val], "k.-", label="held-in total")
        ax[1].plot([r["step"] for r in val], [r["rr"] for r in val], "g.-", label="as recorded")
        turned = [r for r in val if "loss_turned" in r]
        if turned:
            ax[0].plot([r["step"] for r in turned], [r["loss_turned"] for r in turned], "m.-",
                       label="held-in total, source turned")
            ax[1].plot([r["step"] for r in turned], [r["rr_turned"] for r in turned], "m.-", label="source turned")
            ax[1].legend()
    ax[0].set_xlabel("step"); ax[0].set_ylabel("loss (running mean)"); ax[0].legend(); ax[0].grid(True)
    ax[1].set_xlabel("step"); ax[1].set_ylabel("held-in RR"); ax[1].grid(True)
    fig.tight_layout()
    fig.savefig(png_path, dpi=80)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", default=os.path.join(HERE, "config.yaml"))
    parser.add_argument("--run", default=os.path.join(HERE, "runs", "default"))
    parser.add_argument("--root", default=os.path.dirname(HERE), help="paths in the config are relative to this")
    parser.add_argument("--resume", action="store_true",
                        help="continue from <run>/last.pt, or from --checkpoint when the run has none")
    parser.add_argument("--checkpoint", default=os.path.join(os.path.dirname(HERE), "models", "checkpoint.pt"),
                        help="committed checkpoint to continue from in a fresh clone")
    parser.add_argument("--init", help="checkpoint of another configuration to start the weights from "
                        "(warm start; see training/warm_start.py); ignored when resuming")
    parser.add_argument("--steps", type=int, help="stop after this many steps in total")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--val-pairs", type=int, default=16)
    parser.add_argument("--set", nargs="*", default=[], help="config overrides, e.g. model.image_branch=false")
    args = parser.parse_args()

    cfg = load_config(args.config, args.root)
    for item in args.set:
        key, value = item.split("=", 1)
        section, name = key.split(".")
        cfg[section][name] = yaml.safe_load(value)
    t = cfg["train"]
    torch.set_num_threads(int(t["threads"]))
    random.seed(t["seed"])
    torch.manual_seed(t["seed"])
    device = torch.device(args.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise SystemExit("--device cuda: CUDA is not available here")

    pairs = training_pairs(cfg)
    train_pairs, held_pairs = split_held_in(pairs, cfg["data"]["held_in_every"])
    train_set = PairDataset(train_pairs, cfg, augment=True, seed=t["seed"])
    held_set = PairDataset(held_pairs, cfg, augment=False)
    turned_deg = float(t.get("probe_rotation_deg", 0.0))
    turned_set = PairDataset(held_pairs, cfg, augment=False, probe_rotation_deg=turned_deg)

    model = CMHANet(cfg).to(device)
    optimizer = torch.optim.Adam(model.parameters(), lr=t["learning_rate"], weight_decay=t["weight_decay"])
    os.makedirs(args.run, exist_ok=True)
    last, best_path, log_path = (os.path.join(args.run, n) for n in ("last.pt", "best.pt", "log.jsonl"))
    step, best = 0, float("inf")
    source = last if os.path.exists(last) else args.checkpoint
    if args.resume and os.path.exists(source):
        last_source = source
        state = torch.load(source, map_location=device)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        step, best = state["step"], state["best"]
        print(f"resumed from {last_source} at step {step}")
    elif args.init:
        state = torch.load(args.init, map_location=device)
        copied, fresh = warm_start(model, state["model"], int(state["config"]["pyramid"]["num_stages"]),
                                   int(cfg["pyramid"]["num_stages"]))
        print(f"warm start from {args.init}: {len(copied)} tensors copied, {len(fresh)} new: {', '.join(fresh)}")
    with open(os.path.join(args.run, "config.json"), "w") as out:
        json.dump(cfg, out, indent=1)
    total_steps = args.steps or t["steps"]
    running = {}
    order = epoch_order(len(train_set), t["seed"], step)
    bar = tqdm(total=total_steps, initial=step, desc="train", dynamic_ncols=True)
    started = time.time()
    model.train()
    while step < total_steps:
        if step % len(order) == 0:
            order = epoch_order(len(train_set), t["seed"], step)
        sample = to_device(train_set.sample(order[step % len(order)]), device)
        for group in optimizer.param_groups:
            group["lr"] = t["learning_rate"] * t["lr_decay"] ** (step / 1000.0)
        loss, terms, _ = total_loss(model, sample, cfg)
        optimizer.zero_grad()
        if torch.isfinite(loss):
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
            optimizer.step()
        step += 1
        for k, v in terms.items():
            running[k] = 0.98 * running.get(k, float(v)) + 0.02 * float(v)
        bar.update(1)
        bar.set_postfix(loss=f"{running['total']:.3f}")
        with open(log_path, "a") as log:
            if step % 10 == 0:
                log.write(json.dumps({"kind": "train", "step": step, **running}) + "\n")
            if step % t["validate_every"] == 0 or step == total_steps:
                val_loss, rr = validate(model, held_set, cfg, args.val_pairs, device)
                row = {"kind": "val", "step": step, "loss": val_loss, "rr": rr}
                if turned_deg > 0:
                    row["loss_turned"], row["rr_turned"] = validate(model, turned_set, cfg, args.val_pairs, device)
                log.write(json.dumps({**row, "wall_s": time.time() - started}) + "\n")
                tqdm.write(f"step {step}: held-in loss {val_loss:.3f}, RR {100 * rr:.0f} % ({args.val_pairs} pairs)"
                           + (f"; source turned {turned_deg:g} deg: loss {row['loss_turned']:.3f}, "
                              f"RR {100 * row['rr_turned']:.0f} %" if turned_deg > 0 else ""))
                # The best checkpoint is the one that does both: pairs as recorded and turned.
                score = (val_loss + row["loss_turned"]) / 2 if turned_deg > 0 else val_loss
                if score < best:
                    best = score
                    torch.save({"model": model.state_dict(), "step": step, "config": cfg}, best_path)
        if step % t["checkpoint_every"] == 0 or step == total_steps:
            torch.save({"model": model.state_dict(), "optimizer": optimizer.state_dict(), "step": step,
                        "best": best, "config": cfg}, last)
            plot(log_path, os.path.join(args.run, "loss_curve.png"))
    bar.close()


if __name__ == "__main__":
    main()
