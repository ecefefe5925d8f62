"""The integer arithmetic of neurotile's fixed-point form (docs/ir.md "Fixed-point form",
ir/kernels/fixed_point.{h,cpp}) in torch, exact for every value it accepts.

Codes, accumulators and requantized results are int64 tensors. Where neurotile computes in
double, the functions here compute the same IEEE operations in float64 (torch's elementwise
float64 add, subtract, multiply, divide, sqrt and round are correctly rounded, as the C++ ones
are: the C++ build has no -march flag and no -ffast-math, so nothing is contracted into FMA).
Every bound that keeps an intermediate exact is either proven below or checked at run time; a
check that fails raises `InexactError` naming the node instead of returning a rounded number.
"""
import torch

TWO53 = 2 ** 53
MASK32 = (1 << 32) - 1


class InexactError(ValueError):
    """An intermediate would leave the range in which the twin reproduces neurotile exactly."""


def top(bits):
    """The largest code of `bits` bits: 2^(bits-1) - 1 (the range is symmetric)."""
    return (1 << (bits - 1)) - 1


def grid_codes(x, scale, bits):
    """ir::kernels CodeGrid: clamp(round_half_even(x / scale), +-top(bits)) as int64.

    x / scale is one IEEE division, as in C++; torch.round rounds half to even, as nearbyint in
    the default rounding mode does (for |v| >= 2^52 both return v, already an integer). The clamp
    happens in double before the conversion, as in C++, so a huge value saturates. |code| <
    2^61 < 2^63: the int64 conversion is exact."""
    t = float(top(bits))
    return torch.round(x / scale).clamp_(-t, t).to(torch.int64)


def on_grid(y, scale, bits):
    """A real output rounded onto its out_scale grid (run_fixed_point's last loop): the code
    times the scale, a double holding code x scale exactly (|code| < 2^53, scale a power of
    two; a non-power-of-two scale rounds that one product as the C++ does)."""
    return grid_codes(y, scale, bits).to(torch.float64) * scale


def saturate(v, bits):
    t = top(bits)
    return v.clamp(-t, t)


def requantize(acc, multiplier, shift, bits):
    """ir::kernels::requantize: round_half_even(acc * multiplier / 2^shift), saturated to
    `bits`, exact for every int64 acc, 0 <= multiplier < 2^31, shift in [0, 126], bits <= 62.

    The product needs up to 94 bits (|acc| < 2^63, multiplier < 2^31), so it is held in two int64
    limbs, p = HI * 2^32 + d with 0 <= d < 2^32, and never formed whole:
      a1 = acc >> 32 (|a1| <= 2^31), a0 = acc & (2^32 - 1); P1 = a1 * m (|P1| < 2^62) and
      P0 = a0 * m (0 <= P0 < 2^63) are exact int64 products; HI = P1 + (P0 >> 32) (|HI| < 2^62 +
      2^31) and d = P0 & (2^32 - 1) give p = a1 m 2^32 + a0 m = acc * m exactly.
    floor(p / 2^s) = q and the remainder r = p - q 2^s in [0, 2^s) then round as the C++ does
    (up when r > 2^(s-1), or r = 2^(s-1) and q is odd):
      s = 0:       q = p. HI is clamped to [-2^29 - 1, 2^29] first: beyond it |p| > 2^61 > top
                   saturates either way, within it HI * 2^32 + d stays below 2^62.
      1 <= s < 32: q = HI * 2^(32-s) + (d >> s), r = d & (2^s - 1). HI is clamped to
                   [-2^(29+s) - 1, 2^(29+s)]: beyond it |q| >= 2^61 saturates whatever the
                   rounding adds, within it |q| <= 2^61 + 2^(32-s).
      s = 32:      q = HI, r = d.
      32 < s < 95: k = s - 32 in [1, 62]: q = HI >> k (floor), r = rh * 2^32 + d with
                   rh = HI & (2^k - 1); r against 2^(s-1) = 2^(k-1) * 2^32 is rh against
                   2^(k-1), then d against 0 when they are equal.
      s >= 95:     |p| < 2^94 <= 2^(s-1), so |p / 2^s| < 1/2 and the result is 0.
    """
    shift = int(shift)
    if not 0 <= shift <= 126:
        raise InexactError(f"requantization shift {shift} is outside [0, 126]")
    if not 2 <= bits <= 62:
        raise InexactError(f"membrane_bits {bits} is outside [2, 62]")
    m = torch.as_tensor(multiplier, dtype=torch.int64)
    if m.numel() and (int(m.min()) < 0 or int(m.max()) >= 1 << 31):
        raise InexactError("a requantization multiplier is outside [0, 2^31)")
    acc = acc.to(torch.int64)
    if shift >= 95:
        return torch.zeros_like(acc)
    # max|acc| in Python integers (int64 abs would wrap -2^63 round to itself)
    max_acc = max(int(acc.max()), -int(acc.min())) if acc.numel() else 0
    max_m = int(m.max()) if m.numel() else 0
    if shift <= 62 and max_acc * max_m < 2 ** 63 and acc.numel():
        # The C++ 64-bit path: the whole product fits int64 (Python integers check the bound).
        p = acc * m
        q = p >> shift
        if shift == 0:
            return saturate(q, bits)
        r = p & ((1 << shift) - 1)
        half = 1 << (shift - 1)
        up = (r > half) | ((r == half) & ((q & 1) == 1))
        return saturate(q + up.to(torch.int64), bits)
    a1 = acc >> 32
    a0 = acc & MASK32
    p1 = a1 * m
    p0 = a0 * m
    hi = p1 + (p0 >> 32)
    d = p0 & MASK32
    if shift == 0:
        hi = hi.clamp(-(1 << 29) - 1, 1 << 29)
        return saturate(hi * (1 << 32) + d, bits)
    if shift < 32:
        lim = 1 << (29 + shift)
        hi = hi.clamp(-lim - 1, lim)
        q = hi * (1 << (32 - shift)) + (d >> shift)
        r = d & ((1 << shift) - 1)
        half = 1 << (shift - 1)
        up = (r > half) | ((r == half) & ((q & 1) == 1))
    elif shift == 32:
        q = hi
        half = 1 << 31
        up = (d > half) | ((d == half) & ((q & 1) == 1))
    else:
        k = shift - 32
        q = hi >> k
        rh = hi & ((1 << k) - 1)
        hh = 1 << (k - 1)
        above = (rh > hh) | ((rh == hh) & (d > 0))
        tie = (rh == hh) & (d == 0)
        up = above | (tie & ((q & 1) == 1))
    return saturate(q + up.to(torch.int64), bits)


def dyadic_grid(x):
    """The largest power of two g such that every element of the float64 tensor x is an integer
    multiple of g (1.0 for an all-zero tensor), as an exponent e (g = 2^e).

    For x != 0, frexp gives x = f * 2^E with |f| in [0.5, 1); |f| * 2^53 is an integer below 2^53
    (a double has 53 significand bits), its lowest set bit 2^z (M & -M) gives the lowest set bit
    of x: 2^(E - 53 + z). Tensors of integers (spikes, unit counts) stop at the first test: any
    grid of 1 or coarser serves exact_matmul's argument, so 2^0 is returned for them."""
    if bool(torch.equal(x, torch.round(x))):
        return 0
    nz = x[x != 0]
    if nz.numel() == 0:
        return 0
    f, e = torch.frexp(nz.abs())
    mant = (f * TWO53).to(torch.int64)
    low = torch.log2((mant & -mant).to(torch.float64)).to(torch.int64)
    return int((e.to(torch.int64) - 53 + low).min())


def exact_matmul(a, b, what):
    """a @ b in float64, checked to be the exact sum neurotile's Eigen products also give.

    With a on the grid 2^ea and b on 2^eb (dyadic_grid), every product a_i b_j and every partial
    sum of them is an integer multiple of 2^(ea+eb); when sum_k |a_ik| |b_kj| < 2^53 * 2^(ea+eb)
    every partial sum in ANY order is exactly representable, so the C++ (Eigen, any blocking) and
    torch (any BLAS, with or without FMA) both return the exact sum. The bound is computed as
    |a| @ |b| on the codes: below 2^53 that product is itself exact, at or above it it rounds to
    at least 2^53, so the check never passes wrongly. Raises InexactError otherwise (values
    that are not dyadic, e.g. counts n / 3, fail it: their sums would depend on the order)."""
    ea, eb = dyadic_grid(a), dyadic_grid(b)
    ca = a if ea == 0 else a * 2.0 ** -ea  # exact: multiplication by a power of two
    cb = b if eb == 0 else b * 2.0 ** -eb
    if ca.numel() and cb.numel():
        # first the coarse bound K max|ca| max|cb|, in Python integers (exact: the codes are
        # integers); only when it fails the sharper max of |ca| @ |cb|
        bound = ca.shape[-1] * int(ca.abs().max()) * int(cb.abs().max())
        if bound >= TWO53:
            bound = float((ca.abs() @ cb.abs()).max()) if ca.shape[-1] else 0.0
        if bound >= TWO53:
            raise InexactError(f"{what}: the product's sums reach {bound:.3g} units of "
                               f"2^{ea + eb}, beyond the 2^53 a double holds exactly")
    return a @ b


def pairwise_sum(x):
    """ir/kernels/summation.h pairwise_sum over the last axis of a float64 tensor, vectorised
    over the other axes: blocks of up to 16 terms summed left to right from 0, longer ranges
    split at begin + (end - begin) / 2 and their two sums added. Same IEEE additions in the
    same order as the C++, so the same double."""
    n = x.shape[-1]
    if n <= 16:
        s = torch.zeros(x.shape[:-1], dtype=torch.float64)
        for i in range(n):
            s = s + x[..., i]
        return s
    mid = n // 2
    return pairwise_sum(x[..., :mid]) + pairwise_sum(x[..., mid:])
