"""The package's build: pyproject.toml holds its metadata; this adds the compiled core.

The interpreter's hot modules (asaf_bdi/compiled.py, MODULES) are compiled with Cython
when Cython and a C compiler are there. Each extension is optional: where one cannot be
built, the build goes on and that module runs from its Python source, which is installed
either way."""

import importlib.util
import json
import os
from pathlib import Path

from setuptools import Extension, setup

HERE = Path(__file__).resolve().parent


def _compiled():
    """asaf_bdi/compiled.py, loaded on its own (the package's dependencies may not be
    installed yet)."""
    spec = importlib.util.spec_from_file_location("_asaf_compiled",
                                                  HERE / "asaf_bdi" / "compiled.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _record(compiled, names) -> None:
    """Write each compiled module's source digest beside it (compiled.RECORD): the
    installed package runs a module's source instead when the two differ."""
    by_folder: dict = {}
    for name in names:
        source = name.replace(".", "/") + ".py"
        folder = os.path.dirname(source)
        by_folder.setdefault(folder, {})[name] = compiled.source_digest(str(HERE / source))
    for folder, record in by_folder.items():
        (HERE / folder / compiled.RECORD).write_text(json.dumps(record, indent=1,
                                                                sort_keys=True) + "\n")


def _extensions() -> list:
    if os.environ.get("ASAF_BDI_PURE", "") not in ("", "0"):
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:
        return []
    compiled = _compiled()
    exts = [Extension(name, [name.replace(".", "/") + ".py"], optional=True)
            for name in compiled.MODULES]
    _record(compiled, compiled.MODULES)
    # annotation_typing off: the annotations are for readers and checkers; the types the
    # compiler uses are the .pxd files' (a function annotated -> dict may return a Mapping)
    return cythonize(exts, nthreads=os.cpu_count() or 1, quiet=True,
                     compiler_directives={"language_level": 3, "annotation_typing": False})


setup(ext_modules=_extensions(),
      options={"build_ext": {"parallel": os.cpu_count() or 1}})
