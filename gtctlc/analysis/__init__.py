"""Analysis: what finished runs mean, as pure functions of traces, configs and data.

Metrics, step information, run health, the twin pairs, seed statistics, the comparison
with the paper and its evidence, and the predictions its whys cite (static offsets, the
loop at rest, the decoupled step, the noise response). Nothing here simulates or writes
files.
"""
