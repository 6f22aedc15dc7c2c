"""One progress bar over the MGT of a run."""

from __future__ import annotations

import sys

from tqdm import tqdm


class ProgressBar:
    """One progress bar (tqdm: a terminal line, a notebook widget, or plain lines into a log) over the MGT of
    every part of a run; ``part(offset)`` is the ``progress`` callback of a part that starts at that offset."""

    def __init__(self, total_mgt, desc="diffwear"):

        self.bar = tqdm(
            total=total_mgt,
            unit="MGT",
            desc=desc,
            file=sys.stderr,
            dynamic_ncols=True,
            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:g} MGT [{elapsed}<{remaining}]",
        )

    def part(self, offset=0.0):
        def update(step, mgt, total, elapsed_s):
            self.bar.update(offset + mgt - self.bar.n)

        return update

    def __call__(self, step, mgt, total, elapsed_s):
        self.part()(step, mgt, total, elapsed_s)

    def close(self):
        self.bar.close()
