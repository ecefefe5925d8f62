import random
import unittest

import torch

import _paths  # noqa: F401  (puts models/torch on sys.path)
from fixed_point_arith import (InexactError, dyadic_grid, exact_matmul, grid_codes,
                               pairwise_sum, requantize)


def reference_requantize(acc, m, s, bits):
    """ir::kernels::requantize_wide in Python integers (unbounded): the definition."""
    p = acc * m
    q = p
    if s > 0:
        q = p >> s
        r, half = p - (q << s), 1 << (s - 1)
        if r > half or (r == half and q & 1):
            q += 1
    t = (1 << (bits - 1)) - 1
    return max(-t, min(t, q))


def reference_pairwise(terms):
    """ir/kernels/summation.h, literally."""
    def rec(b, e):
        if e - b <= 16:
            s = 0.0
            for i in range(b, e):
                s += terms[i]
            return s
        mid = b + (e - b) // 2
        return rec(b, mid) + rec(mid, e)
    return rec(0, len(terms))


class RequantizeEqualsUnboundedIntegers(unittest.TestCase):
    def test_every_shift_random_and_extreme_accumulators_and_exact_ties(self):
        rng = random.Random(3)
        for s in range(127):
            accs = [rng.randint(-2 ** 63, 2 ** 63 - 1) for _ in range(60)]
            accs += [rng.randint(-2 ** 40, 2 ** 40) for _ in range(60)]
            accs += [-2 ** 63, 2 ** 63 - 1, 0, 1, -1]
            ms = [rng.randint(0, 2 ** 31 - 1) for _ in accs]
            for k in range(-4, 4):  # acc * m = (2k + 1) 2^(s-1): ties, both parities of q
                for j in (0, 30):
                    e = s - 1 - j
                    if e >= 0 and ((2 * k + 1) << e).bit_length() < 63:
                        accs.append((2 * k + 1) << e)
                        ms.append(1 << j)
            for bits in (9, 24, 62):
                got = requantize(torch.tensor(accs), torch.tensor(ms), s, bits).tolist()
                want = [reference_requantize(a, m, s, bits) for a, m in zip(accs, ms)]
                self.assertEqual(got, want, f"shift {s}, bits {bits}")

    def test_small_accumulators_take_the_64_bit_path_and_agree(self):
        rng = random.Random(4)
        for s in (0, 1, 17, 31, 32, 45, 62):
            accs = [rng.randint(-2 ** 31, 2 ** 31) for _ in range(200)] + [2 ** 31, -2 ** 31]
            ms = [rng.randint(0, 2 ** 31 - 1) for _ in accs]
            got = requantize(torch.tensor(accs), torch.tensor(ms), s, 24).tolist()
            self.assertEqual(got, [reference_requantize(a, m, s, 24) for a, m in zip(accs, ms)])

    def test_the_most_negative_accumulator_alone(self):
        # int64 abs(-2^63) wraps to -2^63: the path choice must not be fooled by it
        for s, m in ((1, 1), (62, 3), (40, 2 ** 31 - 1)):
            got = requantize(torch.tensor([-2 ** 63]), torch.tensor([m]), s, 62).tolist()
            self.assertEqual(got, [reference_requantize(-2 ** 63, m, s, 62)])

    def test_a_multiplier_of_31_bits_is_refused(self):
        with self.assertRaises(InexactError):
            requantize(torch.tensor([1]), torch.tensor([2 ** 31]), 3, 24)


class CodesRoundHalfToEvenAndSaturate(unittest.TestCase):
    def test_ties_go_to_even_and_large_values_saturate(self):
        x = torch.tensor([0.5, 1.5, 2.5, -0.5, -1.5, 1e30, -1e30], dtype=torch.float64)
        self.assertEqual(grid_codes(x, 1.0, 8).tolist(), [0, 2, 2, 0, -2, 127, -127])


class PairwiseSumFollowsTheKernelsOrder(unittest.TestCase):
    def test_sums_equal_the_literal_recursion_bit_for_bit(self):
        rng = random.Random(5)
        for n in (1, 15, 16, 17, 33, 64, 100, 768, 3072):
            rows = [[rng.uniform(-1, 1) * 10 ** rng.randint(-8, 8) for _ in range(n)]
                    for _ in range(3)]
            got = pairwise_sum(torch.tensor(rows, dtype=torch.float64)).tolist()
            self.assertEqual(got, [reference_pairwise(r) for r in rows], f"n = {n}")


class ExactMatmulRefusesWhatDependsOnOrder(unittest.TestCase):
    def test_grid_of_dyadic_values(self):
        self.assertEqual(dyadic_grid(torch.tensor([0.75, 3.0, 0.0], dtype=torch.float64)), -2)
        self.assertEqual(dyadic_grid(torch.zeros(3, dtype=torch.float64)), 0)

    def test_small_integers_multiply_exactly(self):
        a = torch.randint(0, 5, (3, 4, 7)).to(torch.float64)
        b = torch.randint(0, 2, (3, 7, 5)).to(torch.float64)
        want = torch.matmul(a.to(torch.int64), b.to(torch.int64)).to(torch.float64)
        self.assertTrue(torch.equal(exact_matmul(a, b, "test"), want))

    def test_thirds_are_refused(self):
        a = torch.full((2, 3), 1.0 / 3.0, dtype=torch.float64)
        with self.assertRaises(InexactError):
            exact_matmul(a, a.t(), "thirds")


if __name__ == "__main__":
    unittest.main()
