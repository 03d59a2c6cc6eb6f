"""The package's build: pyproject.toml holds its metadata; this adds the compiled core.

The interpreter's hot modules (asaf_bdi/compiled.py, MODULES) are compiled with Cython
when Cython and a C compiler are there. Each extension is optional: where one cannot be
built, the build goes on and that module runs from its Python source, which is installed
either way."""

import importlib.util
import os
from pathlib import Path

from setuptools import Extension, setup

HERE = Path(__file__).resolve().parent


def _modules() -> tuple:
    spec = importlib.util.spec_from_file_location("_asaf_compiled",
                                                  HERE / "asaf_bdi" / "compiled.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.MODULES


def _extensions() -> list:
    if os.environ.get("ASAF_BDI_PURE", "") not in ("", "0"):
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:
        return []
    exts = [Extension(name, [name.replace(".", "/") + ".py"], optional=True)
            for name in _modules()]
    # annotation_typing off: the annotations are for readers and checkers; the types the
    # compiler uses are the .pxd files' (a function annotated -> dict may return a Mapping)
    return cythonize(exts, nthreads=os.cpu_count() or 1, quiet=True,
                     compiler_directives={"language_level": 3, "annotation_typing": False})


setup(ext_modules=_extensions(),
      options={"build_ext": {"parallel": os.cpu_count() or 1}})
