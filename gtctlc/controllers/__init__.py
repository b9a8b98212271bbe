"""The controller families, one module per family, behind one abstract Controller.

====== ============================================================= =================
name   torque law                                                    uses the model
====== ============================================================= =================
CTC    M(q)(q̈_d + K_v ė + K_p e) + N(q, q̇)                           M and N, exact
SMC    M(q)(q̈_d + λė) + N(q, q̇) + K·sat(S/φ), S = ė + λe             M and N, exact
FSMC   τ_fuzzy(S) + K·sat(S/φ)                                       none
CTLC   τ_fuzzy(L) + L, L = M̂(q̈_d + K_v ė + K_p e)                    none (constant M̂)
GTFSMC FSMC law on S = ė + αλe, α = A(S₀)                            none
GTCTLC CTLC law with αK_p, αK_v, α = A(S₀), S₀ = L                   none (constant M̂)
ISMC   M(q)(q̈_d + 2λė + λ²e) + N + K·sat(S/φ), S = ė + 2λe + λ²z     M and N
STSMC  M(q)(q̈_d + λė + u) + N, u = k₁|S|^½ sgn S + w, ẇ = k₂ sgn S   M and N
ASMC   M(q)(q̈_d + λė) + N + K̂·sat(S/φ), K̂ adapted in [K_min, K_max]  M and N
PBC    M q̈_r + C(q, q̇)q̇_r + g + K_D s (Slotine–Li)                   M, C, g
APBC   Y(q, q̇, q̇_r, q̈_r)θ̂ + K_D s, θ̂̇ = ΓYᵀs                          the regressor Y
====== ============================================================= =================

FSMC, CTLC, GTFSMC and GTCTLC take an optional integral term ``ki`` (off by default:
the paper's laws). The families, their gains (keys, units, defaults), automatic gain
rules and roles are listed once, in :mod:`~gtctlc.controllers.registry`; a user's class
is read from its own declarations (:mod:`~gtctlc.controllers.user`). Names are imported
lazily (the model-based laws need Pinocchio), so that the registry can be read without
it.
"""

from gtctlc._lazy import lazy_exports
from gtctlc.controllers.registry import FAMILIES

_WHERE = {
    "Controller": "gtctlc.controllers.base",
    "gain_vector": "gtctlc.controllers.base",
    **{f.type: f.module for f in FAMILIES},
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
