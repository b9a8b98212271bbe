"""gtctlc's benchmarks: ratios measured side by side in one run (``make bench``)."""


def verdict(ratio: float, target: float) -> str:
    """``ok`` when a ratio is at most its target, else by how much it missed."""
    return "ok" if ratio <= target else f"MISSED by {ratio / target:.2f}×"
