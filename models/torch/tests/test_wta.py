import itertools
import unittest

import torch

import _paths  # noqa: F401
from neurons import wta_topk


def reference_wta(row, k, valid):
    """Eq. (wta_selection) by sorting: valid keys with r > 0, by (-r, index), first k."""
    cands = sorted((j for j in range(len(row)) if valid[j] and row[j] > 0), key=lambda j: (-row[j], j))
    return [1.0 if j in cands[:k] else 0.0 for j in range(len(row))]


class WtaTopK(unittest.TestCase):
    def test_ties_at_the_kth_place_go_to_the_lower_key_index(self):
        r = torch.tensor([[1.0, 3.0, 2.0, 3.0, 2.0, 2.0]])
        self.assertEqual(wta_topk(r, 3, None)[0].tolist(), [0, 1, 1, 1, 0, 0])
        self.assertEqual(wta_topk(r, 4, None)[0].tolist(), [0, 1, 1, 1, 1, 0])

    def test_only_positive_entries_win_even_when_fewer_than_k(self):
        r = torch.tensor([[0.0, 2.0, 0.0, 1.0]])
        self.assertEqual(wta_topk(r, 4, None)[0].tolist(), [0, 1, 0, 1])
        self.assertEqual(wta_topk(torch.zeros(1, 5), 2, None).sum().item(), 0)

    def test_invalid_keys_never_win_and_do_not_take_a_place(self):
        r = torch.tensor([[5.0, 5.0, 1.0, 1.0]])
        valid = torch.tensor([False, True, True, True])
        self.assertEqual(wta_topk(r, 2, valid)[0].tolist(), [0, 1, 1, 0])

    def test_agrees_with_a_sorting_reference_on_random_tied_counts(self):
        g = torch.Generator().manual_seed(3)
        for k, nk in itertools.product([1, 2, 4, 7], [1, 5, 12]):
            r = torch.randint(0, 4, (2, 6, nk), generator=g).to(torch.float64)
            valid = torch.rand(nk, generator=g) > 0.3
            out = wta_topk(r, k, valid)
            for t in range(2):
                for q in range(6):
                    self.assertEqual(out[t, q].tolist(), reference_wta(r[t, q].tolist(), k, valid.tolist()),
                                     f"k={k} nk={nk} row={r[t, q].tolist()}")


if __name__ == "__main__":
    unittest.main()
