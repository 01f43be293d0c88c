"""ResUNet image encoder: a small ResNet-style encoder and an upsampling
decoder with skip connections, giving a per-pixel feature map at half the
input resolution (the released CMHANet uses ResNet-50 here: 150 M parameters,
1.7 s per image on this CPU; widths are configurable instead)."""
from typing import List

import torch
from torch import nn


class BasicBlock(nn.Module):
    def __init__(self, in_dim: int, out_dim: int, stride: int):
        super().__init__()
        self.conv1 = nn.Conv2d(in_dim, out_dim, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(out_dim)
        self.conv2 = nn.Conv2d(out_dim, out_dim, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(out_dim)
        self.shortcut = nn.Sequential()
        if stride != 1 or in_dim != out_dim:
            self.shortcut = nn.Sequential(nn.Conv2d(in_dim, out_dim, 1, stride, bias=False), nn.BatchNorm2d(out_dim))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        y = torch.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return torch.relu(y + self.shortcut(x))


class ResUNet(nn.Module):
    def __init__(self, dims: List[int], out_dim: int):
        super().__init__()
        self.stem = nn.Sequential(nn.Conv2d(3, dims[0], 3, 2, 1, bias=False), nn.BatchNorm2d(dims[0]), nn.ReLU())
        encoders = []
        in_dim = dims[0]
        for i, dim in enumerate(dims):
            encoders.append(BasicBlock(in_dim, dim, 1 if i == 0 else 2))
            in_dim = dim
        self.encoders = nn.ModuleList(encoders)
        decoders = []
        for i in range(len(dims) - 1, 0, -1):
            decoders.append(nn.Sequential(nn.Conv2d(dims[i] + dims[i - 1], dims[i - 1], 3, 1, 1, bias=False),
                                          nn.BatchNorm2d(dims[i - 1]), nn.ReLU()))
        self.decoders = nn.ModuleList(decoders)
        self.head = nn.Conv2d(dims[0], out_dim, 1)

    def forward(self, image: torch.Tensor) -> torch.Tensor:
        """image (1, 3, H, W) in [0, 1] -> features (1, out_dim, H/2, W/2)."""
        x = self.stem(image)
        skips: List[torch.Tensor] = []
        for encoder in self.encoders:
            x = encoder(x)
            skips.append(x)
        i = len(skips) - 2
        for decoder in self.decoders:
            skip = skips[i]
            x = nn.functional.interpolate(x, size=(skip.shape[2], skip.shape[3]), mode="bilinear",
                                          align_corners=False)
            x = decoder(torch.cat([x, skip], dim=1))
            i -= 1
        return self.head(x)
