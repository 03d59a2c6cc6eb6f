"""asaf-bdi's pytest plugin: a plan's properties file is a test module.

Installed with asaf-bdi (the ``pytest11`` entry point), it collects every
``NAME_properties.py`` that sits next to a ``NAME.plan`` in the folders pytest is pointed
at: ``pytest plans/examples`` runs each property of each file as one test item (and the
three defaults of ``asaf-bdi test`` as items of the same file), on ``--asaf-examples``
examples drawn from ``--asaf-seed``. A property that does not hold fails with the
smallest example found, as the CSV that ``asaf-bdi replay`` reads, and the command that
replays it. Nothing else is collected: a properties file with no plan beside it is left
to pytest's own rules (and by default not collected).
"""

from __future__ import annotations

from pathlib import Path

import pytest

SUFFIX = "_properties.py"


def pytest_addoption(parser) -> None:
    group = parser.getgroup("asaf-bdi", "asaf-bdi plan properties (NAME_properties.py)")
    group.addoption("--asaf-examples", type=int, default=100, metavar="N",
                    help="examples per property (default 100)")
    group.addoption("--asaf-seed", type=int, default=0, metavar="S",
                    help="seeds the examples (default 0)")
    group.addoption("--asaf-model", choices=("spd", "pain-matrix"), default="spd",
                    help="the Robot Mind's pain model (default spd)")
    group.addoption("--asaf-no-defaults", action="store_true",
                    help="only the files' properties, not asaf-bdi test's three defaults")


def pytest_collect_file(file_path: Path, parent):
    if file_path.name.endswith(SUFFIX) and _plan_of(file_path).is_file():
        return PropertiesFile.from_parent(parent, path=file_path)
    return None


def _plan_of(path: Path) -> Path:
    return path.with_name(path.name[:-len(SUFFIX)] + ".plan")


class PropertiesFile(pytest.File):
    """NAME_properties.py: one item per property, the defaults first."""

    def collect(self):
        from asaf_bdi import testing
        try:
            found = testing.load_properties(self.path)
        except testing.PropertiesError as err:
            raise self.CollectError(str(err)) from None
        defaults = [] if self.config.getoption("asaf_no_defaults") else \
            list(testing.DEFAULTS)
        for fn in defaults + found:
            yield PropertyItem.from_parent(self, name=fn.__name__, fn=fn,
                                           default=fn in defaults)


class PropertyItem(pytest.Item):
    def __init__(self, *, fn, default: bool, **kwargs):
        super().__init__(**kwargs)
        self.fn, self.default = fn, default
        self.plan = _plan_of(self.path)

    def runtest(self) -> None:
        from asaf_bdi import testing
        model = self.config.getoption("asaf_model").replace("-", "_")
        testing.verify(str(self.plan), self.fn, model=model,
                       examples=self.config.getoption("asaf_examples"),
                       seed=self.config.getoption("asaf_seed"))

    def repr_failure(self, excinfo, style=None):
        from asaf_bdi import testing
        err = excinfo.value
        if isinstance(err, testing.PropertyFailed):
            why = str(err.error) or type(err.error).__name__
            return (f"{err.name} does not hold for {self.plan.name} ({err.model}): {why}\n"
                    f"smallest example: {err.example.what} ({len(err.example)} readings); "
                    f"as a CSV (save it, then asaf-bdi replay FILE.csv --plan {self.plan} "
                    f"--no-halt):\n{err.example.to_csv()}")
        from asaf_bdi.asaf.config import ConfigError
        from asaf_bdi.lang.diagnostics import PlanError
        if isinstance(err, (ConfigError, PlanError)):
            return f"{self.plan}: cannot be tested: {err}"
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        what = "default property" if self.default else "property"
        return self.path, None, f"{what} {self.name} of {self.plan.name}"
