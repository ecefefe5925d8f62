"""Spiking primitives of the Spike-driven VLA (docs/model.md, Neurons): LIF, multispike, msign, WTA_k.

The forward passes are exact (they define the semantics the compiler must reproduce); the
backward passes are surrogates so the twin can be trained.
"""
import torch

import reference_blas


class _HeavisideSigmoidSurrogate(torch.autograd.Function):
    """s = (x >= 0) forward; the gradient of sigmoid(4x) backward (SpikingJelly's default)."""

    @staticmethod
    def forward(ctx, x):
        ctx.save_for_backward(x)
        return (x >= 0).to(x.dtype)

    @staticmethod
    def backward(ctx, grad_output):
        (x,) = ctx.saved_tensors
        sg = torch.sigmoid(4.0 * x)
        return grad_output * 4.0 * sg * (1.0 - sg)


class NeuronParams:
    """LIF parameters: tau, decay_input, v_threshold, v_reset (None = soft reset)."""

    def __init__(self, tau=2.0, decay_input=True, v_threshold=1.0, v_reset=0.0):
        self.tau = float(tau)
        self.decay_input = bool(decay_input)
        self.v_threshold = float(v_threshold)
        self.v_reset = None if v_reset is None else float(v_reset)

    @staticmethod
    def from_config(neuron_cfg, v_threshold=None):
        cfg = dict(neuron_cfg or {})
        return NeuronParams(
            tau=cfg.get("tau", 2.0),
            decay_input=cfg.get("decay_input", True),
            v_threshold=cfg.get("v_threshold", 1.0) if v_threshold is None else v_threshold,
            v_reset=cfg.get("v_reset", 0.0),
        )

    def with_threshold(self, v_threshold):
        return NeuronParams(self.tau, self.decay_input, v_threshold, self.v_reset)


def lif(x, p):
    """Multi-step LIF over the leading (time) axis of x [T, ...]; membrane reset before the call.

    SpikingJelly LIFNode semantics (docs/model.md, Neurons):
      charge  v = v + (x - (v - v_reset)) / tau          (decay_input)
              v = v - (v - v_reset) / tau + x            (not decay_input)
      fire    s = (v >= v_th)
      reset   v = s ? v_reset : v  (hard),  v = v - s * v_th  (soft, v_reset None)
    With v_reset None the charge uses 0 in place of v_reset, and v starts at 0.
    """
    v_reset = 0.0 if p.v_reset is None else p.v_reset
    v = torch.full_like(x[0], v_reset)
    spikes = []
    for t in range(x.shape[0]):
        if p.decay_input:
            v = v + (x[t] - (v - v_reset)) / p.tau
        else:
            v = v - (v - v_reset) / p.tau + x[t]
        s = _HeavisideSigmoidSurrogate.apply(v - p.v_threshold)
        if p.v_reset is None:
            v = v - s.detach() * p.v_threshold
        else:
            # detach_reset=True in both public encoders: the reset carries no gradient.
            sd = s.detach()
            v = (1.0 - sd) * v + sd * p.v_reset
        spikes.append(s)
    return torch.stack(spikes, 0)


class _QuantStraightThrough(torch.autograd.Function):
    """round_half_even(clamp(x, 0, D)) forward; identity gradient inside [0, D] backward."""

    @staticmethod
    def forward(ctx, x, max_count):
        ctx.save_for_backward(x)
        ctx.max_count = max_count
        return torch.round(torch.clamp(x, min=0, max=max_count))

    @staticmethod
    def backward(ctx, grad_output):
        (x,) = ctx.saved_tensors
        g = grad_output.clone()
        g[(x < 0) | (x > ctx.max_count)] = 0
        return g, None


def multispike_count(x, D=4):
    """The integer count n = round_half_even(clamp(x, 0, D)) of SDT-V3's MultiSpike."""
    return _QuantStraightThrough.apply(x, D)


def multispike(x, D=4):
    """SDT-V3 MultiSpike: stateless, n / D with n = round_half_even(clamp(x, 0, D))."""
    return multispike_count(x, D) / D


# Quintic Newton-Schulz coefficients of SmoothSpike's msign.
MSIGN_COEFFS = (3.4445, -4.7750, 2.0315)


def msign(G, steps=5, eps=1e-7):
    """SmoothSpike msign, always evaluated in float32 (docs/model.md, SIE); G is [n, n] or [B, n, n].

    X0 = G / (||G||_F + eps); `steps` times: A = X X^T; B = b A + c A^2; X = a X + B X.
    The result is not exactly orthogonal: folds must use it, never an ideal orthogonal matrix.
    """
    a, b, c = MSIGN_COEFFS
    X = G.to(torch.float32)
    squeeze = X.dim() == 2
    if squeeze:
        X = X.unsqueeze(0)
    # Without a gradient the products run on the reference BLAS, which rounds as neurotile's
    # interpreter does (reference_blas.py); a trained H~ needs autograd's.
    reference = (reference_blas.available() and X.device.type == "cpu"
                 and not (torch.is_grad_enabled() and X.requires_grad))
    mm = reference_blas.matmul if reference else torch.matmul
    X = X / (X.norm(dim=(-2, -1), keepdim=True) + eps)
    for _ in range(steps):
        A = mm(X, X.transpose(-2, -1))
        B = b * A + c * mm(A, A)
        X = a * X + mm(B, X)
    return X.squeeze(0) if squeeze else X


def msign_of_parameter(param):
    """msign(param), cached on the parameter while its value is unchanged and no gradient is
    needed: at n = 768 one msign is ~13 GFLOP, and the SIE has 61 of them."""
    if torch.is_grad_enabled() and param.requires_grad:
        return msign(param)
    key = (param.data_ptr(), param._version, param.dtype, tuple(param.shape))
    cached = getattr(param, "_msign_cache", None)
    if cached is not None and cached[0] == key:
        return cached[1]
    value = msign(param.detach())
    param._msign_cache = (key, value)
    return value


def wta_topk(r, k, valid_keys=None):
    """Eq. (wta_selection): row-wise 0/1 mask of the up-to-k highest entries with r > 0.

    r [..., Nq, Nk] holds integer-valued affinities. Only keys with valid_keys[j] true (a [Nk]
    bool tensor; None = all valid) compete. Ties go to the lower key index: key j wins iff it is
    valid, r_j > 0, and fewer than k valid keys j' have r_j' > r_j or (r_j' == r_j and j' < j).
    """
    nk = r.shape[-1]
    if valid_keys is None:
        valid = torch.ones(nk, dtype=torch.bool, device=r.device)
    else:
        valid = valid_keys.to(torch.bool).reshape(nk)
    rj = r.unsqueeze(-1)          # [..., Nq, Nk(j), 1]
    rjp = r.unsqueeze(-2)         # [..., Nq, 1, Nk(j')]
    idx = torch.arange(nk, device=r.device)
    lower = (idx.unsqueeze(1) > idx.unsqueeze(0))  # [j, j']: j' < j
    beats = (rjp > rj) | ((rjp == rj) & lower)
    beats = beats & valid.view(*([1] * (r.dim() - 1)), 1, nk)
    rank = beats.sum(-1)
    win = (rank < k) & (r > 0) & valid
    return win.to(r.dtype)
