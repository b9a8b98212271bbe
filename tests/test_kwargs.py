"""Every public function or class of gtctlc that takes ``**kwargs`` rejects an unknown one.

As python-control's kwargs test does: the package is walked for public callables whose
signature has ``**kwargs``; each must be listed in :data:`CALLS`, with a call passing an
unknown keyword, which must raise TypeError naming it. A new ``**kwargs`` function
fails :func:`test_every_kwargs_callable_is_listed` until it is listed (and checked).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil

import numpy as np
import pytest

import gtctlc


def _walk() -> set[str]:
    """Qualified names of the public callables (and methods) that take **kwargs."""
    found = set()
    for info in pkgutil.walk_packages(gtctlc.__path__, "gtctlc."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            for qualname, fn in _callables(name, obj):
                params = inspect.signature(fn).parameters.values()
                if any(p.kind is p.VAR_KEYWORD for p in params):
                    found.add(f"{module.__name__}.{qualname}")
    return found


def _callables(name: str, obj):
    if inspect.isfunction(obj):
        yield name, obj
    elif inspect.isclass(obj):
        if "__init__" in vars(obj):  # its own constructor, not object's or Exception's
            yield name, obj.__init__
        for attr, value in vars(obj).items():
            if attr.startswith("_"):
                continue
            if isinstance(value, classmethod | staticmethod):
                yield f"{name}.{attr}", value.__func__
            elif inspect.isfunction(value):
                yield f"{name}.{attr}", value


def _trace():
    from gtctlc.sim.trace import Trace

    t = np.linspace(0.0, 0.1, 11)
    z = np.zeros((11, 1))
    return Trace(t=t, q=z, v=z, q_d=z, v_d=z, tau_cmd=z, tau=z, tau_dist=z,
                 saturated=z.astype(bool), controller="CTC", scenario="step",
                 joint_names=["j"])


def _suite_plot():
    from gtctlc.study.suite_result import SuiteResult

    SuiteResult(experiment=None, traces=[_trace()]).plot("step", bogus=1)  # type: ignore


#: Each **kwargs callable, called with the unknown keyword ``bogus``.
CALLS = {
    "gtctlc.controllers.base.Controller.with_gains":
        lambda: gtctlc.FSMC(3).with_gains(bogus=1),
    "gtctlc.controllers.tuned.GTFSMC": lambda: gtctlc.GTFSMC(3, bogus=1),
    "gtctlc.controllers.tuned.GTCTLC": lambda: gtctlc.GTCTLC(3, [1.0, 1.0, 1.0], bogus=1),
    "gtctlc.robot.model.Robot.from_example_robot_data":
        lambda: gtctlc.Robot.from_example_robot_data("double_pendulum", bogus=1),
    "gtctlc.robot.model.Robot.puma560": lambda: gtctlc.Robot.puma560(bogus=1),
    "gtctlc.study.suite_result.SuiteResult.plot": _suite_plot,
}


def test_every_kwargs_callable_is_listed():
    assert _walk() == set(CALLS)


@pytest.mark.filterwarnings("ignore::gtctlc.errors.PhysicalInertiaWarning")
@pytest.mark.parametrize("name", sorted(CALLS))
def test_an_unknown_keyword_is_rejected(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(TypeError, match="bogus"):
        CALLS[name]()
