"""Export a trained CMHANet to TorchScript for the C++ runtime.

    python3 -m training.export --checkpoint training/runs/default/best.pt --out models/cmhanet.pt

The checkpoint may be a training checkpoint of this package ({"model", "config"})
or a bare state_dict saved by another torch version (a GPU run) with --config.
The config travels inside the file (extra file "config.json"), with the format
version the C++ side checks."""
import argparse
import json
import os

import torch
import yaml

from .model import CMHANet

FORMAT = "cmhanet-torchscript-1"
DEFAULT_CONFIG = os.path.join(os.path.dirname(os.path.abspath(__file__)), "config.yaml")


def load_checkpoint(path, config_path):
    try:  # an exported model: its weights and embedded config (used for inference-time ablations)
        extra = {"config.json": ""}
        scripted = torch.jit.load(path, map_location="cpu", _extra_files=extra)
        meta = json.loads(extra["config.json"])
        return {k: v for k, v in scripted.state_dict().items()}, meta, meta.get("training_step")
    except RuntimeError:
        pass
    state = torch.load(path, map_location="cpu")
    if isinstance(state, dict) and "model" in state and "config" in state:
        return state["model"], state["config"], state.get("step")
    if config_path is None:
        raise SystemExit(f"{path} is a bare state_dict: pass --config")
    return state, yaml.safe_load(open(config_path)), None


def export(state_dict, cfg, out_path, step=None):
    model = CMHANet(cfg)
    model.load_state_dict(state_dict)
    model.eval()
    scripted = torch.jit.script(model)
    meta = dict(cfg)
    meta["format"] = FORMAT
    meta["torch_version"] = torch.__version__
    meta["training_step"] = step
    meta["parameters"] = sum(p.numel() for p in model.parameters())
    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    torch.jit.save(scripted, out_path, _extra_files={"config.json": json.dumps(meta, indent=1)})
    return meta


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--config", help="config for a bare state_dict")
    parser.add_argument("--out", required=True)
    parser.add_argument("--set", nargs="*", default=[],
                        help="config overrides, e.g. model.image_branch=false (inference-time ablation)")
    args = parser.parse_args()
    state, cfg, step = load_checkpoint(args.checkpoint, args.config)
    cfg.pop("success", None)  # the registrar's own test now, the same for every front end
    for item in args.set:
        key, value = item.split("=", 1)
        section, name = key.split(".")
        cfg.setdefault(section, {})[name] = yaml.safe_load(value)
    meta = export(state, cfg, args.out, step)
    print(f"wrote {args.out}: {meta['parameters']} parameters, step {step}, format {FORMAT}")


if __name__ == "__main__":
    main()
