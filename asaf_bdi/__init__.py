"""asaf-bdi: the Adaptive Self-Awareness Framework as a formal BDI agent framework.

The Python API (docs/python-api.md)::

    import asaf_bdi
    program = asaf_bdi.check("plans/examples/elbow_guard.plan")   # diagnostics as objects
    run = asaf_bdi.replay("online-push-1")                          # the Robot Mind on a trial
    run.first("stop_now")["seq"]

The names are loaded on first use, so that ``import asaf_bdi`` (and the CLI) stays quick.
"""

__version__ = "0.1.0"

from . import compiled as _compiled  # noqa: E402

_compiled.install()  # ASAF_BDI_PURE=1, or a source changed since its build: the source runs

__all__ = ["Agent", "Diagnostic", "MindRun", "PlanError", "Program", "Registry", "SimRun",
           "agent", "benign_push", "check", "delete_runs", "empathy", "fmt", "hand_push",
           "load_plan", "plot_run", "registry", "replay", "report_run", "rest", "runs",
           "simulate"]


def __getattr__(name: str):
    if name in __all__:
        from . import api
        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'asaf_bdi' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
