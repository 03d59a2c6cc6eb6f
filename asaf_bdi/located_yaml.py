"""YAML files read with ``safe_load`` whose mistakes are reported at their place.

``LocatedYaml(path, error)`` reads and parses ``path``; ``fail(message, *where)`` raises
``error("file:line:col: message")`` at the node that ``where`` (keys and list indexes from
the top) leads to, or at its key with ``at_key``. ``mapping(keys, shape)`` checks the
top level: a mapping with known keys.
"""

from __future__ import annotations

from pathlib import Path

import yaml

# libyaml's loader when PyYAML was built with it: the same safe constructor, its scanner and
# parser in C. Both keep each node's place.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def mark(node) -> str:
    m = node.start_mark
    return f"{m.line + 1}:{m.column + 1}"


def node_at(root, path, at_key=False):
    node = root
    for n, part in enumerate(path):
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                if k.value == part:
                    node = k if at_key and n == len(path) - 1 else v
                    break
            else:
                return node
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) \
                and part < len(node.value):
            node = node.value[part]
        else:
            return node
    return node


def load(text: str):
    """(root node, data) of one YAML document, read once with the safe loader; (None,
    None) for an empty one."""
    loader = _LOADER(text)
    try:
        root = loader.get_single_node()
        return root, (loader.construct_document(root) if root is not None else None)
    finally:
        loader.dispose()


class LocatedYaml:
    def __init__(self, path: Path, error: type, what: str = "file"):
        self.path, self.error = Path(path), error
        try:
            text = self.path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise error(f"{self.path}:1:1: cannot read the {what}: {err}") from None
        try:
            self.root, self.data = load(text)
        except RecursionError:  # PyYAML's composer and constructor recurse per level
            raise error(f"{self.path}:1:1: the {what} nests too deeply (lists and mappings "
                        "inside each other, hundreds of levels)") from None
        except yaml.YAMLError as err:
            m = getattr(err, "problem_mark", None)
            where = f"{m.line + 1}:{m.column + 1}" if m else "1:1"
            problem = getattr(err, "problem", None) or err
            if "maximum nesting depth" in str(problem):  # libyaml's own bound
                raise error(f"{self.path}:{where}: the {what} nests too deeply (lists and "
                            "mappings inside each other, hundreds of levels)") from None
            raise error(f"{self.path}:{where}: not valid YAML: {problem}") from None

    def mapping(self, keys: tuple, shape: str) -> dict:
        """The document, which must be a mapping whose keys are among ``keys``; ``shape``
        is the message for one that is not a mapping."""
        if not isinstance(self.data, dict):
            self.fail(shape)
        for key in self.data:
            if key not in keys:
                self.fail(f"unknown key {key!r}; expected {', '.join(keys)}", key, at_key=True)
        return self.data

    def fail(self, message: str, *where, at_key: bool = False):
        node = node_at(self.root, where, at_key) if self.root is not None else None
        raise self.error(f"{self.path}:{mark(node) if node is not None else '1:1'}: {message}")
