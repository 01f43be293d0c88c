"""Start a model from the weights of another configuration (train.py --init).

Every parameter whose name and shape match is copied. When the source has more
backbone stages at the fine end (e.g. 2.5 / 5 / 10 / 20 cm against 5 / 10 /
20 cm), stage s of the new backbone takes stage s + offset of the source, so
layers keep the voxel size they were trained at; the decoder is indexed from
the coarse end and lines up as it is."""
import re
from typing import Dict, List, Tuple

import torch

STAGE_KEY = re.compile(r"^backbone\.(down|same)\.(\d+)\.(.*)$")


def source_key(key: str, offset: int) -> str:
    match = STAGE_KEY.match(key)
    if not match or offset == 0:
        return key
    kind, stage, rest = match.groups()
    return f"backbone.{kind}.{int(stage) + offset}.{rest}"


def warm_start(model: torch.nn.Module, source_state: Dict[str, torch.Tensor], source_stages: int,
               stages: int) -> Tuple[List[str], List[str]]:
    """Copies the parameters that fit into model; returns (copied, left at initialisation).
    Buffers are not copied: they follow from the configuration (a KPConv's kernel
    radius depends on whether the block is strided, which a moved stage can change)."""
    offset = source_stages - stages
    if offset < 0:
        raise ValueError(f"the source has {source_stages} stages, fewer than the model's {stages}")
    target = model.state_dict()
    copied, fresh = [], []
    for key, _ in model.named_parameters():
        value = target[key]
        src = source_state.get(source_key(key, offset))
        if src is not None and src.shape == value.shape:
            target[key] = src.to(value.dtype)
            copied.append(key)
        else:
            fresh.append(key)
    model.load_state_dict(target)
    return copied, fresh
