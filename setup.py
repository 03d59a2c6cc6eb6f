"""The package's build: pyproject.toml holds its metadata; this adds the compiled core.

The interpreter's hot modules (asaf_bdi/compiled.py, MODULES) are compiled with Cython
when Cython and a C compiler are there. Each extension is optional: where one cannot be
built, the build goes on and that module runs from its Python source, which is installed
either way."""

import importlib.util
import json
import os
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent


def _compiled():
    """asaf_bdi/compiled.py, loaded on its own (the package's dependencies may not be
    installed yet)."""
    spec = importlib.util.spec_from_file_location("_asaf_compiled",
                                                  HERE / "asaf_bdi" / "compiled.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class _BuildExt(build_ext):
    """build_ext, then the record of what it built (compiled.RECORD), written beside the
    built modules: each one's source digest, for the modules built (or up to date) now.
    The installed package runs a module's source when the two differ, and a module that
    failed to build this time has no entry, so a build left from an earlier source
    never runs."""

    def finalize_options(self):
        super().finalize_options()
        # every core at once: an editable install (pip install -e .) builds its extensions
        # with this command set up anew, without setup()'s options
        if not self.parallel:
            self.parallel = os.cpu_count() or 1

    def build_extension(self, ext):
        super().build_extension(ext)  # an optional one that fails raises past this
        self._built.add(ext.name)

    def run(self):
        self._built: set = set()
        super().run()
        compiled = _compiled()
        by_folder: dict = {}
        for ext in self.extensions:
            if ext.name in self._built:
                source = HERE / (ext.name.replace(".", "/") + ".py")
                folder = os.path.dirname(self.get_ext_fullpath(ext.name))
                by_folder.setdefault(folder, {})[ext.name] = compiled.source_digest(str(source))
        for folder, record in by_folder.items():
            Path(folder, compiled.RECORD).write_text(json.dumps(record, indent=1,
                                                                sort_keys=True) + "\n")


def _extensions() -> list:
    if os.environ.get("ASAF_BDI_PURE", "") not in ("", "0"):
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:
        return []
    from Cython.Compiler.Errors import CompileError
    # -g0: no debug information (Python's own flags ask for it); -O2 rather than Python's
    # -O3: one module took 8.6 s to compile with Python's flags and 4.7 s with these, for
    # 0.5-1% more instructions a percept (bench/peer.py --instructions)
    exts = [Extension(name, [name.replace(".", "/") + ".py"], optional=True,
                      extra_compile_args=["-g0", "-O2"])
            for name in _compiled().MODULES]
    # annotation_typing off: the annotations are for readers and checkers; the types the
    # compiler uses are the .pxd files' (a function annotated -> dict may return a Mapping)
    options = dict(quiet=True, compiler_directives={"language_level": 3,
                                                    "annotation_typing": False})
    try:
        return cythonize(exts, nthreads=os.cpu_count() or 1, **options)
    except CompileError:  # one at a time: those Cython cannot translate run as Python
        out = []
        for ext in exts:
            try:
                out += cythonize([ext], **options)
            except CompileError:
                print(f"asaf-bdi: {ext.name} is not compiled (Cython could not translate "
                      f"it); it runs as Python", file=sys.stderr)
        return out


setup(ext_modules=_extensions(), cmdclass={"build_ext": _BuildExt})
