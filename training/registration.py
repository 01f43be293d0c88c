"""Registration of the network's matches during training: the C++ core's LGR and
metrics through cmhanet_py, so that validation measures the estimator that ships."""
from typing import Dict

import cmhanet_py
import numpy as np
import torch


def local_to_global(corr: Dict[str, torch.Tensor], acceptance_radius: float) -> torch.Tensor:
    """T_target_source (float32, on the matches' device) by the shipped LGR."""
    def numpy(key, dtype):
        return np.ascontiguousarray(corr[key].detach().cpu().numpy(), dtype=dtype)
    T = cmhanet_py.local_to_global(numpy("source", np.float32), numpy("target", np.float32),
                                   numpy("weight", np.float32), numpy("group", np.int32), acceptance_radius)
    return torch.tensor(T, dtype=torch.float32, device=corr["source"].device)


def errors(T: torch.Tensor, truth: torch.Tensor):
    """(RRE degrees, RTE metres) as the benchmark reports them."""
    T, truth = T.detach().cpu().double().numpy(), truth.detach().cpu().double().numpy()
    return cmhanet_py.rotation_error_deg(T, truth), cmhanet_py.translation_error_m(T, truth)


def registered(T: torch.Tensor, truth: torch.Tensor) -> bool:
    """The benchmark's registration-recall criterion."""
    return cmhanet_py.is_registered(T.detach().cpu().double().numpy(), truth.detach().cpu().double().numpy())
