"""BatchNorm whose eval-mode arithmetic is written out, so other implementations can match it.

torch's own eval kernels (oneDNN, fused alpha/beta forms) round differently from one build to
the next; in eval mode these compute exactly
    y = (x - running_mean) / sqrt(running_var + eps) * weight + bias
in the tensor's dtype, per channel (axis 1). Training mode is torch's (batch statistics,
running-statistics update). State_dict keys are those of nn.BatchNorm1d / nn.BatchNorm2d.
"""
import torch
import torch.nn as nn


def batchnorm_eval(x, bn):
    shape = [1] * x.dim()
    shape[1] = x.shape[1]
    mean = bn.running_mean.view(shape)
    std = torch.sqrt(bn.running_var.view(shape) + bn.eps)
    return (x - mean) / std * bn.weight.view(shape) + bn.bias.view(shape)


class BatchNorm1d(nn.BatchNorm1d):
    def forward(self, x):
        return super().forward(x) if self.training else batchnorm_eval(x, self)


class BatchNorm2d(nn.BatchNorm2d):
    def forward(self, x):
        return super().forward(x) if self.training else batchnorm_eval(x, self)
