"""gtctlc's benchmarks: ratios measured side by side in one run (``make bench``)."""


def verdict(ratio: float, target: float) -> str:
    """``ok`` when a ratio is at most its target, else by how much it missed."""
    return "ok" if ratio <= target else f"MISSED by {ratio / target:.2f}×"


def paper_config(quick: bool = False):
    """The shipped paper config (its runs 2 s long when ``quick``), read without warnings."""
    import warnings

    from gtctlc import load_config

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cfg = load_config("paper")
    return cfg.with_duration(2.0) if quick else cfg
