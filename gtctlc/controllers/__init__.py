"""The six controllers, one module per family, behind one abstract Controller.

====== =================================================== =================
name   torque law                                          uses the model
====== =================================================== =================
CTC    M(q)(q̈_d + K_v ė + K_p e) + N(q, q̇)                 M and N, exact
SMC    M(q)(q̈_d + λė) + N(q, q̇) + K·sat(S/φ), S = ė + λe   M and N, exact
FSMC   τ_fuzzy(S) + K·sat(S/φ)                             none
CTLC   τ_fuzzy(L) + L, L = M̂(q̈_d + K_v ė + K_p e)          none (constant M̂)
GTFSMC FSMC law on S = ė + αλe, α = A(S₀)                  none
GTCTLC CTLC law with αK_p, αK_v, α = A(S₀)                 none (constant M̂)
====== =================================================== =================

The families, their gains and roles are listed once, in
:mod:`~gtctlc.controllers.registry`. Names are imported lazily (CTC and SMC need
Pinocchio), so that the registry can be read without it.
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
