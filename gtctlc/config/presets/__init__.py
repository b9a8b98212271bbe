"""The realism presets shipped with gtctlc, one TOML file each (package data).

``puma-1khz.toml`` (the PUMA 560's digital loop: 1 kHz, motor encoders, a sample of
computation delay, its friction) and ``cobot-500hz.toml`` (a collaborative arm's: 2 ms,
joint encoders, two samples of latency, a 1 ms torque loop). A config names one in
``[realism] preset`` (or ``realism = "NAME"``); :mod:`gtctlc.config.realism` reads them.
"""
