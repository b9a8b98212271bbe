"""Tests of gtctlc.fuzzy: the vectorised exact Mamdani layer against independent references.

References, all written here and independent of gtctlc.fuzzy's internals:

* ``trapezoid_reference``: plain per-element Mamdani (Python loops over rules, memberships
  by ``np.interp``), centroid by a 200 001-point trapezoid rule, with a rigorous a-priori
  bound on its error (``trapezoid_bound``, derived in its docstring).
* ``exact_reference``: per-element, pure Python; the aggregate is linear between the
  points where two of its lines meet, so Simpson's rule on each such interval is exact for
  the area and for the first moment (a quadratic there). Agreement to 1e-9 of the output
  range backs the module's "exact" claim.
* scikit-fuzzy's ControlSystemSimulation, within its discretisation bound.
"""

from __future__ import annotations

import math
import re
import tomllib
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from gtctlc.errors import FuzzyError
from gtctlc.fuzzy import (
    PAPER_INPUT_SETS,
    PAPER_OUTPUT_SETS,
    FuzzyVariable,
    MamdaniSystem,
    TriangularSet,
    default_alpha_supervisor,
    evenly_spaced_sets,
    paper_tau_fuzzy,
)
from gtctlc.fuzzy.centroid import _CHUNK

PROPS = settings(max_examples=150, derandomize=True, deadline=None)
TAU_MAX = 85.0 - 170.0 / 6.0 / 3.0  # [N·m] centroid of the fully fired end shoulder

# --- systems under test, as plain dicts (the TOML layout) --------------------------------


def paper_dict(**changes) -> dict:
    d = paper_tau_fuzzy().to_dict()
    d.update(changes)
    return d


def permuted_dict() -> dict:
    perm = np.random.default_rng(7).permutation(len(PAPER_OUTPUT_SETS))
    return paper_dict(rules={a: PAPER_OUTPUT_SETS[p]
                             for a, p in zip(PAPER_INPUT_SETS, perm, strict=True)})


def many_to_one_dict() -> dict:
    return paper_dict(rules={"NB": "LL", "NM": "LL", "NS": "Z", "Z": "Z", "PS": "Z",
                             "PM": "LR", "PB": "LR"})


def uneven_dict(implication: str = "min") -> dict:
    """Uneven, overlapping sets: up to four rules fire at once (on 0 < x < 0.5)."""
    return {
        "input": {"name": "e", "universe": [-2.0, 3.0], "sets": {
            "A": [-2.0, -2.0, 0.5], "B": [-1.5, -0.5, 1.0], "C": [-1.0, 0.2, 2.0],
            "D": [0.0, 1.1, 3.0], "E": [1.5, 3.0, 3.0]}},
        "output": {"name": "u", "universe": [-4.0, 10.0], "sets": {
            "p": [-4.0, -4.0, -1.0], "q": [-3.0, 0.0, 6.0], "r": [1.0, 2.0, 3.0],
            "s": [0.5, 7.0, 10.0], "t": [8.5, 10.0, 10.0]}},
        "rules": {"A": "s", "B": "p", "C": "t", "D": "r", "E": "q"},
        "implication": implication}


CASES = {
    "paper": paper_dict(),
    "permuted": permuted_dict(),
    "many_to_one": many_to_one_dict(),
    "uneven": uneven_dict(),
    "uneven_product": uneven_dict("product"),
    "paper_product": paper_dict(implication="product"),
    "alpha": default_alpha_supervisor().to_dict(),
}

# --- plain per-element references -------------------------------------------------------


def _tri(v: float, left: float, peak: float, right: float) -> float:
    if v < left or v > right:
        return 0.0
    if v < peak:
        return (v - left) / (peak - left)
    if v > peak:
        return (right - v) / (right - peak)
    return 1.0


def _fired(d: dict, x: float) -> list[tuple[float, list[float]]]:
    """(strength, output set) of every rule that fires at x (saturated), by a plain loop."""
    lo, hi = d["input"]["universe"]
    x = min(max(x, lo), hi)
    fired = []
    for a, c in d["rules"].items():
        w = _tri(x, *d["input"]["sets"][a])
        if w > 0:
            fired.append((w, d["output"]["sets"][c]))
    return fired


def _grid_membership(y: np.ndarray, left: float, peak: float, right: float) -> np.ndarray:
    if left == peak:
        return np.interp(y, [peak, right], [1.0, 0.0], left=0.0)
    if peak == right:
        return np.interp(y, [left, peak], [0.0, 1.0], right=0.0)
    return np.interp(y, [left, peak, right], [0.0, 1.0, 0.0])


N_TRAPEZOID = 200_000


def trapezoid_reference(d: dict, x: float) -> tuple[float, float]:
    """(centroid, rigorous bound on its error) by the trapezoid rule on N + 1 points."""
    lo, hi = d["output"]["universe"]
    y = np.linspace(lo, hi, N_TRAPEZOID + 1)
    mu = np.zeros_like(y)
    fired = _fired(d, x)
    for w, s in fired:  # explicit loop over rules
        t = _grid_membership(y, *s)
        mu = np.maximum(mu, np.minimum(w, t) if d["implication"] == "min" else w * t)
    area = np.trapezoid(mu, y)
    centroid = np.trapezoid(y * mu, y) / area
    return centroid, trapezoid_bound(d, fired, area, centroid, (hi - lo) / N_TRAPEZOID)


def trapezoid_bound(d: dict, fired: list, area: float, centroid: float, h: float) -> float:
    """Bound on the trapezoid centroid's error for a piecewise linear aggregate mu.

    mu is linear between kinks; a kink is where two of its L lines meet (zero, the clip
    levels, the sets' edges), so there are at most L(L-1)/2. The trapezoid rule is exact for
    the area on linear cells; a cell holding a kink of slope jump D <= 2 s (s: steepest
    edge) errs by at most h² D / 8. For the moment, y mu is quadratic on linear cells:
    error (h³/12)|2 mu'| per cell, summing to (h²/6) TV(mu) with TV(mu) <= 2 (#rules);
    kink cells add |y| <= Y times the area error. Centroid c = M / A then errs by at most
    (dM + |c| dA) / (A - dA). The factor 2 on the smooth part is a margin.
    """
    lo, hi = d["output"]["universe"]
    n_rules = len(fired)
    n_lines = 1 + 2 * n_rules + (n_rules if d["implication"] == "min" else 0)
    slopes = [1.0 / (p - q) for _, (l_, p_, r_) in fired
              for p, q in ((p_, l_), (r_, p_)) if p > q]
    d_area = n_lines * (n_lines - 1) / 2 * h**2 * 2 * max(slopes) / 8
    y_max = max(abs(lo), abs(hi))
    d_moment = y_max * d_area + 2 * h**2 / 6 * 2 * n_rules
    return (d_moment + abs(centroid) * d_area) / (area - d_area)


def exact_reference(d: dict, x: float) -> float:
    """Exact centroid, per element in pure Python (Simpson between all line crossings)."""
    lo, hi = d["output"]["universe"]
    imp = d["implication"]
    fired = _fired(d, x)
    flats, sloped = [0.0], []  # sloped line: y -> m * (y - y0)
    for w, (left, peak, right) in fired:
        scale = 1.0 if imp == "min" else w
        if imp == "min":
            flats.append(w)
        if peak > left:
            sloped.append((scale / (peak - left), left))
        if right > peak:
            sloped.append((-scale / (right - peak), right))
    pts = {lo, hi}
    for _, s in fired:
        pts.update(s)
    for i, (m1, y1) in enumerate(sloped):
        pts.update(y1 + c / m1 for c in flats)
        for m2, y2 in sloped[i + 1:]:
            if m1 != m2:
                pts.add((m1 * y1 - m2 * y2) / (m1 - m2))
    pts = sorted(p for p in pts if lo <= p <= hi)

    def mu(v: float) -> float:
        out = 0.0
        for w, s in fired:
            t = _tri(v, *s)
            out = max(out, min(w, t) if imp == "min" else w * t)
        return out

    area = moment = 0.0
    for a, b in zip(pts, pts[1:], strict=False):
        m = 0.5 * (a + b)
        fa, fm, fb = mu(a), mu(m), mu(b)
        area += (b - a) / 6 * (fa + 4 * fm + fb)
        moment += (b - a) / 6 * (a * fa + 4 * m * fm + b * fb)
    return moment / area


def _inputs(d: dict, n: int = 24, seed: int = 3) -> np.ndarray:
    """Seeded random inputs (some outside the universe) plus every input set vertex."""
    lo, hi = d["input"]["universe"]
    rng = np.random.default_rng(seed)
    vertices = [v for s in d["input"]["sets"].values() for v in s]
    return np.concatenate([rng.uniform(lo - 0.1 * (hi - lo), hi + 0.1 * (hi - lo), n),
                           vertices, [0.5 * (lo + hi)]])


# --- agreement with the references ------------------------------------------------------


@pytest.mark.parametrize("case", sorted(CASES))
def test_matches_trapezoid_reference_within_its_bound(case: str) -> None:
    d = CASES[case]
    system = MamdaniSystem.from_dict(d)
    x = _inputs(d)
    got = system(x)
    bounds = []
    for xi, yi in zip(x, got, strict=True):
        ref, bound = trapezoid_reference(d, float(xi))
        assert abs(yi - ref) <= bound, (case, xi, yi, ref, bound)
        bounds.append(bound)
    # the bound is meaningful: below 1e-7 of the output range on these systems
    lo, hi = d["output"]["universe"]
    assert max(bounds) < 1e-7 * (hi - lo)


@pytest.mark.parametrize("case", sorted(CASES))
def test_matches_exact_reference_to_1e_9_of_range(case: str) -> None:
    d = CASES[case]
    x = _inputs(d, n=200, seed=11)
    got = MamdaniSystem.from_dict(d)(x)
    ref = np.array([exact_reference(d, float(xi)) for xi in x])
    lo, hi = d["output"]["universe"]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * (hi - lo))


def test_large_batches_agree_with_small_ones() -> None:
    """The cell look-up (large batches) and bisection (small batches) give equal results."""
    system = paper_tau_fuzzy()
    x = np.random.default_rng(5).uniform(-1.3, 1.3, 5000)
    small = np.concatenate([system(chunk) for chunk in np.array_split(x, 20)])  # 250 each
    np.testing.assert_allclose(system(x), small, rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def skfuzzy_paper():
    """scikit-fuzzy's version of Table 1, on an output universe of step h [N·m]."""
    skfuzzy = pytest.importorskip("skfuzzy")
    from skfuzzy import control

    def build(h: float):
        s = control.Antecedent(np.linspace(-1.0, 1.0, 601), "S")
        tau = control.Consequent(np.linspace(-85.0, 85.0, round(170 / h) + 1), "tau",
                                 defuzzify_method="centroid")
        for var, names in ((s, PAPER_INPUT_SETS), (tau, PAPER_OUTPUT_SETS)):
            pk = np.linspace(var.universe[0], var.universe[-1], 7)
            for i, name in enumerate(names):
                var[name] = skfuzzy.trimf(var.universe, [pk[max(i - 1, 0)], pk[i],
                                                         pk[min(i + 1, 6)]])
        rules = [control.Rule(s[a], tau[c])
                 for a, c in zip(PAPER_INPUT_SETS, PAPER_OUTPUT_SETS, strict=True)]
        return control.ControlSystemSimulation(control.ControlSystem(rules))

    return build


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # inside scikit-fuzzy 0.5
def test_agrees_with_scikit_fuzzy_within_its_discretisation_error(skfuzzy_paper) -> None:
    """scikit-fuzzy integrates the grid interpolant exactly (it adds the clip points).

    Its aggregate differs from the true one only in cells holding a set vertex (<= 3 per
    firing set, |error| <= h s_max / 2 there, s_max = 6/170 per N·m) or a crossing of two
    sets (<= 2 per pair, area error <= h² (2 s_max) / 8). With K = 2 sets firing:
    dA <= 3.5 h² s_max, and the centroid errs by at most (85 + |c|) dA / (A - dA).
    The error must also fall like h² (ratio ~100 per decade of h): its limit is ours.
    """
    system = paper_tau_fuzzy()
    s_values = np.linspace(-1.0, 1.0, 21) + 0.013  # off the grid's special points
    s_values[-1] = 1.0
    ours = system(s_values)
    area = np.array([trapezoid_area(x) for x in s_values])
    worst = {}
    for h in (1.0, 0.1):
        sim = skfuzzy_paper(h)
        theirs = []
        for x in s_values:
            sim.input["S"] = x
            sim.compute()
            theirs.append(sim.output["tau"])
        d_area = 3.5 * h**2 * 6.0 / 170.0
        bound = (85.0 + np.abs(ours)) * d_area / (area - d_area)
        err = np.abs(np.array(theirs) - ours)
        assert np.all(err <= bound), (h, err.max(), bound.min())
        worst[h] = err.max()
    assert worst[1.0] / worst[0.1] > 30.0, worst


def trapezoid_area(x: float) -> float:
    d = CASES["paper"]
    y = np.linspace(-85.0, 85.0, 20_001)
    mu = np.zeros_like(y)
    for w, s in _fired(d, x):
        mu = np.maximum(mu, np.minimum(w, _grid_membership(y, *s)))
    return float(np.trapezoid(mu, y))


# --- closed forms -----------------------------------------------------------------------


def test_closed_forms_of_the_paper_system() -> None:
    tau = paper_tau_fuzzy()
    a = 170.0 / 6.0  # [N·m] output set spacing
    cases = {
        -1.0: -TAU_MAX, 1.0: TAU_MAX,  # a lone fully fired half triangle: centroid at 1/3
        0.0: 0.0,
        1.0 / 3.0: a, -2.0 / 3.0: -2.0 * a,  # a single full triangle fires (PS, NM)
        1.0 / 6.0: a / 2.0,  # Z and PS at 0.5: the union is a trapezoid symmetric about a/2
    }
    x = np.array(list(cases))
    np.testing.assert_allclose(tau(x), list(cases.values()), rtol=0, atol=1e-12 * 170)
    assert abs(TAU_MAX - 75.5555555555) < 1e-9
    assert tau.max_active_rules == 2


def test_closed_forms_of_the_alpha_supervisor() -> None:
    alpha = default_alpha_supervisor()
    x = np.array([0.0, 1.0 / 3.0, -2.0 / 3.0, 1.0, -1.0, 4.0])
    want = [(0.85 + 1.0 + 1.0) / 3, 0.75, (0.2 + 0.5 + 0.75) / 3, 0.3, 0.3, 0.3]
    np.testing.assert_allclose(alpha(x), want, rtol=0, atol=1e-12)


def test_nan_in_nan_out_and_infinities_saturate() -> None:
    for system in (paper_tau_fuzzy(), MamdaniSystem.from_dict(paper_dict(implication="product"))):
        for n in (4, 2000):  # small and large batch paths
            x = np.zeros(n)
            x[:4] = [np.nan, np.inf, -np.inf, 0.5]
            y = system(x)
            assert np.isnan(y[0]) and np.isfinite(y[1:]).all()
            np.testing.assert_allclose(y[1:3], [TAU_MAX, -TAU_MAX], rtol=0, atol=1e-11)


# --- hypothesis properties --------------------------------------------------------------

TAU = paper_tau_fuzzy()
ALPHA = default_alpha_supervisor()
S = st.floats(-3.0, 3.0, allow_nan=False)
S_ARRAY = hnp.arrays(np.float64, st.integers(1, 50), elements=S)


@PROPS
@given(S_ARRAY)
def test_tau_is_odd(x: np.ndarray) -> None:
    np.testing.assert_allclose(TAU(-x), -TAU(x), rtol=0, atol=1e-11)


@PROPS
@given(S, S)
def test_tau_is_monotone(a: float, b: float) -> None:
    lo, hi = sorted((a, b))
    y_lo, y_hi = TAU(np.array([lo, hi]))
    assert y_lo <= y_hi + 1e-11


@PROPS
@given(S_ARRAY)
def test_tau_is_bounded(x: np.ndarray) -> None:
    y = TAU(x)
    assert np.all(np.abs(y) <= TAU_MAX + 1e-11)
    assert np.all(np.abs(y) <= 85.0)


@PROPS
@given(st.floats(1.0, 1e300), st.sampled_from([-1.0, 1.0]))
def test_tau_is_constant_outside_the_universe(m: float, sign: float) -> None:
    assert TAU(sign * m) == TAU(sign)


@PROPS
@given(S_ARRAY)
def test_alpha_in_unit_interval_and_symmetric(x: np.ndarray) -> None:
    a = ALPHA(x)
    assert np.all((a > 0.0) & (a <= 1.0))
    assert np.all((a >= 0.3 - 1e-12) & (a <= 0.95 + 1e-12))
    np.testing.assert_allclose(ALPHA(-x), a, rtol=0, atol=1e-12)


@PROPS
@given(S, S)
def test_alpha_falls_with_distance_from_the_surface(a: float, b: float) -> None:
    near, far = sorted((abs(a), abs(b)))
    y_near, y_far = ALPHA(np.array([near, far]))
    assert y_far <= y_near + 1e-12


@PROPS
@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=0, max_dims=4, min_side=0,
                                               max_side=12), elements=S))
def test_shape_in_shape_out(x: np.ndarray) -> None:
    for system in (TAU, ALPHA):
        y = system(x)
        assert isinstance(y, np.ndarray) and y.shape == x.shape and y.dtype == np.float64
        np.testing.assert_array_equal(y.reshape(-1), system(x.reshape(-1)))


def test_scalars_lists_and_integers_are_accepted() -> None:
    assert TAU(0.25).shape == () and TAU([]).shape == (0,)
    np.testing.assert_allclose(TAU([[-1, 0, 1]]), [[-TAU_MAX, 0.0, TAU_MAX]], atol=1e-11)


# --- data in / out ----------------------------------------------------------------------


def test_dict_round_trip_through_toml() -> None:
    tomli_w = pytest.importorskip("tomli_w")
    x = np.linspace(-1.2, 1.2, 97)
    for case in ("paper", "uneven_product", "alpha"):
        system = MamdaniSystem.from_dict(CASES[case])
        back = MamdaniSystem.from_dict(tomllib.loads(tomli_w.dumps(system.to_dict())))
        assert back.to_dict() == system.to_dict()
        np.testing.assert_array_equal(back(x), system(x))


def test_evenly_spaced_layout_equals_explicit_sets() -> None:
    d = paper_dict(input={"name": "S", "universe": [-1, 1],
                          "evenly_spaced": list(PAPER_INPUT_SETS)})
    assert MamdaniSystem.from_dict(d).to_dict() == paper_tau_fuzzy().to_dict()
    sets = evenly_spaced_sets(["a", "b", "c"], (0.0, 4.0))
    assert sets == (TriangularSet("a", 0, 0, 2), TriangularSet("b", 0, 2, 4),
                    TriangularSet("c", 2, 4, 4))


def test_memberships_with_shoulders() -> None:
    var = FuzzyVariable("x", (0.0, 4.0), evenly_spaced_sets(["a", "b", "c"], (0.0, 4.0)))
    mu = var.membership(np.array([0.0, 1.0, 2.0, 4.0]))
    np.testing.assert_allclose(mu, [[1, 0.5, 0, 0], [0, 0.5, 1, 0], [0, 0, 0, 1]])
    assert var["b"].membership(3.0) == 0.5 and var.names == ("a", "b", "c")


# --- bad input --------------------------------------------------------------------------


def _with_input_sets(**sets) -> dict:
    d = paper_dict()
    d["input"] = {"universe": [-1.0, 1.0], "sets": {**d["input"]["sets"], **sets}}
    return d


BAD = {
    "unknown output set in a rule": (paper_dict(rules={**paper_dict()["rules"], "NB": "LLX"}),
                                     "'LLX'.*did you mean 'LL'"),
    "unknown input set in a rule": (paper_dict(rules={**paper_dict()["rules"], "NQ": "LL"}),
                                    "'NQ'"),
    "non-monotone set peaks": (_with_input_sets(NS=[-0.5, 0.5, 0.8]),
                               re.escape("'NS' (peak 0.5) comes before 'Z' (peak 0.0)")),
    "empty universe lo == hi": (paper_dict(output={"universe": [85, 85],
                                                   "evenly_spaced": ["a", "b"]}),
                                re.escape("[85.0, 85.0]")),
    "empty universe lo > hi": (paper_dict(output={"universe": [85, -85],
                                                  "evenly_spaced": ["a", "b"]}),
                               re.escape("[85.0, -85.0]")),
    "set outside its universe": (_with_input_sets(PB=[0.6666666666666666, 1.0, 1.5]),
                                 re.escape("'PB' (0.6666666666666666, 1.0, 1.5)")),
    "vertical edge inside the universe": (_with_input_sets(PS=[0.3, 0.3, 0.6]),
                                          re.escape("'PS' (0.3, 0.3, 0.6)")),
    "unknown system key": (paper_dict(implicaton="min"), "'implicaton'.*'implication'"),
    "unknown variable key": ({**paper_dict(), "input": {"universe": [-1, 1], "sets": {},
                                                        "name": "S", "evenly": []}},
                             "'evenly'"),
    "unknown implication": (paper_dict(implication="prod"), "'prod'.*'product'"),
    "a set without a rule leaves a gap": (
        paper_dict(rules={k: v for k, v in paper_dict()["rules"].items() if k != "NS"}),
        re.escape("= -0.3333333333333333 fires no rule (input sets without a rule: NS)")),
    "the last set without a rule": (
        paper_dict(rules={k: v for k, v in paper_dict()["rules"].items() if k != "PB"}),
        re.escape("= 1.0 fires no rule (input sets without a rule: PB)")),
    "sets with a gap between them": (
        paper_dict(input={"universe": [-1, 1], "sets": {"a": [-1, -1, 0], "b": [0.2, 1, 1]}},
                   rules={"a": "LL", "b": "LR"}),
        re.escape("= 0.0 fires no rule (the sets leave a gap there)")),
    "not a triangle": (_with_input_sets(PS=[0.5, 0.2, 0.6]), re.escape("(0.5, 0.2, 0.6)")),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_raises_fuzzy_error_naming_the_culprit(case: str) -> None:
    d, match = BAD[case]
    with pytest.raises(FuzzyError, match=match):
        MamdaniSystem.from_dict(d)


def test_fuzzy_error_is_a_value_error() -> None:
    with pytest.raises(ValueError):
        FuzzyVariable("S", (1.0, -1.0), evenly_spaced_sets(["a", "b"], (-1.0, 1.0)))
    assert math.isclose(TAU_MAX, 85 - 28.333333333333332 / 3)


@pytest.mark.parametrize("factory", [paper_tau_fuzzy, default_alpha_supervisor])
def test_tiny_batch_path_is_bit_identical_to_the_vectorised_path(factory):
    """Calls on a few runs' joints (≤ 32 elements) run in Python floats; the same numbers
    to the bit as the vectorised paths."""
    system = factory()
    rng = np.random.default_rng(11)
    x = rng.uniform(-1.5, 1.5, (3000, 3))
    x[0, 1] = np.nan
    x[1] = [-1.0, 0.0, 1.0]  # universe edges and the centre
    rows = np.array([system(r) for r in x])  # 3 elements each: the tiny path
    np.testing.assert_array_equal(rows, system(x))  # 9000 elements: the vectorised path
    np.testing.assert_array_equal(rows[:100], system(x[:100]))  # 300: bisection
    assert system(np.float64(0.3)).shape == ()


# --- the aggregate (plots) and the float-list path ---------------------------------------


def aggregate_reference(d: dict, x: float, y: float) -> float:
    """mu(y | x) per element: max over the fired rules of min(w, T(y)) (or w T(y))."""
    out = 0.0
    for w, s in _fired(d, x):  # x saturated there
        t = _tri(y, *s)
        out = max(out, min(w, t) if d["implication"] == "min" else w * t)
    return out


def _aggregate_points(d: dict) -> tuple[np.ndarray, np.ndarray]:
    """Inputs (beyond both edges and infinite included) and outputs (vertices, outside)."""
    lo, hi = d["input"]["universe"]
    x = np.concatenate([_inputs(d, n=6, seed=13), [lo - 0.5, hi + 0.5, -np.inf, np.inf]])
    olo, ohi = d["output"]["universe"]
    vertices = [v for s in d["output"]["sets"].values() for v in s]
    y = np.concatenate([np.linspace(olo - 1.0, ohi + 1.0, 23), vertices])
    return x, y


@pytest.mark.parametrize("case", sorted(CASES))
def test_aggregate_matches_a_per_element_max_min_reference(case: str) -> None:
    d = CASES[case]
    system = MamdaniSystem.from_dict(d)
    x, y = _aggregate_points(d)
    got = system.aggregate(x, y)
    assert got.shape == x.shape + y.shape and got.dtype == np.float64
    ref = np.array([[aggregate_reference(d, float(xi), float(yj)) for yj in y] for xi in x])
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12)


def test_aggregate_shape_is_x_shape_then_y_shape() -> None:
    d = CASES["uneven"]
    system = MamdaniSystem.from_dict(d)
    x, y = _aggregate_points(d)
    x, y = x[:24], y[:30]
    full = np.array([[aggregate_reference(d, float(xi), float(yj)) for yj in y] for xi in x])
    for xs, ys in (((2, 12), (3, 10)), ((24,), (5, 3, 2)), ((4, 3, 2), (30,))):
        got = system.aggregate(x.reshape(xs), y.reshape(ys))
        assert got.shape == xs + ys
        np.testing.assert_allclose(got.reshape(24, 30), full, rtol=0, atol=1e-12)
    # 0-d inputs and outputs, Python scalars and lists
    assert system.aggregate(0.3, 2.5).shape == ()
    assert system.aggregate(x[5], y[7]) == pytest.approx(full[5, 7], abs=1e-12)
    np.testing.assert_allclose(system.aggregate(float(x[5]), y), full[5], rtol=0, atol=1e-12)
    np.testing.assert_allclose(system.aggregate(x.tolist(), float(y[7])), full[:, 7],
                               rtol=0, atol=1e-12)


def test_aggregate_converts_its_arguments_like_a_call() -> None:
    """Inputs are converted to float64 as in a call: integers, and numbers as text."""
    tau = paper_tau_fuzzy()
    x, y = np.array([-3, -1, 0, 1, 2]), np.array([-85, -30, 0, 20, 85])
    want = np.array([[aggregate_reference(CASES["paper"], float(a), float(b)) for b in y]
                     for a in x])
    np.testing.assert_allclose(tau.aggregate(x, y), want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tau.aggregate(x.astype(str), y.astype(str)), want,
                               rtol=0, atol=1e-12)
    np.testing.assert_array_equal(tau(x.astype(str)), tau(x))


@pytest.mark.parametrize("case", ["paper", "alpha", "uneven_product"])
def test_evaluate_floats_is_a_call_on_python_floats(case: str) -> None:
    d = CASES[case]
    system = MamdaniSystem.from_dict(d)
    x = _inputs(d, n=10, seed=17)
    got = system.evaluate_floats(x.tolist())
    assert isinstance(got, list) and all(isinstance(v, float) for v in got)
    ref = [exact_reference(d, float(xi)) for xi in x]
    lo, hi = d["output"]["universe"]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9 * (hi - lo))
    assert system.evaluate_floats([]) == []


# --- tables: default names, messages naming the place -------------------------------------


def _nameless(d: dict) -> dict:
    return {k: v for k, v in d.items() if k != "name"}


def test_from_dict_defaults_names_and_implication() -> None:
    d = paper_dict()
    del d["implication"]
    d["input"], d["output"] = _nameless(d["input"]), _nameless(d["output"])
    system = MamdaniSystem.from_dict(d)
    assert (system.input.name, system.output.name) == ("input", "output")
    assert system.implication == "min"
    np.testing.assert_array_equal(system(np.linspace(-1.2, 1.2, 41)),
                                  paper_tau_fuzzy()(np.linspace(-1.2, 1.2, 41)))
    var = FuzzyVariable.from_dict({"universe": [0, 4], "evenly_spaced": ["a", "b", "c"]})
    assert var.name == "x"
    assert FuzzyVariable.from_dict({"universe": [0, 4], "evenly_spaced": ["a", "b"]},
                                   "speed").name == "speed"
    assert FuzzyVariable.from_dict({"name": "v", "universe": [0, 4],
                                    "evenly_spaced": ["a", "b"]}, "speed").name == "v"


def _input(**d) -> dict:
    """The paper system with its input variable's table replaced by ``d``."""
    return paper_dict(input=d)


_SETS = {"a": [-1.0, -1.0, 1.0], "b": [-1.0, 1.0, 1.0]}
BAD_TABLES = {
    "a system that is not a table": ([1, 2], "fuzzy system: expected a table, got [1, 2]"),
    "a variable that is not a table": (paper_dict(output=("a", "b")),
                                       "variable 'output': expected a table, got ('a', 'b')"),
    "an unknown system key": (paper_dict(implicaton="min"),
                              "fuzzy system: unknown key 'implicaton'"),
    "an unknown input key": (_input(universe=[-1, 1], sets=_SETS, evenly=[]),
                             "variable 'input': unknown key 'evenly'"),
    "an unknown output key": (paper_dict(output={"universe": [-1, 1], "sets": _SETS,
                                                 "set": []}),
                              "variable 'output': unknown key 'set'"),
    "a missing rule table": ({k: v for k, v in paper_dict().items() if k != "rules"},
                             "fuzzy system: missing key(s) ['rules']; "
                             "got ['implication', 'input', 'output']"),
    "a missing universe": (_input(name="S", sets=_SETS),
                           "variable 'S': expected 'universe' and exactly one of 'sets', "
                           "'evenly_spaced'; got keys ['name', 'sets']"),
    "both sets and evenly spaced": (_input(universe=[-1, 1], sets=_SETS,
                                           evenly_spaced=["a", "b"]),
                                    "variable 'input': expected 'universe' and exactly one"),
    "a universe of one number": (_input(name="S", universe=[-1], sets=_SETS),
                                 "variable 'S': universe [-1] must be two numbers [lo, hi]"),
    "sets as a list": (_input(universe=[-1, 1], sets=[[-1, -1, 1]]),
                       "variable 'input': 'sets' must map names to [left, peak, right], "
                       "got [[-1, -1, 1]]"),
    "a set given as a number": (_input(universe=[-1, 1], sets={**_SETS, "a": 5}),
                                "variable 'input': set 'a' = 5; expected [left, peak, right]"),
    "a set given as text": (_input(universe=[-1, 1], sets={**_SETS, "a": "123"}),
                            "variable 'input': set 'a' = '123'; expected [left, peak, right]"),
    "a set of two numbers": (_input(universe=[-1, 1], sets={**_SETS, "a": [-1, 1]}),
                             "variable 'input': set 'a' = [-1, 1]; expected [left, peak, "
                             "right]"),
}


@pytest.mark.parametrize("case", list(BAD_TABLES))
def test_bad_tables_raise_fuzzy_error_naming_the_place(case: str) -> None:
    d, message = BAD_TABLES[case]
    with pytest.raises(FuzzyError, match=re.escape(message)):
        MamdaniSystem.from_dict(d)


def test_a_variable_iterates_over_its_sets_and_memberships_are_float64() -> None:
    var = FuzzyVariable("x", (0.0, 4.0), evenly_spaced_sets(["a", "b", "c"], (0.0, 4.0)))
    assert list(var) == list(var.sets) and [s.name for s in var] == ["a", "b", "c"]
    assert len(var) == 3
    # float32 data is evaluated in float64: the same numbers as its float64 values
    y = np.random.default_rng(2).uniform(-0.5, 4.5, 64).astype(np.float32)
    for s in var:
        ref = [_tri(float(v), s.left, s.peak, s.right) for v in y]
        got = s.membership(y)
        assert got.dtype == np.float64
        np.testing.assert_allclose(got, ref, rtol=1e-15, atol=1e-15)
        # numbers as text are converted as by a call
        text = y.astype(np.float64).astype(str)
        np.testing.assert_array_equal(s.membership(text), s.membership(y))


def test_the_tables_are_the_documented_data() -> None:
    """Names, sets and rules of Table 1 and of the supervisor, as their docstrings give."""
    tau, alpha = paper_tau_fuzzy(), default_alpha_supervisor()
    pk = np.linspace(-1.0, 1.0, 7)
    assert tau.to_dict()["input"] == {
        "name": "S", "universe": [-1.0, 1.0],
        "sets": {n: pytest.approx([pk[max(i - 1, 0)], pk[i], pk[min(i + 1, 6)]], abs=1e-15)
                 for i, n in enumerate(PAPER_INPUT_SETS)}}
    assert (tau.output.name, tau.output.universe, tau.output.names) == (
        "tau", (-85.0, 85.0), PAPER_OUTPUT_SETS)
    assert tau.rules == dict(zip(PAPER_INPUT_SETS, PAPER_OUTPUT_SETS, strict=True))
    assert tau.implication == "min"
    assert alpha.to_dict() == {
        "input": {**tau.to_dict()["input"], "name": "S0"},
        "output": {"name": "alpha", "universe": [0.2, 1.0], "sets": {
            "VS": [0.2, 0.2, 0.5], "S": [0.2, 0.5, 0.75], "M": [0.5, 0.75, 1.0],
            "L": [0.85, 1.0, 1.0]}},
        "rules": {"NB": "VS", "NM": "S", "NS": "M", "Z": "L", "PS": "M", "PM": "S",
                  "PB": "VS"},
        "implication": "min"}


# --- the look-up paths: bisection, uniform cells, blocks, Python floats ---------------------


def _near(values, ulps: int = 6) -> np.ndarray:
    """Every value and its ``ulps`` float neighbours on each side."""
    out = []
    for v in values:
        lo = hi = float(v)
        out.append(lo)
        for _ in range(ulps):
            lo, hi = np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)
            out += [lo, hi]
    return np.array(out)


@pytest.mark.parametrize("case", ["paper", "permuted", "uneven", "alpha"])
def test_every_path_gives_the_same_bits_at_and_next_to_breakpoints(case: str) -> None:
    """The input set vertices are breakpoints of the table; next to them a rounding of the
    cell position must not pick the neighbouring piece: every batch size, the same bits."""
    d = CASES[case]
    system = MamdaniSystem.from_dict(d)
    lo, hi = d["input"]["universe"]
    vertices = {v for s in d["input"]["sets"].values() for v in s} | {0.5 * (lo + hi)}
    x = _near(sorted(vertices))
    want = system.evaluate_floats(x.tolist())  # Python floats, bisection
    ref = np.array([exact_reference(d, float(v)) for v in x])
    np.testing.assert_allclose(want, ref, rtol=0, atol=1e-9 * np.ptp(d["output"]["universe"]))
    rng = np.random.default_rng(23)
    for n in (1024, 1025, 5000):  # bisection up to 1024 elements, the cells above
        batch = rng.uniform(lo, hi, n)
        batch[:x.size] = x
        np.testing.assert_array_equal(system(batch)[:x.size], want)


def test_a_breakpoint_in_the_first_cell_of_the_look_up() -> None:
    """Sets much narrower than the universe at its lower edge: a breakpoint at 0.01 of the
    range, inside the first cell (1/64 of it) of the uniform look-up."""
    d = {"input": {"universe": [0.0, 1.0], "sets": {"A": [0.0, 0.0, 0.01],
                                                     "B": [0.0, 0.01, 1.0],
                                                     "C": [0.01, 1.0, 1.0]}},
         "output": {"universe": [-1.0, 1.0], "evenly_spaced": ["n", "z", "p"]},
         "rules": {"A": "n", "B": "z", "C": "p"}, "implication": "min"}
    system = MamdaniSystem.from_dict(d)
    x = np.linspace(-0.01, 0.03, 2001)  # > 1024: the cell look-up
    dd = {**d, "input": system.input.to_dict(), "output": system.output.to_dict()}
    ref = np.array([exact_reference(dd, float(v)) for v in x])
    np.testing.assert_allclose(system(x), ref, rtol=0, atol=1e-11)
    np.testing.assert_array_equal(system(x), system.evaluate_floats(x.tolist()))


def test_large_batches_are_evaluated_in_blocks(monkeypatch) -> None:
    """Above 2**15 elements the look-up runs on consecutive blocks of 2**15 (its temporaries
    stay in cache): three blocks for 2 * 2**15 + 5 elements, the same numbers."""
    system = paper_tau_fuzzy()
    x = np.random.default_rng(29).uniform(-1.2, 1.2, 2 * _CHUNK + 5)
    centroid = system._centroid
    blocks = []
    cells = centroid._cells

    def spy(block):
        start = len(blocks) * _CHUNK
        blocks.append(block.size)
        assert len(blocks) <= 3 and np.array_equal(block, x[start:start + _CHUNK])
        return cells(block)

    monkeypatch.setattr(centroid, "_cells", spy)
    y = system(x)
    assert blocks == [_CHUNK, _CHUNK, 5]
    monkeypatch.undo()
    np.testing.assert_array_equal(y, system.evaluate_floats(x.tolist()))


def test_evaluate_floats_saturates_python_ints_of_any_size() -> None:
    """Python ints, however large, saturate as in a call, with either implication."""
    xs = [2**70, -2**70, 3, 0, -1]
    for system in (paper_tau_fuzzy(), MamdaniSystem.from_dict(CASES["paper_product"])):
        got = system.evaluate_floats(xs)
        np.testing.assert_allclose(got, [TAU_MAX, -TAU_MAX, TAU_MAX, 0.0, -TAU_MAX],
                                   rtol=0, atol=1e-11)
        np.testing.assert_array_equal(got, system(np.array(xs, dtype=float)))


def test_evenly_spaced_sets_name_themselves_in_errors() -> None:
    with pytest.raises(FuzzyError, match=re.escape(
            "evenly spaced sets ['a', 'b']: universe [1.0, -1.0] is empty or not finite")):
        evenly_spaced_sets(["a", "b"], (1.0, -1.0))
    with pytest.raises(FuzzyError, match=re.escape(
            "evenly spaced sets ['a']: need at least two names")):
        evenly_spaced_sets(["a"], (-1.0, 1.0))


@pytest.mark.parametrize("universe", [(-0.7, 0.9), (2.3, 2.9), (-3.1, 0.7), (0.0, 4.0)])
@pytest.mark.parametrize("n", [2, 3, 4, 7])
def test_evenly_spaced_sets_run_exactly_from_lo_to_hi(universe, n: int) -> None:
    """Shoulders on both edges, each foot at the neighbour's peak, peaks (n - 1) equal steps
    apart, also on universes where 0.5 (lo + hi) + 0.5 (hi - lo) rounds away from hi."""
    lo, hi = universe
    names = [f"s{i}" for i in range(n)]
    sets = evenly_spaced_sets(names, universe)
    assert [s.name for s in sets] == names
    assert (sets[0].left, sets[0].peak, sets[-1].peak, sets[-1].right) == (lo, lo, hi, hi)
    peaks = np.array([s.peak for s in sets])
    np.testing.assert_allclose(peaks, np.linspace(lo, hi, n), rtol=0, atol=1e-15 * (hi - lo))
    for a, b in zip(sets, sets[1:], strict=False):
        assert (a.right, b.left) == (b.peak, a.peak)
    FuzzyVariable("v", universe, sets)  # a valid variable: shoulders only on the edges


def test_building_a_system_emits_no_warning() -> None:
    """Parallel or vertical lines in the construction are expected, not warned about
    (NumPy's divide and invalid-value warnings are RuntimeWarnings)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for d in CASES.values():
            MamdaniSystem.from_dict(d)
        paper_tau_fuzzy()
        default_alpha_supervisor()
    assert [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)] == []


# --- the compiled table on random systems -------------------------------------------------


def random_system(seed: int) -> dict:
    """A random SISO system: 2-5 input and output sets, random overlaps and feet (a foot is
    the neighbour's peak or a random point), shoulders on the edges, random rules."""
    rng = np.random.default_rng(seed)

    def variable(n: int, lo: float, hi: float) -> dict:
        pk = np.sort(rng.uniform(lo, hi, n))
        pk[0], pk[-1] = lo, hi
        sets = {}
        for k in range(n):
            left = lo if k == 0 else pk[k - 1] if rng.random() < 0.5 else rng.uniform(lo, pk[k])
            right = (hi if k == n - 1 else pk[k + 1] if rng.random() < 0.5
                     else rng.uniform(pk[k], hi))
            sets[f"s{k}"] = [float(left), float(pk[k]), float(right)]
        return {"universe": [lo, hi], "sets": sets}

    n_in, n_out = (int(v) for v in rng.integers(2, 6, 2))
    return {"input": variable(n_in, -1.0, 1.0), "output": variable(n_out, -2.0, 3.0),
            "rules": {f"s{k}": f"s{rng.integers(n_out)}" for k in range(n_in)},
            "implication": "min"}


@settings(max_examples=25, derandomize=True, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_tables_are_exact_and_need_no_split(seed: int) -> None:
    """The analysis finds every interval on which A(x) and M(x) are polynomials (no piece
    of the table had to be split after its check) and the table is exact to rounding."""
    d = random_system(seed)
    try:
        system = MamdaniSystem.from_dict(d)
    except FuzzyError:  # some input left without a rule: not a system
        return
    centroid = system._centroid
    assert system.n_pieces == centroid._events().size - 1
    x = np.linspace(-1.0, 1.0, 101)
    ref = np.array([exact_reference(d, float(v)) for v in x])
    np.testing.assert_allclose(system(x), ref, rtol=0, atol=1e-13 * 5.0)


@pytest.mark.parametrize("scale", [1e-6, 1e-3, 1e3, 1e6])
def test_the_table_does_not_depend_on_the_output_units(scale: float) -> None:
    """The same system with its output in other units, every output point times c: the
    centroid is c times the original, and it compiles into the same pieces. The fits' checks
    are relative to the largest area and to the output's range. A tolerance in absolute
    units would split, or fail to compile, a system whose output is in kN·m or in mN·m."""
    d = random_system(3)
    base = MamdaniSystem.from_dict(d)
    out = d["output"]
    scaled = {**d, "output": {"universe": [v * scale for v in out["universe"]],
                              "sets": {k: [v * scale for v in pts]
                                       for k, pts in out["sets"].items()}}}
    system = MamdaniSystem.from_dict(scaled)
    assert system.n_pieces == base.n_pieces == base._centroid._events().size - 1
    x = np.linspace(-1.0, 1.0, 201)
    lo, hi = out["universe"]
    np.testing.assert_allclose(system(x) / scale, base(x), rtol=0, atol=1e-13 * (hi - lo))


def test_a_rule_base_of_600_sets_compiles_one_piece_per_interval() -> None:
    """600 evenly spaced input and output sets: each input interval between two peaks holds
    one crossing of neighbouring edges, so 1198 pieces (more than the 1024 a fixed cap on
    the pieces would allow), and the table is exact at points across the universe."""
    names = [f"s{i}" for i in range(600)]
    d = {"input": {"universe": [-1.0, 1.0], "evenly_spaced": names},
         "output": {"universe": [-1.0, 1.0], "evenly_spaced": names},
         "rules": {nm: names[(7 * i) % 600] for i, nm in enumerate(names)}}
    system = MamdaniSystem.from_dict(d)
    assert system.n_pieces == 2 * 600 - 2
    x = np.random.default_rng(5).uniform(-1.0, 1.0, 25)
    dd = system.to_dict()
    ref = np.array([exact_reference(dd, float(v)) for v in x])
    np.testing.assert_allclose(system(x), ref, rtol=0, atol=1e-13 * 2.0)


def test_a_piece_failing_its_check_is_split(monkeypatch) -> None:
    """The safety net of the table: with the events withheld (only the input breakpoints),
    every piece holding an event fails its check and is halved until it passes; the table
    is then still exact to 1e-10 of the range."""
    from gtctlc.fuzzy.centroid import ExactCentroid

    monkeypatch.setattr(ExactCentroid, "_events", lambda self: self._seg_edges)
    for d in (CASES["uneven"], CASES["alpha"], random_system(4), random_system(11)):
        system = MamdaniSystem.from_dict(d)
        segments = system._centroid._seg_edges.size - 1
        assert system.n_pieces > segments + 4  # split
        lo, hi = d["input"]["universe"]
        x = np.linspace(lo, hi, 401)
        ref = np.array([exact_reference(d, float(v)) for v in x])
        olo, ohi = d["output"]["universe"]
        np.testing.assert_allclose(system(x), ref, rtol=0, atol=1e-10 * (ohi - olo))


def test_the_paper_table_has_one_piece_per_input_interval() -> None:
    """Table 1: the input breakpoints are the vertices k/3 and the crossings (2k + 1)/6 of
    neighbouring edges, 12 intervals. On each, two adjacent sets fire with h + h' = 1;
    their edges' lines cross at heights 1/2, 1 (the peaks) and 3/2, and the levels reach
    1/2 and 1 only at input breakpoints: the aggregate keeps its shape, one piece each."""
    assert paper_tau_fuzzy().n_pieces == 12


_AB = evenly_spaced_sets(["a", "b"], (0.0, 1.0))
_V = FuzzyVariable("v", (0.0, 1.0), _AB)
BAD_OBJECTS = {
    "an infinite universe": (lambda: FuzzyVariable("v", (-math.inf, 1.0), _AB),
                             "variable 'v': universe [-inf, 1.0] is empty or not finite; "
                             "expected finite lo < hi"),
    "a universe of one number": (lambda: FuzzyVariable("v", 5, _AB),
                                 "variable 'v': universe 5 must be two numbers [lo, hi]"),
    "a set of text": (lambda: TriangularSet("a", "x", 0, 1),
                      "set 'a': ('x', 0, 1) must be three numbers"),
    "a set with None": (lambda: TriangularSet("a", None, 0, 1),
                        "set 'a': (None, 0, 1) must be three numbers"),
    "a peak beyond the right foot": (lambda: TriangularSet("a", 0, 2, 1),
                                     "set 'a': (0.0, 2.0, 1.0) is not a triangle; expected a "
                                     "str name and finite left <= peak <= right with left < "
                                     "right"),
    "a set of zero width": (lambda: TriangularSet("a", 1, 1, 1),
                            "set 'a': (1.0, 1.0, 1.0) is not a triangle"),
    "a NaN peak": (lambda: TriangularSet("a", 0, math.nan, 1),
                   "set 'a': (0.0, nan, 1.0) is not a triangle"),
    "a name that is not text": (lambda: TriangularSet(1, 0, 1, 2),
                                "set 1: (0.0, 1.0, 2.0) is not a triangle"),
    "no sets": (lambda: FuzzyVariable("v", (0, 1), ()),
                "variable 'v': expected a non-empty sequence of TriangularSet, got ()"),
    "a set that is not a TriangularSet": (
        lambda: FuzzyVariable("v", (0, 1), (_AB[0], "b")),
        "variable 'v': expected a non-empty sequence of TriangularSet, got (TriangularSet("),
    "duplicate names": (lambda: FuzzyVariable("v", (0, 1), (_AB[0], TriangularSet("a", 0, 1, 1))),
                        "variable 'v': duplicate set names in ['a', 'a']"),
    "a set left of the universe": (
        lambda: FuzzyVariable("v", (0, 1), (TriangularSet("a", -0.5, 0, 1), _AB[1])),
        "variable 'v': set 'a' (-0.5, 0.0, 1.0) leaves the universe [0.0, 1.0]"),
    "a set right of the universe": (
        lambda: FuzzyVariable("v", (0, 1), (_AB[0], TriangularSet("b", 0, 1, 1.5))),
        "variable 'v': set 'b' (0.0, 1.0, 1.5) leaves the universe [0.0, 1.0]"),
    "a vertical right edge inside": (
        lambda: FuzzyVariable("v", (0, 1), (TriangularSet("a", 0, 0.5, 0.5), _AB[1])),
        "variable 'v': set 'a' (0.0, 0.5, 0.5) has a vertical edge inside the universe "
        "[0.0, 1.0]; half triangles only on its edges"),
    "a vertical left edge inside": (
        lambda: FuzzyVariable("v", (0, 1), (_AB[0], TriangularSet("b", 0.5, 0.5, 1))),
        "variable 'v': set 'b' (0.5, 0.5, 1.0) has a vertical edge inside the universe"),
    "peaks in the wrong order": (
        lambda: FuzzyVariable("v", (0, 1), (_AB[1], _AB[0])),
        "variable 'v': set peaks must increase strictly in the order given, but 'b' "
        "(peak 1.0) comes before 'a' (peak 0.0)"),
    "an unknown set": (lambda: _V.index("c"), "variable 'v': unknown set 'c'; expected one "
                                              "of: a, b"),
    "a misspelt set": (lambda: _V["bb"], "variable 'v': unknown set 'bb' (did you mean 'b'?)"),
    "an unhashable set name": (lambda: _V.index(["a"]), "variable 'v': unknown set ['a']"),
    "an output that is not a variable": (lambda: MamdaniSystem(_V, "w", {"a": "a"}),
                                         "expected two FuzzyVariable, got FuzzyVariable("),
    "an input that is not a variable": (lambda: MamdaniSystem("w", _V, {"a": "a"}),
                                        "expected two FuzzyVariable, got 'w', "),
    "rules as a list": (lambda: MamdaniSystem(_V, _V, [("a", "a")]),
                        "rules must be a non-empty table {input set: output set}, "
                        "got [('a', 'a')]"),
    "no rules": (lambda: MamdaniSystem(_V, _V, {}), "rules must be a non-empty table"),
    "the upper edge without a rule": (
        lambda: MamdaniSystem(_V, _V, {"a": "a"}),
        "input 'v' = 1.0 fires no rule (input sets without a rule: b); every input in "
        "[0.0, 1.0] must lie inside a ruled set"),
    "the lower edge without a rule": (lambda: MamdaniSystem(_V, _V, {"b": "a"}),
                                      "input 'v' = 0.0 fires no rule (input sets without a "
                                      "rule: a)"),
    "two sets without a rule": (
        lambda: MamdaniSystem(FuzzyVariable("v", (0, 1), evenly_spaced_sets("abc", (0, 1))),
                              _V, {"a": "a"}),
        "input 'v' = 0.5 fires no rule (input sets without a rule: b, c); every input in "
        "[0.0, 1.0] must lie inside a ruled set"),
    "a rule from a misspelt input set": (
        lambda: MamdaniSystem(_V, _V, {"a": "a", "bb": "b"}),
        "rule 'bb' -> 'b': unknown input set 'bb' (did you mean 'b'?); expected one of: a, b"),
    "two sets with the same peak": (
        lambda: FuzzyVariable("v", (0, 1), (TriangularSet("a", 0, 0.5, 1),
                                            TriangularSet("b", 0, 0.5, 1))),
        "variable 'v': set peaks must increase strictly in the order given, but 'a' "
        "(peak 0.5) comes before 'b' (peak 0.5)"),
}


@pytest.mark.parametrize("case", list(BAD_OBJECTS))
def test_bad_objects_raise_fuzzy_error_saying_what_is_wrong(case: str) -> None:
    make, message = BAD_OBJECTS[case]
    with pytest.raises(FuzzyError, match=re.escape(message)):
        make()


def test_sets_on_the_universe_edges_and_names_are_accepted() -> None:
    """Feet exactly on the universe's edges, shoulders there, indices by name."""
    var = FuzzyVariable("v", [0, 1], (TriangularSet("a", 0, 0, 1), TriangularSet("m", 0, 0.5, 1),
                                      TriangularSet("b", 0, 1, 1)))
    assert var.universe == (0.0, 1.0) and var.name == "v"
    assert [var.index(n) for n in ("a", "m", "b")] == [0, 1, 2] and var["m"].peak == 0.5
    np.testing.assert_array_equal(var.peak, [0.0, 0.5, 1.0])
    assert not var.peak.flags.writeable


def _with_sets(sets: dict, rules: dict) -> dict:
    return paper_dict(input={"universe": [-1, 1], "sets": sets}, rules=rules)


COVERAGE = {
    "no set at the lower edge": ({"a": [-1, -0.5, 0.5], "b": [-1, 1, 1]}, "= -1.0"),
    "no set at the upper edge": ({"a": [-1, -1, 1], "b": [-0.5, 0.5, 1]}, "= 1.0"),
    "two sets that only touch": ({"a": [-1, -1, 0], "b": [0, 1, 1]}, "= 0.0"),
}


@pytest.mark.parametrize("case", list(COVERAGE))
def test_an_input_firing_no_rule_is_named(case: str) -> None:
    sets, where = COVERAGE[case]
    with pytest.raises(FuzzyError, match=re.escape(
            f"input 'input' {where} fires no rule (the sets leave a gap there); every input "
            "in [-1.0, 1.0] must lie inside a ruled set")):
        MamdaniSystem.from_dict(_with_sets(sets, {"a": "LL", "b": "LR"}))


def test_overlapping_ruled_sets_may_leave_a_set_without_a_rule() -> None:
    sets = {"a": [-1, -1, 0.5], "m": [-0.5, 0, 0.6], "b": [-0.5, 1, 1]}
    system = MamdaniSystem.from_dict(_with_sets(sets, {"b": "LR", "a": "LL"}))
    rules = system.rules
    assert list(rules) == ["a", "b"]  # in the input sets' order
    rules["a"] = "Z"  # a copy
    assert system.rules == {"a": "LL", "b": "LR"}
    sets["b"] = [0.55, 1, 1]  # now m is needed on (0.5, 0.55]
    with pytest.raises(FuzzyError, match=re.escape(
            "input 'input' = 0.5 fires no rule (input sets without a rule: m)")):
        MamdaniSystem.from_dict(_with_sets(sets, {"b": "LR", "a": "LL"}))


@pytest.mark.parametrize("case", ["paper", "uneven", "many_to_one", "alpha"])
def test_max_active_rules_counts_the_rules_firing_at_once(case: str) -> None:
    d = CASES[case]
    lo, hi = d["input"]["universe"]
    most = max(len(_fired(d, float(x))) for x in np.linspace(lo, hi, 2001))
    assert MamdaniSystem.from_dict(d).max_active_rules == most


def test_sets_and_variables_store_floats_and_read_only_arrays() -> None:
    s = TriangularSet("a", 0, 1, np.float32(2))
    assert all(type(v) is float for v in (s.left, s.peak, s.right))
    var = FuzzyVariable(7, (np.int64(0), 2), [TriangularSet("z", 0, 0, 1), s,
                                              TriangularSet("c", 1, 2, 2)])
    assert var.name == "7" and var.universe == (0.0, 2.0) and var["a"] is s
    assert all(type(v) is float for v in var.universe)
    assert isinstance(var.sets, tuple) and var.names == ("z", "a", "c") and len(var) == 3
    for attr, want in (("left", [0, 0, 1]), ("peak", [0, 1, 2]), ("right", [1, 2, 2])):
        arr = getattr(var, attr)
        assert arr.dtype == np.float64 and not arr.flags.writeable
        np.testing.assert_array_equal(arr, want)
    mu = var.membership([[0.5, 1.5]])
    assert mu.shape == (3, 1, 2)
    np.testing.assert_array_equal(mu[:, 0], [[0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
    assert var.membership(1.0).shape == (3,)


def test_merge_points_sorts_clips_and_drops_near_duplicates() -> None:
    from gtctlc.fuzzy.sets import merge_points

    got = merge_points(np.array([5e5 + 1e-7, 3e5, 5e5, -7.0, 2e6, 1e6 - 1e-7]), 0.0, 1e6)
    np.testing.assert_array_equal(got, [0.0, 3e5, 5e5, 1e6])  # 1e-7 < 1e-12 of 1e6
    np.testing.assert_array_equal(merge_points(np.array([5e5 + 2e-6]), 0.0, 1e6),
                                  [0.0, 5e5 + 2e-6, 1e6])
    # exactly 1e-12 of the range above the last point (a power-of-two range: no rounding)
    span = 2.0**40
    tol = 1e-12 * span
    np.testing.assert_array_equal(merge_points(np.array([tol, 2.5 * tol]), 0.0, span),
                                  [0.0, 2.5 * tol, span])


def test_triangle_clips_to_the_unit_interval() -> None:
    """The helper takes inverse widths, not a peak: steeper ones give a trapezoid, cut at 1."""
    from gtctlc.fuzzy.sets import triangle

    y = np.array([-1.0, 0.5, 2.0, 5.0, 9.0, 9.5, 11.0])
    np.testing.assert_array_equal(triangle(y, 0.0, 1.0, 10.0, 1.0),
                                  [0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0])


def test_a_table_with_events_inside_its_segments() -> None:
    """Inputs A, B, C evenly spaced on [0, 1] (breakpoints 0, 1/4, 1/2, 3/4, 1); outputs
    P (0, 0.2, 0.8) and Q (0.4, 0.9, 1); rules A, C -> P and B -> Q. P's falling and Q's
    rising edge cross at y = 32/55, height 4/11; the other crossings of their lines lie at
    heights 1 (the peaks) or outside [0, 1]. A clip level passes 4/11 at x = 2/11 and 9/11
    (h_Q) and 7/22 and 15/22 (h_P), where the aggregate changes shape (one level above
    the crossing, the other reaching it): 4 segments, 4 events inside, 8 pieces."""
    d = {"input": {"universe": [0.0, 1.0], "evenly_spaced": ["A", "B", "C"]},
         "output": {"universe": [0.0, 1.0], "sets": {"P": [0.0, 0.2, 0.8],
                                                    "Q": [0.4, 0.9, 1.0]}},
         "rules": {"A": "P", "B": "Q", "C": "P"}}
    system = MamdaniSystem.from_dict(d)
    assert system.n_pieces == 8
    dd = system.to_dict()
    x = np.concatenate([np.linspace(0.0, 1.0, 201), [2 / 11, 9 / 11, 7 / 22, 15 / 22]])
    ref = np.array([exact_reference(dd, float(v)) for v in x])
    np.testing.assert_allclose(system(x), ref, rtol=0, atol=1e-14)


def test_a_table_that_cannot_be_fitted_raises_soon(monkeypatch) -> None:
    """If every check failed (areas that are no polynomials), the pieces would double on
    every round: construction stops at a cap and says so instead of running for ever."""
    from gtctlc.fuzzy.centroid import ExactCentroid

    rng = np.random.default_rng(0)

    def noise(self, x):
        return rng.uniform(1.0, 2.0, x.size), rng.uniform(1.0, 2.0, x.size)

    monkeypatch.setattr(ExactCentroid, "_exact_area_moment", noise)
    with pytest.raises(RuntimeError) as raised:
        paper_tau_fuzzy()
    assert str(raised.value) == "gtctlc.fuzzy: could not compile the centroid table"
