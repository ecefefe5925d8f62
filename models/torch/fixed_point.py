"""The fixed-point twin: runs the graph `neurotile compile --export-quant FILE.safetensors`
exports (the graph after the quantize stage) as neurotile's C++ fixed-point interpreter does
(ir/interpreter.cpp, ir/kernels/fixed_point.cpp), bit for bit.

    graph, params = fixed_point_file.load("tiny-fixed.safetensors")
    values = run(graph, params, inputs)          # inputs: {graph input name: array}
    values["actions"], values["sie.layer.0.attention.q"], ...

Values are held as neurotile holds them: float64 tensors of code x scale (exact), [T, ...] for a
timed value and the value's own shape for a fixed one. Nodes run in the file's (topological)
order; each op's fixed-point definition (docs/ir.md "Fixed-point form") is reproduced with the
exactness argument in its handler's docstring, and fixed_point_arith.py holds the integer
arithmetic. An op without a handler here is refused by name.
"""
import math

import torch

from fixed_point_arith import (InexactError, TWO53, exact_matmul, grid_codes, on_grid,
                               pairwise_sum, requantize, saturate, top)


class UnsupportedOp(NotImplementedError):
    """The graph holds an op (or a form of one) the twin does not implement."""


# ir/op_registry.h TimingRule per op (ir/ops.def); every other op follows its inputs.
ALWAYS_TIMED = {"lif", "cuba_lif", "delay"}
ALWAYS_FIXED = {"mean_t"}


class Node:
    """One node of the exported graph, with its attributes decoded ([type, value] pairs)."""

    def __init__(self, record):
        self.name = record["name"]
        self.op = record["op"]
        self.inputs = record["inputs"]
        self.outputs = record["outputs"]
        self.params = record.get("params", {})
        self.attrs = {k: _attr_value(v) for k, v in record.get("attrs", {}).items()}

    def attr(self, key, default=None):
        if key in self.attrs:
            return self.attrs[key]
        if default is None:
            raise ValueError(f"node '{self.name}' ({self.op}) has no attribute '{key}'")
        return default

    def has(self, key):
        return key in self.attrs


def _float(v):
    return float(v) if isinstance(v, str) else v  # "inf", "-inf", "nan" are strings


_ATTR_TYPES = ("bool", "int", "float", "string", "ints", "floats")


def _attr_value(v):
    """An attribute as fixed_point_file.load gives it (a plain value), or as the file stores it
    (a [type, value] pair; "inf", "-inf", "nan" for non-finite floats)."""
    if isinstance(v, list) and len(v) == 2 and isinstance(v[0], str) and v[0] in _ATTR_TYPES:
        kind, value = v
        if kind == "float":
            return _float(value)
        if kind == "floats":
            return [_float(x) for x in value]
        return value
    return v


def _bits(node):
    bits = int(node.attr("membrane_bits"))
    if not 2 <= bits <= 62:
        raise ValueError(f"node '{node.name}': membrane_bits {bits} is out of range; use 2 to 62")
    return bits


def _input_scale(node):
    s = node.attr("input_scale")
    if not s > 0:
        raise ValueError(f"node '{node.name}': input_scale {s} must be positive")
    return s


def _integer_param(params, node, role, dtype=torch.int64):
    key = node.params.get(role)
    if key is None:
        return None
    t = params[key]
    if t.is_floating_point():
        if not bool(torch.all(t == torch.round(t))):
            raise ValueError(f"node '{node.name}': parameter '{role}' ({key}) holds non-integers;"
                             " a fixed-point graph stores integer codes")
    return t.to(dtype)


def _real_param(params, node, role):
    key = node.params.get(role)
    return None if key is None else params[key].to(torch.float64)


# --- the integer ops (FixedPointForm integer_*) ---------------------------------------------

def _synaptic_output(node, sums, bound, params, channel_axis):
    """requantize_with_bias for every output: acc = sum * 2^f + bias (int64), then
    round_half_even(acc * multiplier[c] / 2^(requant_shift + f)) saturated, times out_scale.

    `bound` bounds |sum| (fan-in x max|x code| x max|w code|); acc stays exact in int64 when
    bound * 2^f + max|bias| < 2^63, checked here (the C++ computes the same int64 expression:
    quantize picks f so that it holds)."""
    bits = _bits(node)
    f = int(node.attr("bias_shift", 0))
    s = int(node.attr("requant_shift"))
    if not (0 <= f <= 30 and s >= 0 and s + f <= 126):
        raise ValueError(f"node '{node.name}': requant_shift {s} and bias_shift {f} are out of "
                         "range (>= 0, bias_shift <= 30, sum <= 126)")
    channels = sums.shape[channel_axis]
    bias = _integer_param(params, node, "bias")
    if bias is None:
        bias = torch.zeros(channels, dtype=torch.int64)
    mult = torch.tensor(node.attr("requant_multiplier"), dtype=torch.int64)
    if bias.numel() != channels or mult.numel() != channels:
        raise ValueError(f"node '{node.name}': bias and requant_multiplier need one entry per "
                         f"output channel ({channels})")
    max_bias = int(bias.abs().max()) if bias.numel() else 0
    if bound * 2 ** f + max_bias >= 2 ** 63:
        raise InexactError(f"node '{node.name}': the accumulator sum * 2^{f} + bias could leave "
                           "int64")
    shape = [1] * sums.dim()
    shape[channel_axis] = channels
    acc = sums * (1 << f) + bias.reshape(shape)
    codes = requantize(acc, mult.reshape(shape), s + f, bits)
    return codes.to(torch.float64) * node.attr("out_scale")


def _integer_sums(node, dense_sum, x_codes, w_codes, fan_in, pad_max=0):
    """Σ x_code · w_code, exactly: every partial sum is an integer with |·| <= bound = fan_in x
    max|x code| x max|w code|. An IEEE format with p significand bits holds every integer below
    2^p, so below 2^24 float32 products and sums of any order (torch's convolution or BLAS
    kernels, FMA or not) are exact, below 2^53 float64 ones are; `dense_sum` then runs in the
    narrowest such format (float32 convolutions are the fast ones). Else in int64 (bound <
    2^63 checked), slower but exact. The result is converted back to int64 exactly."""
    max_x = max(int(x_codes.abs().max()) if x_codes.numel() else 0, pad_max)
    max_w = int(w_codes.abs().max()) if w_codes.numel() else 0
    bound = fan_in * max_x * max_w
    for dtype, limit in ((torch.float32, 2 ** 24), (torch.float64, TWO53)):
        if bound < limit:
            sums = dense_sum(x_codes.to(dtype), w_codes.to(dtype))
            # A guard, not the proof: a convolution algorithm that is not a sum of the products
            # (Winograd, FFT) would leave non-integers here; torch's CPU kernels do not.
            if not torch.equal(sums, torch.round(sums)):
                raise InexactError(f"node '{node.name}': the {dtype} sums are not integers; "
                                   "the convolution or matmul kernel does not sum the products")
            return sums.to(torch.int64), bound
    if bound >= 2 ** 63:
        raise InexactError(f"node '{node.name}': sums of x codes times weight codes reach "
                           f"{bound}, beyond int64")
    return dense_sum(x_codes, w_codes), bound


def op_conv2d(node, ins, params, ctx):
    """Fixed-point conv2d: codes of x on input_scale, padded with the codes of pad_value (per
    channel), convolved with the integer weight codes (groups, stride), requantized per output
    channel (_synaptic_output). Batched over the S steps: each step is an independent image."""
    (x,) = ins
    bits, s_in = _bits(node), _input_scale(node)
    w = _integer_param(params, node, "weight")
    stride, pad = int(node.attr("stride")), int(node.attr("padding"))
    groups = int(node.attr("groups", 1))
    ci = x.shape[1]
    codes = grid_codes(x, s_in, bits)
    pad_codes = torch.zeros(ci, dtype=torch.int64)
    if node.has("pad_value"):
        pv = torch.tensor(node.attr("pad_value"), dtype=torch.float64)
        if pv.numel() != ci:
            raise ValueError(f"node '{node.name}': pad_value needs one entry per input channel")
        pad_codes = grid_codes(pv, s_in, bits)
    if pad:
        S, _, H, W = codes.shape
        padded = pad_codes.reshape(1, ci, 1, 1).expand(S, ci, H + 2 * pad, W + 2 * pad).clone()
        padded[:, :, pad:pad + H, pad:pad + W] = codes
        codes = padded
    fan_in = w.shape[1] * w.shape[2] * w.shape[3]

    def conv(xc, wc):
        if xc.is_floating_point():
            return torch.nn.functional.conv2d(xc, wc, stride=stride, groups=groups)
        return _int_conv2d(xc, wc, stride, groups)

    sums, bound = _integer_sums(node, conv, codes, w, fan_in,
                                int(pad_codes.abs().max()) if pad_codes.numel() else 0)
    return _synaptic_output(node, sums, bound, params, channel_axis=1)


def _int_conv2d(x, w, stride, groups):
    """int64 convolution (torch has none on the CPU): im2col (a copy) and an int64 matmul."""
    S, ci, H, W = x.shape
    co, cig, kh, kw = w.shape
    ho, wo = (H - kh) // stride + 1, (W - kw) // stride + 1
    patches = x.unfold(2, kh, stride).unfold(3, kw, stride)  # [S, ci, ho, wo, kh, kw]
    patches = patches.reshape(S, groups, cig, ho, wo, kh, kw).permute(0, 1, 3, 4, 2, 5, 6)
    patches = patches.reshape(S, groups, ho * wo, cig * kh * kw)
    wg = w.reshape(groups, co // groups, cig * kh * kw).transpose(1, 2)
    y = torch.matmul(patches, wg)  # [S, groups, ho*wo, co/groups]
    return y.permute(0, 1, 3, 2).reshape(S, co, ho, wo)


def op_linear(node, ins, params, ctx):
    """Fixed-point linear: codes of x on input_scale times the integer weight codes over the
    last axis, requantized per output channel (_synaptic_output)."""
    (x,) = ins
    bits, s_in = _bits(node), _input_scale(node)
    w = _integer_param(params, node, "weight")
    codes = grid_codes(x, s_in, bits)
    sums, bound = _integer_sums(node, lambda xc, wc: torch.matmul(xc, wc.t()), codes, w,
                                w.shape[1])
    return _synaptic_output(node, sums, bound, params, channel_axis=sums.dim() - 1)


def op_lif(node, ins, params, ctx):
    """Fixed-point LIF (docs/ir.md): an integer membrane V starting at R (reset_code; 0 for a
    soft reset); per step, with c the input code: V += leak(c - (V - R)) (decay_input) or
    V = V - leak(V - R) + c; leak(d) = d >> k (arithmetic shift: floor) for tau = 2^k, else
    round_half_even(d / tau) in double; V saturated to B bits; spike when V >= threshold_code;
    then V = R (hard reset) or V - threshold_code (soft).

    Exact in int64: |c|, |V|, |R| <= 2^(B-1), so |d| < 2^(B+1) and every sum stays below 2^(B+2)
    <= 2^64 / 4 for B <= 62. The double quotient is the C++'s only when d converts exactly,
    |d| < 2^53, i.e. B <= 51: checked for a tau that is not a power of two."""
    (x,) = ins
    bits, s_in = _bits(node), _input_scale(node)
    tau = node.attr("tau")
    if not tau > 0:
        raise ValueError(f"node '{node.name}': tau {tau} must be positive")
    mant, exp = math.frexp(tau)
    shift = exp - 1 if mant == 0.5 and exp >= 1 else -1
    if shift < 0 and bits > 51:
        raise InexactError(f"node '{node.name}': tau {tau} divides in double, exact only for "
                           "membrane_bits <= 51")
    threshold = int(node.attr("threshold_code"))
    hard = node.has("reset_code")
    reset = int(node.attr("reset_code")) if hard else 0
    decay_input = bool(node.attrs.get("decay_input", True))

    def leak(d):
        if shift >= 0:
            return d >> shift
        return torch.round(d.to(torch.float64) / tau).to(torch.int64)

    codes = grid_codes(x, s_in, bits)
    v = torch.full(codes.shape[1:], reset, dtype=torch.int64)
    out = torch.zeros(codes.shape, dtype=torch.float64)
    for t in range(codes.shape[0]):
        c = codes[t]
        u = v + leak(c - (v - reset)) if decay_input else v - leak(v - reset) + c
        u = saturate(u, bits)
        fire = u >= threshold
        out[t] = fire.to(torch.float64)
        v = torch.where(fire, torch.full_like(u, reset) if hard else u - threshold, u)
    return out


def op_multispike(node, ins, params, ctx):
    """Fixed-point multispike: n = the number of leading level codes k with code >= level[k]
    (for ascending level codes, as quantize makes them, the count of all such k), output n / norm
    (one IEEE division of small integers, as the C++ table output[k] = k / norm)."""
    (x,) = ins
    bits, s_in = _bits(node), _input_scale(node)
    D = int(node.attr("D"))
    norm = node.attrs.get("norm", float(D))
    levels = torch.tensor(node.attr("level_codes"), dtype=torch.int64)
    if levels.numel() != D:
        raise ValueError(f"node '{node.name}': level_codes has {levels.numel()} entries; "
                         f"it needs D = {D}")
    codes = grid_codes(x, s_in, bits)
    if bool(torch.all(levels[1:] >= levels[:-1])):
        # ascending: #{k : code >= level[k]} is the number of levels <= code
        level = torch.searchsorted(levels, codes, right=True)
    else:  # the C++ loop stops at the first level not reached
        level = torch.cumprod((codes.unsqueeze(-1) >= levels).to(torch.int64), dim=-1).sum(-1)
    return level.to(torch.float64) / norm


# --- the float handlers in double (FixedPointForm requantized_output) -------------------------

def op_constant(node, ins, params, ctx):
    """The parameter as doubles (exact: F32 or F64 to double); a timed constant holds step t at
    index t of its leading axis, which the [S, ...] layout already is."""
    value = _real_param(params, node, "value")
    return value if ctx["timed"] else value.unsqueeze(0)


def op_add(node, ins, params, ctx):
    a, b = ins
    return a + b


def op_negate(node, ins, params, ctx):
    return -ins[0]


def op_scale(node, ins, params, ctx):
    """x * factor, then * the per-channel scale: two IEEE products in the C++ order."""
    y = ins[0] * float(node.attrs.get("factor", 1.0))
    per_channel = _real_param(params, node, "scale")
    return y if per_channel is None else y * per_channel


def op_tanh(node, ins, params, ctx):
    """std::tanh of each element: math.tanh calls the same C library tanh (glibc's libm) the
    C++ calls; torch.tanh is its own vectorised approximation and may differ in the last bit."""
    x = ins[0]
    flat = [math.tanh(v) for v in x.reshape(-1).tolist()]
    return torch.tensor(flat, dtype=torch.float64).reshape(x.shape)


def _axis(node, rank):
    axis = int(node.attr("axis"))
    return axis + rank if axis < 0 else axis


def op_concat(node, ins, params, ctx):
    return torch.cat(ins, dim=_axis(node, ins[0].dim() - 1) + 1)


def op_slice(node, ins, params, ctx):
    x = ins[0]
    return x.narrow(_axis(node, x.dim() - 1) + 1, int(node.attr("start")),
                    int(node.attr("length")))


def op_reshape(node, ins, params, ctx):
    x = ins[0]
    return x.reshape([x.shape[0]] + [int(d) for d in node.attr("shape")])


def op_transpose(node, ins, params, ctx):
    return ins[0].permute([0] + [int(p) + 1 for p in node.attr("perm")])


def op_embedding(node, ins, params, ctx):
    """Rows of the table (F32 -> double, exact) for integer token ids in range."""
    ids = ins[0]
    table = _real_param(params, node, "weight")
    ok = (ids >= 0) & (ids < table.shape[0]) & (ids == torch.floor(ids))
    if not bool(ok.all()):
        raise ValueError(f"node '{node.name}': a token id is outside the table of "
                         f"{table.shape[0]} rows")
    return table[ids.to(torch.int64)]


def op_layernorm(node, ins, params, ctx):
    """ir/kernels/norms.cpp layernorm in double: mu = pairwise_sum(x) / n, var =
    pairwise_sum((x - mu)^2) / n, denom = sqrt(var + eps), y = (x - mu) / denom * w + b: the
    same IEEE operations in the same order."""
    x = ins[0]
    w, b = _real_param(params, node, "weight"), _real_param(params, node, "bias")
    n = float(x.shape[-1])
    mu = (pairwise_sum(x) / n).unsqueeze(-1)
    d = x - mu
    var = (pairwise_sum(d * d) / n).unsqueeze(-1)
    denom = torch.sqrt(var + node.attr("eps"))
    return (x - mu) / denom * w + b


def op_rmsnorm(node, ins, params, ctx):
    """rmsnorm in double: ms = pairwise_sum(x * x) / n, y = x / sqrt(ms + eps) * w."""
    x = ins[0]
    w = _real_param(params, node, "weight")
    ms = (pairwise_sum(x * x) / float(x.shape[-1])).unsqueeze(-1)
    return x / torch.sqrt(ms + node.attr("eps")) * w


def op_mean_t(node, ins, params, ctx):
    """y = 0, y += x_t for t = 0..T-1 in order, y /= T (the C++ loop; not torch.mean)."""
    x = ins[0]
    y = torch.zeros(x.shape[1:], dtype=torch.float64)
    for t in range(x.shape[0]):
        y = y + x[t]
    return (y / float(x.shape[0])).unsqueeze(0)


def op_mean_axis(node, ins, params, ctx):
    """Sum along the axis left to right from 0, then / length (the C++ loop)."""
    x = ins[0]
    axis = _axis(node, x.dim() - 1) + 1
    y = torch.zeros(x.select(axis, 0).shape, dtype=torch.float64)
    for a in range(x.shape[axis]):
        y = y + x.select(axis, a)
    return y / float(x.shape[axis])


def _heads(x, h):
    """[S, N, h*c] -> [S, h, N, c]."""
    S, N, width = x.shape
    return x.reshape(S, N, h, width // h).permute(0, 2, 1, 3)


def _merge_heads(y):
    """[S, h, N, c] -> [S, N, h*c]."""
    S, h, N, c = y.shape
    return y.permute(0, 2, 1, 3).reshape(S, N, h * c)


def _factor(node, y):
    """The factor last, one IEEE product of the exact sum (as sv_matmul and q_kv_matmul)."""
    f = float(node.attrs.get("factor", 1.0))
    return y if f == 1.0 else y * f


def op_qk_matmul(node, ins, params, ctx):
    """Per head r = q k^T, [h, Nq, Nk]: an exact_matmul (spikes and counts: small integers)."""
    q, k = ins
    h = int(node.attr("heads"))
    return exact_matmul(_heads(q, h), _heads(k, h).transpose(-1, -2), f"node '{node.name}'")


def op_sv_matmul(node, ins, params, ctx):
    s, v = ins
    h = int(node.attr("heads"))
    return _factor(node, _merge_heads(exact_matmul(s, _heads(v, h), f"node '{node.name}'")))


def op_kv_matmul(node, ins, params, ctx):
    """Per head kv = k^T v, [ck, h*cv]; with a key mask, the rows of k of keys whose mask is 0
    are zeroed first (as the C++ does)."""
    k, v = ins[0], ins[1]
    h = int(node.attr("heads"))
    if len(ins) == 3:
        k = k * (ins[2] != 0).to(torch.float64).unsqueeze(-1)
    kv = exact_matmul(_heads(k, h).transpose(-1, -2), _heads(v, h), f"node '{node.name}'")
    S, _, ck, cv = kv.shape  # [S, h, ck, cv] -> [S, ck, h*cv]
    return kv.permute(0, 2, 1, 3).reshape(S, ck, h * cv)


def op_q_kv_matmul(node, ins, params, ctx):
    q, kv = ins
    h = int(node.attr("heads"))
    S, ck, width = kv.shape
    kv_heads = kv.reshape(S, ck, h, width // h).permute(0, 2, 1, 3)  # [S, h, ck, cv]
    return _factor(node, _merge_heads(exact_matmul(_heads(q, h), kv_heads,
                                                   f"node '{node.name}'")))


def op_key_mask(node, ins, params, ctx):
    r, mask = ins
    return r * mask.reshape(mask.shape[0], 1, 1, -1)


def op_wta_topk(node, ins, params, ctx):
    """Per row of scores: candidates are keys with score > 0 (and a nonzero mask); the k best by
    score, ties to the lower key index (the C++ partial_sort's order), get 1. A stable
    descending sort gives that order; the scores are integers, compared exactly."""
    r = ins[0]
    k = int(node.attr("k"))
    cand = r > 0
    if len(ins) == 2:
        cand = cand & (ins[1] != 0).reshape(ins[1].shape[0], 1, 1, -1)
    key = torch.where(cand, r, torch.full_like(r, -1.0))
    vals, idx = torch.sort(key, dim=-1, descending=True, stable=True)
    take = (torch.arange(r.shape[-1]) < k) & (vals > 0)
    out = torch.zeros_like(r)
    out.scatter_(-1, idx, take.to(torch.float64))
    return out


HANDLERS = {
    "conv2d": op_conv2d, "linear": op_linear, "lif": op_lif, "multispike": op_multispike,
    "constant": op_constant, "add": op_add, "negate": op_negate, "scale": op_scale,
    "tanh": op_tanh, "concat": op_concat, "slice": op_slice, "reshape": op_reshape,
    "transpose": op_transpose, "embedding": op_embedding, "layernorm": op_layernorm,
    "rmsnorm": op_rmsnorm, "mean_t": op_mean_t, "mean_axis": op_mean_axis,
    "qk_matmul": op_qk_matmul, "sv_matmul": op_sv_matmul, "kv_matmul": op_kv_matmul,
    "q_kv_matmul": op_q_kv_matmul, "key_mask": op_key_mask, "wta_topk": op_wta_topk,
}
# Ops whose output is not rounded onto out_scale after the handler (their own integer forms).
INTEGER_FORMS = {"conv2d", "linear", "lif", "multispike"}


def supported_ops():
    return sorted(HANDLERS)


def run(graph, params, inputs, keep=None, precision="f64", handlers=None, round_output=on_grid):
    """Runs the exported fixed-point graph on `inputs` ({input value name: array, [T, ...] for a
    timed input}) and returns {value name: float64 tensor} of the graph outputs and the values
    named in `keep` (None: every value). Other values are released after their last use, as the
    C++ interpreter releases them, so a large graph holds only its live values. precision "f32"
    rounds the bound inputs to float32 first, as neurotile's interpreter does in its default f32
    mode (fixed-point nodes ignore the precision).

    `handlers` ({op: handler}) replaces the handlers of those ops and `round_output` the
    rounding of real outputs onto out_scale: qat.py's differentiable mode passes both (the same
    values, with gradients); the twin itself never does."""
    table = HANDLERS if handlers is None else {**HANDLERS, **handlers}
    T = int(graph["timesteps"])
    values_info = {v["name"]: v for v in graph["values"]}
    nodes = [Node(n) for n in graph["nodes"]]
    for n in nodes:
        if n.op != "input" and n.op not in table:
            raise UnsupportedOp(f"node '{n.name}': op '{n.op}' has no fixed-point form in the "
                                f"twin (it implements {', '.join(supported_ops())})")
        if n.op != "input" and not n.attrs.get("fixed_point", False):
            raise ValueError(f"node '{n.name}' ({n.op}) is not a fixed-point node; export the "
                             "graph after the quantize stage")
    missing = [name for name in graph["inputs"] if name not in inputs]
    if missing:
        raise ValueError(f"graph '{graph['model']}' needs input(s) {', '.join(missing)}")
    unknown = sorted(set(keep or ()) - set(values_info))
    if unknown:
        raise ValueError(f"value(s) to keep {', '.join(unknown)} are not values of graph "
                         f"'{graph['model']}'")
    kept = None if keep is None else set(keep) | set(graph["outputs"])
    last_use = {}
    for i, n in enumerate(nodes):
        for name in n.inputs:
            last_use[name] = i
    store = {}  # name -> (tensor, timed)
    for name in graph["inputs"]:
        info = values_info[name]
        x = torch.as_tensor(inputs[name]).to(torch.float64)
        timed = info["timing"] == "timed"
        expected = ([T] if timed else []) + list(info["shape"])
        if list(x.shape) != expected:
            raise ValueError(f"input '{name}' has shape {list(x.shape)}; {expected} is expected")
        if precision == "f32":
            x = x.to(torch.float32).to(torch.float64)
        store[name] = (x, timed)
    for i, n in enumerate(nodes):
        if n.op == "input":
            continue
        ins = [store[name] for name in n.inputs]
        any_timed = any(t for _, t in ins)
        if n.op in ALWAYS_TIMED:
            timed = True
        elif n.op in ALWAYS_FIXED:
            timed = False
        elif n.op == "constant":
            timed = bool(n.attrs.get("timed", False))
        else:
            timed = any_timed
        if n.op in ALWAYS_FIXED:
            stacked = [x for x, _ in ins]
        else:
            steps = T if timed else 1
            stacked = [x if t else x.unsqueeze(0).expand(steps, *x.shape) for x, t in ins]
        try:
            y = table[n.op](n, stacked, params, {"timed": timed, "T": T})
        except (InexactError, UnsupportedOp):
            raise
        except (ValueError, RuntimeError, IndexError) as e:
            raise type(e)(f"node '{n.name}' ({n.op}): {e}") from e
        if n.op not in INTEGER_FORMS and n.has("out_scale"):
            scale = n.attr("out_scale")
            if not scale > 0:
                raise ValueError(f"node '{n.name}': out_scale {scale} must be positive")
            y = round_output(y, scale, _bits(n))
        if not timed:
            y = y[0]  # the one step of a fixed value
        out = n.outputs[0]
        info = values_info[out]
        expected = ([T] if timed else []) + list(info["shape"])
        if list(y.shape) != expected or (info["timing"] == "timed") != timed:
            raise ValueError(f"node '{n.name}' ({n.op}) computed {list(y.shape)} "
                             f"({'timed' if timed else 'fixed'}); the graph declares "
                             f"'{out}' {info['timing']} {info['shape']}")
        store[out] = (y.contiguous(), timed)
        if kept is not None:
            for name in set(n.inputs):
                if last_use[name] == i and name not in kept:
                    del store[name]
    if kept is None:
        return {name: x for name, (x, _) in store.items()}
    return {name: store[name][0] for name in kept}


__all__ = ["run", "supported_ops", "UnsupportedOp", "InexactError", "HANDLERS", "top"]
