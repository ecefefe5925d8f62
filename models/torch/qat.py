"""Quantization-aware training on the fixed-point graph (docs/quantization-aware-training.md).

`QatModel` runs the graph `neurotile compile --export-quant` exports with the fixed-point twin's
own op implementations (fixed_point.py), so its forward values are the chip's, bit for bit, and
adds a backward pass: straight-through gradients for every rounding and a surrogate gradient for
every spike. The trainable parameters are the float weights w and biases b of every conv2d and
linear node, initialised from the exported codes (w = code x weight_scale, b = bias_code x
input_scale x weight_scale / 2^bias_shift); each forward pass recomputes their codes, weight
scales, bias shift and requantization multipliers from them as neurotile's quantize pass does
(`synaptic_codes`, compiler/passes/quantize.cpp), so the forward is always what the chip runs for
the current weights. The activation grids (input_scale, out_scale, thresholds, level codes) stay
the exported ones: calibration is not repeated.

    graph, params = fixed_point_file.load("tiny-fixed.safetensors")
    model = QatModel(graph, params)
    actions = model(inputs)["actions"]      # == fixed_point.run(graph, params, inputs)["actions"]
    loss = (actions - target).abs().mean(); loss.backward()
    write_export(model, "tiny-fixed.safetensors", "tuned.safetensors")
    # neurotile compile tiny.safetensors --import-quant tuned.safetensors -o tuned.ntb

Every output is y = exact.detach() + (soft - soft.detach()): `exact` is the twin's value (the
handler of fixed_point.py on detached inputs), `soft` a float expression whose gradient is the
surrogate; soft - soft.detach() is exactly 0, so the forward value is the exact one.
"""
import math

import torch

import fixed_point
import fixed_point_file
from fixed_point_arith import grid_codes, on_grid, top

SYNAPTIC_OPS = ("conv2d", "linear")
# The float model's spike surrogate (neurons.py, SpikingJelly's default): the gradient of
# sigmoid(ALPHA x) at x = membrane - threshold in real units.
ALPHA = 4.0
BIAS_FRACTION_BITS = 12  # quantize.cpp kBiasFraction


# --- the quantize pass's codes, recomputed from float weights -------------------------------

def weight_codes(w, weight_bits):
    """quantize.cpp weight_codes: per output channel (axis 0) s = max|w| / (2^(b-1) - 1) (1 for
    an all-zero channel), codes clamp(round_half_even(w / s), +-top). One IEEE division and
    round half to even per element, as the C++."""
    t = float(top(weight_bits))
    flat = w.detach().reshape(w.shape[0], -1).to(torch.float64)
    m = flat.abs().max(dim=1).values
    s = torch.where(m > 0, m / t, torch.ones_like(m))
    codes = torch.round(flat / s.unsqueeze(1)).clamp_(-t, t)
    return codes.reshape(w.shape), s


def bias_fraction_bits(codes, bias, unit, membrane_bits):
    """quantize.cpp bias_fraction_bits: the largest f <= 12 with (taps x top + |b / unit|) 2^f <
    2^61 and |b / unit| 2^f < 2^52 for every channel (taps = sum |w code| of the channel). The
    C++ lowers one f channel by channel; both conditions only grow with f, so that is the
    largest f all channels satisfy."""
    t = float(top(membrane_bits))
    taps = codes.reshape(codes.shape[0], -1).abs().sum(dim=1)
    b = (bias.detach().to(torch.float64) / unit).abs()
    for f in range(BIAS_FRACTION_BITS, 0, -1):
        p = 2.0 ** f
        if not bool(((taps * t + b) * p >= 2.0 ** 61).any() | (b * p >= 2.0 ** 52).any()):
            return f
    return 0


def requant_factor(ratio):
    """ir/kernels/fixed_point.cpp requant_factor: ratio = f 2^e (f in [0.5, 1)), shift =
    clamp(31 - e, 0, 126), multiplier = round_half_even(ratio 2^shift) < 2^31."""
    if not ratio > 0:
        return 0, 0
    _, e = math.frexp(ratio)
    shift = min(max(31 - e, 0), 126)
    multiplier = round(math.ldexp(ratio, shift))  # Python's round: half to even
    if multiplier >= 1 << 31:
        raise ValueError(f"requantization factor {ratio} needs a multiplier of more than 31 bits;"
                         " the output scale is too small for its accumulator")
    return multiplier, shift


def synaptic_codes(w, b, s_in, s_out, weight_bits, membrane_bits):
    """quantize.cpp synaptic_codes: weight codes and scales, bias codes in 2^-f accumulator units
    (unit = s_in x scale), one requantization shift for all channels (that of the largest
    ratio unit / s_out) and a multiplier per channel."""
    codes, scale = weight_codes(w, weight_bits)
    unit = s_in * scale
    ratio = unit / s_out
    out = {"weight": codes, "weight_scale": scale}
    if b is not None:
        f = bias_fraction_bits(codes, b, unit, membrane_bits)
        out["bias"] = torch.round(b.detach().to(torch.float64) / unit * 2.0 ** f)
        out["bias_shift"] = f
    _, shift = requant_factor(float(ratio.max()) if ratio.numel() else 0.0)
    out["requant_shift"] = shift
    out["requant_multiplier"] = [round(math.ldexp(float(r), shift)) for r in ratio.tolist()]
    return out


# --- straight-through and surrogate pieces --------------------------------------------------

def _ste(value, soft):
    """value forward (exactly), the gradient of `soft` backward."""
    return value.detach() + (soft - soft.detach())


def _clipped_ste_codes(x, scale, bits):
    """codes x scale of grid_codes forward; gradient 1 where |x / scale| <= top (inside the
    saturation), 0 outside (a clipped straight-through estimator)."""
    q = grid_codes(x.detach(), scale, bits).to(torch.float64) * scale
    inside = ((x.detach() / scale).abs() <= top(bits)).to(torch.float64)
    return _ste(q, x * inside)


class _SpikeSurrogate(torch.autograd.Function):
    """The exact spikes forward; d spike / d membrane = ALPHA sigmoid'(ALPHA x) backward, x the
    real distance of the (pre-reset) membrane from the threshold."""

    @staticmethod
    def forward(ctx, spikes, x):
        ctx.save_for_backward(x)
        return spikes

    @staticmethod
    def backward(ctx, grad):
        (x,) = ctx.saved_tensors
        sg = torch.sigmoid(ALPHA * x)
        return None, grad * ALPHA * sg * (1.0 - sg)


class QatModel(torch.nn.Module):
    """The exported fixed-point graph with float trainable weights (module docstring)."""

    def __init__(self, graph, params):
        super().__init__()
        self.graph = graph
        self.params = dict(params)
        self.nodes = {n["name"]: fixed_point.Node(n) for n in graph["nodes"]}
        self.weights = torch.nn.ParameterDict()
        self.biases = torch.nn.ParameterDict()
        self._keys = {}  # node name -> parameter key in ParameterDicts (no dots allowed)
        for name, node in self.nodes.items():
            if node.op not in SYNAPTIC_OPS:
                continue
            key = f"n{len(self._keys)}"
            self._keys[name] = key
            codes = params[node.params["weight"]].to(torch.float64)
            scale = torch.tensor(node.attr("weight_scale"), dtype=torch.float64)
            shape = [-1] + [1] * (codes.dim() - 1)
            self.weights[key] = torch.nn.Parameter(codes * scale.reshape(shape))
            if "bias" in node.params:
                f = int(node.attr("bias_shift", 0))
                unit = node.attr("input_scale") * scale
                bias = params[node.params["bias"]].to(torch.float64) * unit / 2.0 ** f
                self.biases[key] = torch.nn.Parameter(bias)

    def synaptic_nodes(self):
        return list(self._keys)

    def node_parameters(self, name):
        """The trainable tensors of synaptic node `name`: its weight and, if it has one, bias."""
        key = self._keys[name]
        return [self.weights[key]] + ([self.biases[key]] if key in self.biases else [])

    def codes(self, name):
        """The codes and attributes the quantize pass makes from node `name`'s current float
        weights (synaptic_codes)."""
        node, key = self.nodes[name], self._keys[name]
        b = self.biases[key] if key in self.biases else None
        return synaptic_codes(self.weights[key], b, node.attr("input_scale"),
                              node.attr("out_scale"), int(node.attr("weight_bits")),
                              int(node.attr("membrane_bits")))

    def fixed_point_graph(self):
        """(graph, params) of the fixed-point form for the current weights: the exported graph
        with each synaptic node's codes, weight_scale, bias_shift and requantization replaced."""
        graph = dict(self.graph)
        params = dict(self.params)
        nodes = []
        for record in self.graph["nodes"]:
            if record["name"] in self._keys:
                record = _with_codes(record, self.codes(record["name"]), params)
            nodes.append(record)
        graph["nodes"] = nodes
        return graph, params

    def forward(self, inputs, keep=None, precision="f64"):
        handlers = {"conv2d": self._synaptic, "linear": self._synaptic, "lif": _lif,
                    "multispike": _multispike, "tanh": _tanh, "wta_topk": _wta_topk}
        return fixed_point.run(self.graph, self.params, inputs, keep=keep, precision=precision,
                               handlers=handlers, round_output=_on_grid_ste)

    def _synaptic(self, node, ins, params, ctx):
        """The exact op on the recomputed codes; backward: the float conv2d / linear of the
        straight-through input codes and weights plus the bias, masked where the output
        saturates."""
        (x,) = ins
        key = self._keys[node.name]
        q = self.codes(node.name)
        exact_node = _node_with_codes(node, q)  # its params name the roles' own keys below
        local = {role: q[role] for role in ("weight", "bias") if role in q}
        exact_node.params = {role: role for role in local}
        exact = fixed_point.HANDLERS[node.op](exact_node, [x.detach()], local, ctx)
        bits, s_in = int(node.attr("membrane_bits")), node.attr("input_scale")
        xq = _clipped_ste_codes(x, s_in, bits)
        w = self.weights[key]
        shape = [-1] + [1] * (w.dim() - 1)
        wq = _ste(q["weight"] * q["weight_scale"].reshape(shape), w)
        b = self.biases[key] if key in self.biases else None
        if node.op == "linear":
            soft = torch.nn.functional.linear(xq, wq, b)
        else:
            pad = int(node.attr("padding"))
            if pad:
                ci = x.shape[1]
                pv = torch.zeros(ci, dtype=torch.float64)
                if node.has("pad_value"):
                    pv = on_grid(torch.tensor(node.attr("pad_value"), dtype=torch.float64), s_in,
                                 bits)
                S, _, H, W = xq.shape
                frame = pv.reshape(1, ci, 1, 1).expand(S, ci, H + 2 * pad, W + 2 * pad)
                inner = torch.nn.functional.pad(xq, (pad, pad, pad, pad))
                mask = torch.nn.functional.pad(torch.ones_like(xq), (pad, pad, pad, pad))
                xq = inner + frame * (1 - mask)
            soft = torch.nn.functional.conv2d(xq, wq, b, stride=int(node.attr("stride")),
                                              groups=int(node.attr("groups", 1)))
        inside = ((exact / node.attr("out_scale")).abs() < top(bits)).to(torch.float64)
        return _ste(exact, soft * inside)


def _node_with_codes(node, q):
    """A copy of fixed_point.Node `node` with the attributes synaptic_codes recomputed."""
    copy = fixed_point.Node({"name": node.name, "op": node.op, "inputs": node.inputs,
                             "outputs": node.outputs, "params": dict(node.params)})
    copy.attrs = dict(node.attrs)
    copy.attrs["weight_scale"] = q["weight_scale"].tolist()
    copy.attrs["requant_shift"] = q["requant_shift"]
    copy.attrs["requant_multiplier"] = q["requant_multiplier"]
    if "bias_shift" in q:
        copy.attrs["bias_shift"] = q["bias_shift"]
    return copy


def _with_codes(record, q, params):
    """The export record of a synaptic node with recomputed codes (stored into `params` under
    the record's own keys, in the keys' integer dtype) and attributes ([type, value] pairs as the
    export stores them)."""
    record = dict(record)
    attrs = dict(record.get("attrs", {}))
    attrs["weight_scale"] = ["floats", q["weight_scale"].tolist()]
    attrs["requant_shift"] = ["int", q["requant_shift"]]
    attrs["requant_multiplier"] = ["ints", q["requant_multiplier"]]
    if "bias_shift" in q:
        attrs["bias_shift"] = ["int", q["bias_shift"]]
    record["attrs"] = attrs
    for role in ("weight", "bias"):
        if role in q:
            key = record["params"][role]
            params[key] = q[role].to(params[key].dtype)
    return record


def _lif(node, ins, params, ctx):
    """The exact spikes (fixed_point.op_lif); backward: the same integer membrane recursion in
    float64 (its forward values are op_lif's integers: every one is below 2^53) with
    straight-through roundings (input codes, clipped at the saturation; the leak's shift or
    rounding; the membrane's saturation, clipped) and the spike surrogate at x = (V -
    threshold_code) x membrane_scale, the pre-reset membrane's real distance from the threshold;
    the reset is detached (SpikingJelly's detach_reset, as the float model)."""
    (x,) = ins
    exact = fixed_point.op_lif(node, [x.detach()], params, ctx)
    bits, s_in = int(node.attr("membrane_bits")), node.attr("input_scale")
    tau = float(node.attr("tau"))
    threshold = float(node.attr("threshold_code"))
    hard = node.has("reset_code")
    reset = float(node.attr("reset_code")) if hard else 0.0
    decay_input = bool(node.attrs.get("decay_input", True))
    scale = float(node.attrs.get("membrane_scale", s_in))
    mant, exp = math.frexp(tau)
    shift = exp - 1 if mant == 0.5 and exp >= 1 else -1
    t = float(top(bits))
    codes = grid_codes(x.detach(), s_in, bits).to(torch.float64)
    inside = ((x.detach() / s_in).abs() <= t).to(torch.float64)
    c = _ste(codes, x / s_in * inside)
    v = torch.full(c.shape[1:], reset, dtype=torch.float64)
    out = []
    for step in range(c.shape[0]):
        d = c[step] - (v - reset) if decay_input else v - reset
        # the leak: d >> k (floor) for tau = 2^k, else round_half_even(d / tau), as op_lif;
        # straight through (the gradient of d / tau)
        leak = _ste(torch.floor(d / tau) if shift >= 0 else torch.round(d / tau), d / tau)
        u = v + leak if decay_input else v - leak + c[step]
        u = u.clamp(-t, t)  # saturation: the clamp's gradient is the clipped straight-through
        s = _SpikeSurrogate.apply(exact[step], (u - threshold) * scale)
        sd = s.detach()
        v = (1.0 - sd) * u + sd * reset if hard else u - sd * threshold
        out.append(s)
    return torch.stack(out, 0)


def _multispike(node, ins, params, ctx):
    """The exact counts n / norm (fixed_point.op_multispike); backward: the float model's
    straight-through estimator of round(clamp(g x code, 0, D)): d n / d code = g inside [0, D],
    0 outside, with g the gain per code the level codes encode (level k at (k - 1/2) / g)."""
    (x,) = ins
    exact = fixed_point.op_multispike(node, [x.detach()], params, ctx)
    D = int(node.attr("D"))
    norm = float(node.attrs.get("norm", float(D)))
    levels = [float(v) for v in node.attr("level_codes")]
    g = (D - 1) / (levels[-1] - levels[0]) if D > 1 else 0.5 / levels[0]
    n = g * x / node.attr("input_scale")
    inside = ((n.detach() >= 0) & (n.detach() <= D)).to(torch.float64)
    return _ste(exact, n * inside / norm)


def _wta_topk(node, ins, params, ctx):
    """The exact 0/1 selection (fixed_point.op_wta_topk); backward a straight-through of the
    scores, d win / d r = 1 / (1 + max r of the row) elementwise (the float model's WTA has no
    gradient: without this the query and key projections feeding it would learn nothing)."""
    exact = fixed_point.op_wta_topk(node, [x.detach() for x in ins], params, ctx)
    r = ins[0]
    peak = r.detach().amax(dim=-1, keepdim=True).clamp(min=0)
    return _ste(exact, r / (1.0 + peak))


def _tanh(node, ins, params, ctx):
    """The C library's tanh (fixed_point.op_tanh) forward, torch.tanh's gradient backward."""
    (x,) = ins
    return _ste(fixed_point.op_tanh(node, [x.detach()], params, ctx), torch.tanh(x))


def _on_grid_ste(y, scale, bits):
    """A real output onto its out_scale grid (fixed_point_arith.on_grid) forward; a clipped
    straight-through gradient (1 inside the saturation, 0 outside) backward."""
    return _clipped_ste_codes(y, scale, bits)




def write_export(model, source, path):
    """Writes the fixed-point export `source` (the file QatModel was made from) with the model's
    current codes to `path`: every conv2d and linear node's weight and bias codes (in the
    file's dtype) and its weight_scale, requant_multiplier, requant_shift and bias_shift; every
    other byte of the graph JSON and every other tensor as read. `neurotile compile CKPT
    --import-quant PATH` compiles it (tools/import_quant.h)."""
    import json
    from safetensors_io import read_safetensors, write_safetensors
    arrays, metadata = read_safetensors(source)
    dtypes = fixed_point_file._file_dtypes(source)
    if any(d in ("BF16", "F16") for d in dtypes.values()):
        raise ValueError(f"{source}: a BF16 or F16 tensor would be written back as F32; "
                         "write_export keeps only I8, I32, I64, F32 and F64 tensors")
    graph = json.loads(metadata["graph"])
    params = dict(model.params)
    changed = []
    for record in graph["nodes"]:
        if record["name"] not in model._keys:
            continue
        updated = _with_codes(record, model.codes(record["name"]), params)
        record["attrs"] = updated["attrs"]
        changed += [record["params"][r] for r in ("weight", "bias") if r in record["params"]]
    for key in changed:
        codes = params[key]
        arrays[key] = codes.numpy().astype(arrays[key].dtype)
        if not (arrays[key] == codes.numpy()).all():
            raise ValueError(f"tensor '{key}': a code does not fit its dtype {dtypes[key]}")
    meta = dict(metadata)
    meta["graph"] = json.dumps(graph, separators=(",", ":"), ensure_ascii=False)
    write_safetensors(path, arrays, meta)


__all__ = ["QatModel", "write_export", "synaptic_codes", "weight_codes", "requant_factor",
           "bias_fraction_bits"]
