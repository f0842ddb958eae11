"""YAML input: PyYAML's safe loader, refusing a mapping that repeats a key (PyYAML keeps the last
value silently, so a file with two ``sim:`` sections would lose the first).

The parser is libyaml's where PyYAML was built with it (many times faster; scenarios are parsed
every time a run's record is read) and PyYAML's own otherwise. Both hand the same events to the
same Python constructor and resolver, so a text gives the same values either way."""

from __future__ import annotations

import yaml

_SafeLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _UniqueKeyLoader(_SafeLoader):
    pass


def _unique_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} in one mapping", key_node.start_mark)
        seen.add(key)
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                                 _unique_mapping)


def load_yaml(text: str):
    """``yaml.safe_load`` that raises ``yaml.YAMLError`` on a repeated key."""
    return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)
