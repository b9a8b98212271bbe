"""What every column of the metrics tables means, with its unit, in words.

The one place the report (and anyone else) reads a metric's definition from; the
formulas are :mod:`gtctlc.analysis.metrics`' and :mod:`gtctlc.analysis.health`'s, and a test
checks that every metric key and every health flag has its line here.
"""

from __future__ import annotations

__all__ = ["FLAG_DEFINITIONS", "METRIC_DEFINITIONS"]

#: Per metric key: (short name, definition). e = q_d − q, y₀ = q(0), y_f the settled value
#: (mean of q over the last 5 % of the samples), r = q_d(T), τ the applied torque.
METRIC_DEFINITIONS = {
    "overshoot_pct": ("overshoot",
                      "peak past the settled value y_f in the step's direction, over the "
                      "step y_f − y₀ (as MATLAB's stepinfo: a steady offset is not "
                      "overshoot)"),
    "overshoot_vs_reference_pct": ("overshoot vs r",
                                   "peak past the final reference r over r − y₀ (an offset "
                                   "beyond r counts)"),
    "rise_time_s": ("rise", "from 10 % to 90 % of y_f − y₀ (first crossings, interpolated); "
                            "— if it never reaches 90 %"),
    "settling_time_s": ("settling",
                        "the first time after which |q − y_f| stays within 2 % of |y_f − y₀|; "
                        "— if it is outside the band at the end"),
    "steady_state_error_rad": ("e_ss", "mean of e = q_d − q over the last 5 % of the samples"),
    "rms_error_rad": ("RMS", "root mean square of e over the run"),
    "iae": ("IAE", "∫|e| dt over the run"),
    "itae": ("ITAE", "∫ t·|e| dt over the run"),
    "ise": ("ISE", "∫ e² dt over the run"),
    "max_abs_error_rad": ("max |e|", "the largest |e| over the run"),
    "peak_torque_nm": ("peak τ", "max |τ| of the applied (saturated) torque"),
    "effort": ("effort", "∫ τ² dt over the run"),
    "chattering": ("chattering",
                   "RMS of the control-step torque increment Δτ_k = τ_{k+1} − τ_k after the "
                   "transient (from the settling time on, else the second half): ≈ 0 for a "
                   "smooth torque, about the switching amplitude for a switching one"),
    "torque_tv_per_s": ("torque TV", "total variation Σ|Δτ_k| per second, same window"),
    "saturation_pct": ("saturation", "share of samples where |τ_cmd| exceeded the effort "
                                     "limit"),
    "velocity_limit_pct": ("over v_max", "share of samples with |q̇| over the URDF velocity "
                                         "limit (— where the URDF gives none)"),
    "transient_torque_tv_per_s": ("transient TV", "Σ|Δτ_k| per second over the transient "
                                                 "(before the settling time, else the first "
                                                 "half)"),
    "transient_torque_d2_rms": ("transient Δ²τ",
                                "RMS of the second difference Δ²τ_k = τ_{k+2} − 2τ_{k+1} + τ_k "
                                "over the transient: ≈ 0 for a smooth torque however fast, 4A "
                                "for a torque switching between ±A at the sampling rate"),
    "torque_d2_rms": ("Δ²τ", "RMS of Δ²τ_k after the transient (the chattering window)"),
    "dist_rms_rad": ("dist RMS", "disturbance runs: RMS of q − q⁰, q⁰ the same controller's "
                                 "undisturbed run on the same plant and horizon (its step "
                                 "run): the disturbance's effect"),
    "dist_peak_rad": ("dist peak", "disturbance runs: max |q − q⁰|"),
    "post_transient_rms_rad": ("RMS after settling",
                               "RMS of e after the undisturbed run's settling time (else "
                               "over the second half): step and disturbance runs"),
    "delta_overshoot_pct": ("Δ overshoot", "model-error runs: overshoot minus the nominal "
                                           "run's [points]"),
    "delta_steady_state_error_rad": ("Δ e_ss", "model-error runs: e_ss minus the nominal "
                                               "run's"),
    "delta_rms_error_rad": ("Δ RMS", "model-error runs: RMS error minus the nominal run's"),
}
#: Per health flag: what it means (thresholds: the config's [health] table).
FLAG_DEFINITIONS = {
    "saturated": "|τ_cmd| over the effort limit on more than saturated_pct of some 2 s "
                 "window",
    "chattering": "large torque-increment reversals (not the disturbance's steps) on more "
                  "than chattering_share of the post-transient samples",
    "unsettled": "an undisturbed step that does not settle, settles only in the last 5 %, "
                 "or still drifts there",
    "over_velocity": "|q̇| far over the URDF velocity limit (peak or share of a window)",
    "overshoot": "an undisturbed step on the nominal arm overshooting its design value by "
                 "more than overshoot_share of it (at least overshoot_min_pct; "
                 "overshoot_default_pct for a law with no design value)",
    "offset": "on the nominal arm, |e_ss| beyond the larger of the predicted static offset "
              "and the rules' target (offset_share of the step) by offset_margin_pct of "
              "the step, once the undisturbed step is at rest",
    "softened": "the automatic gains' fast mode was softened (R9) at a cost to their design "
                "(offsets past the target, a lower λ, or less damping): warnings.txt says "
                "where and how much",
}

