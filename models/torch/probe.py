"""Named intermediate values of a forward pass: record them, or replace them (teacher forcing)."""


class Probe:
    """`tap(name, value)` returns feeds[name] if fed (cast to value's dtype), else value, and
    records what it returns when recording. `fed(name)` lets a caller skip work whose result
    will be replaced anyway."""

    def __init__(self, feeds=None, record=False):
        self.feeds = dict(feeds or {})
        self.record = record
        self.values = {}
        self.used_feeds = set()

    def fed(self, name):
        return name in self.feeds

    def tap(self, name, value):
        if name in self.feeds:
            fed = self.feeds[name]
            if tuple(fed.shape) != tuple(value.shape):
                raise ValueError(
                    f"feed '{name}' has shape {tuple(fed.shape)}, the model computes "
                    f"{tuple(value.shape)} there; give a tensor of that shape")
            value = fed.to(dtype=value.dtype, device=value.device)
            self.used_feeds.add(name)
        if self.record:
            self.values[name] = value.detach()
        return value

    def tap_fed(self, name, like_shape, dtype, compute):
        """Like tap, but `compute()` runs only when `name` is not fed."""
        if name in self.feeds:
            fed = self.feeds[name]
            if tuple(fed.shape) != tuple(like_shape):
                raise ValueError(
                    f"feed '{name}' has shape {tuple(fed.shape)}, the model computes "
                    f"{tuple(like_shape)} there; give a tensor of that shape")
            self.used_feeds.add(name)
            value = fed.to(dtype=dtype)
        else:
            value = compute()
        if self.record:
            self.values[name] = value.detach()
        return value

    def check_all_feeds_used(self):
        unused = sorted(set(self.feeds) - self.used_feeds)
        if unused:
            raise ValueError(
                f"feeds {unused} name no intermediate of this model; the names are those "
                f"returned with return_intermediates=True")


NULL_PROBE = Probe()
