"""Automatic gains for any arm: ``gains = "auto"``, from the arm's own inertia, gravity,
effort limits, step and sampling rate.

Every gain a config does not give is derived by these rules (per joint j; M = M(home)
with armature, g_max = max(|g(home)|, |g(goal)|), τ_max the effort limit, F τ_fuzzy with
its plateau F_SAT (75.56 N·m for Table 1); the constants are :class:`GainRules`, a
config's ``[auto_gains]`` table):

R1  bandwidth: ω = min(ω_τ, ω_s), ω_τ = √((0.8·τ_max − g_max)/(M_jj·|step|)) (CTC's peak
    demand within 80 % of the limit), ω_s = 0.01/control_dt (:mod:`.bandwidth`);
R2  coupled check: Σ_k |M_jk|·K_p,k·|step_k| + g_max ≤ τ_max, else that joint's K_p is
    lowered to fit;
R3  CTC: K_p = ω², K_v = 2ζω, ζ = 0.657655 (the paper's 6.44 % overshoot);
R4  SMC: λ = ω, φ = λ·|step|, K = λ·φ·M_jj;
R5  FSMC/GTFSMC: λ = ω, os = 0.8·τ_max/(F_SAT + 50 N·m), K = 50·os;
R6  CTLC/GTCTLC: K_p, K_v as CTC, os = (0.95·τ_max − L₀)/F_SAT, L₀ = M̂_jj·K_p·|step|;
R7  input_scale: the largest scale ≤ the cap whose static offset under gravity
    (τ_law(e) = g(q_d − e), all joints at once) is within 2 % of the step; the offset is
    predicted and stated (:mod:`.offsets`, :mod:`.scales`);
R8  caps: FSMC min(λ·|step|, the scale at which its velocity gain is 4·λ·M_jj);
    CTLC L₀;
R9  fast mode: k·control_dt·(M⁻¹)_jj ≤ 0.5 and control_dt·λ_max(M⁻¹K) ≤ 0.5 at home and
    goal, k the law's velocity gain near the surface; else the law is softened (k lowered,
    the scale raised) and a :class:`~gtctlc.errors.GainSofteningWarning` says where, what
    it costs (the new predicted offset; for FSMC/GTFSMC the damping), and the control_dt
    that would need no softening (:mod:`.fast_mode`); softening keeps R8: FSMC/GTFSMC's λ
    is lowered to k/(4·M_jj) where the softened k falls below 4·λ·M_jj (a config's own λ
    is kept, and the warning gives the ζ < 1 it leaves);
R10 GT*: alpha_input_scale = |S₀(0)| (GTFSMC λ·|step|, GTCTLC L₀).

Explicit numbers in a config win, gain by gain, and the rules read them (a given λ sets
the input scale rule). :mod:`.design` says what a controller's gains were designed to give
(overshoot, static offset, softening): run health's yardstick.
:func:`~gtctlc.gains.auto.auto_gains` applies the rules to a config; ``gtctlc config
show`` prints every derived number with its rule line.
"""

from gtctlc.config.gain_rules import GainRules

__all__ = ["GainRules"]
