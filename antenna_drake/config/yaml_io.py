"""Reading configuration files: bounded text, strict YAML, key checks, dotted overrides.

Every configuration (mechanism scenario, run file) is read through this module
before Drake's :func:`pydrake.common.yaml.yaml_load_typed` turns it into
typed dataclasses:

* :func:`read_config_text` reads a regular file as UTF-8 text of at most
  :data:`MAX_CONFIG_BYTES` (FIFOs, devices, folders, binary files and
  unreadable paths are refused with one line naming the path);
* :func:`parse_mapping` parses YAML strictly: duplicate keys are errors,
  nesting is limited to :data:`MAX_DEPTH` levels and :data:`MAX_NODES`
  nodes (aliases included), local tags (``!CascadeControllerConfig``) are kept;
* :func:`check_keys` rejects unknown keys with their full dotted path and the
  nearest known key, and a section that is not a mapping (``platform: ~``);
* :func:`check_required` lists every missing required field at once;
* :func:`override_text` turns ``--set legs.stiffness_n_per_m=3e7`` into a
  nested YAML document that is loaded over the configuration like a file.

Examples
--------
>>> from antenna_drake.config.scenario import Scenario
>>> print(override_text("legs.stiffness_n_per_m=3e7", Scenario), end="")
legs:
  stiffness_n_per_m: 3e7
>>> try:
...     override_text("legs.stifness_n_per_m=3e7", Scenario)
... except ConfigError as e:
...     print(e)  # doctest: +ELLIPSIS
--set legs.stifness_n_per_m=3e7: unknown key 'legs.stifness_n_per_m'; did you mean 'legs.stiffness_n_per_m'? ...
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import re
import stat
import typing
from pathlib import Path

from antenna_drake.config.validation import ConfigError
from antenna_drake.outputs.errors import InputFileError
from antenna_drake.outputs.files import read_input_bytes

#: Largest configuration file read, bytes.
MAX_CONFIG_BYTES = 1_000_000
#: Deepest nesting of mappings and lists accepted.
MAX_DEPTH = 32
#: Most YAML nodes accepted in one document (aliases count every time they are used).
MAX_NODES = 200_000
#: Longest chain of ``base_scenario`` files.
MAX_BASE_CHAIN = 16


class TaggedMapping(dict):
    """A YAML mapping with a local tag (``!Name {...}``); ``tag`` is the name without ``!``."""

    tag: str = ""


# ----------------------------------------------------------------------
# Text
# ----------------------------------------------------------------------
def check_regular_file(path: str | Path, what: str, max_bytes: int, error: type[ConfigError] = ConfigError,
                       kind: str = "a YAML file", source: str | None = None) -> int:
    """The size of ``path``, a readable regular file of at most ``max_bytes``; else ``error`` naming it.

    Folders, FIFOs (whose reader would wait forever), sockets, devices,
    missing and unreadable paths are refused with one line starting with
    ``source`` (default ``"{what} {path}"``).
    """
    p = Path(path)
    where = f"{what} {p}" if source is None else source
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise error(f"{where}: no such file") from None
    except OSError as e:
        raise error(f"{where}: cannot be read ({e.strerror or e})") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{where}: is a folder, not {kind}")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{where}: is not a regular file (a FIFO, socket or device); give {kind}")
    if st.st_size > max_bytes:
        raise error(f"{where}: {st.st_size} bytes is larger than the limit of {max_bytes} bytes")
    if not os.access(p, os.R_OK):
        raise error(f"{where}: cannot be read (permission denied)")
    return st.st_size


def read_config_text(path: str | Path, what: str = "configuration file",
                     error: type[ConfigError] = ConfigError) -> str:
    """The UTF-8 text of a regular file of at most :data:`MAX_CONFIG_BYTES` bytes."""
    p = Path(path)
    check_regular_file(p, what, MAX_CONFIG_BYTES, error)
    try:  # opened non-blocking and checked again: a FIFO put there after the check never blocks
        data = read_input_bytes(p, f"{what} {p}", MAX_CONFIG_BYTES + 1)
    except InputFileError as e:
        raise error(str(e)) from None
    if len(data) > MAX_CONFIG_BYTES:
        raise error(f"{what} {p}: larger than the limit of {MAX_CONFIG_BYTES} bytes")
    return decode_config_bytes(data, f"{what} {p}", error)


def decode_config_bytes(data: bytes, source: str, error: type[ConfigError] = ConfigError) -> str:
    if b"\x00" in data:
        raise error(f"{source}: holds NUL bytes; it is a binary file, not YAML text")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{source}: is not UTF-8 text (byte {e.start}: {e.reason})") from None


# ----------------------------------------------------------------------
# Strict YAML
# ----------------------------------------------------------------------
def _loader_class():
    import yaml

    class StrictLoader(yaml.SafeLoader):
        """SafeLoader without duplicate keys, keeping local tags on mappings."""

    def construct_mapping(loader, node, deep=False):
        if not isinstance(node, yaml.MappingNode):
            raise yaml.constructor.ConstructorError(None, None, "expected a mapping", node.start_mark)
        seen = set()
        for key_node, _ in node.value:  # the mapping's own keys (merged ``<<: *base`` keys may be overridden)
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = loader.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise yaml.constructor.ConstructorError(
                    None, None, f"unhashable key {key!r}", key_node.start_mark) from None
            if key in seen:
                line = key_node.start_mark.line + 1
                raise ConfigError(f"duplicate key '{key}' (line {line}); each key may appear once per section")
            seen.add(key)
        loader.flatten_mapping(node)
        out = {}
        for key_node, value_node in node.value:  # merged keys first, then the own ones, which win
            out[loader.construct_object(key_node, deep=True)] = loader.construct_object(value_node, deep=True)
        return out

    def construct_tagged(loader, tag_suffix, node):
        if isinstance(node, yaml.MappingNode):
            m = TaggedMapping(construct_mapping(loader, node, deep=True))
        elif isinstance(node, yaml.ScalarNode) and node.value == "":
            m = TaggedMapping()
        else:
            raise yaml.constructor.ConstructorError(
                None, None, f"the tag !{tag_suffix} must be followed by a mapping", node.start_mark)
        m.tag = tag_suffix
        return m

    StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    StrictLoader.add_multi_constructor("!", construct_tagged)
    return StrictLoader


_LOADER = None


#: Plain scalars YAML 1.1 reads as numbers a reader would not expect: base 60 (``1:30`` is 90) and
#: octal with a leading zero (``017`` is 15).
_SURPRISING_NUMBER = re.compile(r"[-+]?[0-9][0-9_]*(:[0-5]?[0-9])+(\.[0-9_]*)?|[-+]?0[0-7_]+")


def _check_depth(text: str) -> None:
    """The nesting limit on the event stream (iterative: a 100000-deep document costs no recursion)."""
    import yaml

    depth = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            depth += 1
            if depth > MAX_DEPTH:
                line = event.start_mark.line + 1
                raise ConfigError(f"nested deeper than {MAX_DEPTH} levels (line {line})")
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            depth -= 1


def _check_shape(node) -> None:
    """Depth and node-count limits on the composed YAML graph (aliases counted at each use)."""
    import yaml

    count = 0
    stack = [(node, 1)]
    while stack:
        n, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise ConfigError(f"more than {MAX_NODES} YAML nodes (aliases counted at each use)")
        if depth > MAX_DEPTH:
            raise ConfigError(f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                stack.append((k, depth + 1))
                stack.append((v, depth + 1))
        elif isinstance(n, yaml.SequenceNode):
            stack.extend((v, depth + 1) for v in n.value)
        elif (isinstance(n, yaml.ScalarNode) and n.style is None and n.tag.endswith((":int", ":float"))
              and _SURPRISING_NUMBER.fullmatch(n.value)):
            value = yaml.safe_load(n.value)
            raise ConfigError(f"'{n.value}' (line {n.start_mark.line + 1}) is a YAML 1.1 "
                              f"{'base-60' if ':' in n.value else 'octal'} number (= {value}); write {value} if you "
                              f"mean that, or quote it if you mean text")


def parse_yaml(text: str, source: str):
    """Parse one YAML document strictly (see the module docstring); returns plain Python data."""
    import yaml

    global _LOADER
    if _LOADER is None:
        _LOADER = _loader_class()
    if not isinstance(text, str):
        raise ConfigError(f"{source}: expected YAML text, got {type(text).__name__}")
    if len(text) > MAX_CONFIG_BYTES:
        raise ConfigError(f"{source}: {len(text)} characters is longer than the limit of {MAX_CONFIG_BYTES}")
    try:
        _check_depth(text)
        loader = _LOADER(text)
        try:
            node = loader.get_single_node()
            if node is None:
                return None
            _check_shape(node)
            return loader.construct_document(node)
        finally:
            loader.dispose()
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{source}: malformed YAML: {' '.join(str(e).split())}") from None
    except RecursionError:
        raise ConfigError(f"{source}: nested deeper than {MAX_DEPTH} levels") from None


def parse_mapping(text: str, source: str) -> dict:
    """The document as a mapping; an empty document is an error naming the source."""
    data = parse_yaml(text, source)
    if data is None:
        raise ConfigError(f"{source}: is empty; expected a YAML mapping of keys to values")
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: must be a YAML mapping of keys to values; got {type(data).__name__}")
    return data


# ----------------------------------------------------------------------
# Schemas
# ----------------------------------------------------------------------
def field_names(schema) -> list[str]:
    """Field names of a dataclass or of a pydrake struct such as ``SimulatorConfig``."""
    if dataclasses.is_dataclass(schema):
        return [f.name for f in dataclasses.fields(schema)]
    return [f.name for f in getattr(schema, "__fields__", ())]


def field_types(schema) -> dict:
    if dataclasses.is_dataclass(schema):
        return typing.get_type_hints(schema)
    return {f.name: f.type for f in getattr(schema, "__fields__", ())}


def is_struct(t) -> bool:
    return dataclasses.is_dataclass(t) or hasattr(t, "__fields__")


def struct_alternatives(t) -> list:
    """The struct types a field of type ``t`` may hold (Optional/Union unpacked); empty for scalars."""
    if is_struct(t):
        return [t]
    if typing.get_origin(t) is typing.Union or type(t).__name__ == "UnionType":
        return [a for a in typing.get_args(t) if is_struct(a)]
    return []


def _is_optional(t) -> bool:
    return type(None) in typing.get_args(t)


def _resolve_alternative(value, alternatives: list, where: str, tag_resolver=None):
    tag = getattr(value, "tag", "")
    if tag:
        for a in alternatives:
            if a.__name__ == tag:
                return a
        if tag_resolver is not None:
            found = tag_resolver(tag)
            if found is not None:
                return found
        names = ", ".join(a.__name__ for a in alternatives)
        raise ConfigError(f"'{where}': the tag !{tag} is not allowed here (allowed: {names})")
    return alternatives[0]


def check_keys(data, schema, path: str = "", tag_resolvers: dict | None = None) -> None:
    """Reject unknown keys (full path, nearest known key) and non-mapping sections, recursively.

    ``tag_resolvers`` maps a dotted field path to ``f(tag) -> schema or None``
    for fields whose allowed tags are registered at run time (controllers).
    """
    if not isinstance(data, dict):
        return
    hints = field_types(schema)
    names = field_names(schema)
    for key, value in data.items():
        where = f"{path}{key}"
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = f"; did you mean '{path}{close[0]}'?" if close else ""
            section = f"section '{path[:-1]}'" if path else "the top level"
            raise ConfigError(
                f"unknown key '{where}'{hint} (unknown keys are rejected; {section} accepts: {', '.join(names)})")
        t = hints.get(key)
        alts = struct_alternatives(t)
        if not alts:
            continue
        if value is None:
            if _is_optional(t):
                continue
            raise ConfigError(f"'{where}' is empty (null); it must be a mapping of "
                              f"{', '.join(field_names(alts[0]))}")
        if not isinstance(value, dict):
            raise ConfigError(f"'{where}' must be a mapping of {', '.join(field_names(alts[0]))}; "
                              f"got {type(value).__name__} {value!r}")
        resolver = (tag_resolvers or {}).get(where)
        chosen = _resolve_alternative(value, alts, where, resolver)
        check_keys(value, chosen, f"{where}.", tag_resolvers)


def required(default: typing.Any = None, *, default_factory: typing.Any = None) -> typing.Any:
    """A dataclass field a file without ``base_scenario`` must give (see :func:`check_required`)."""
    if default_factory is not None:
        return dataclasses.field(default_factory=default_factory, metadata={"required": True})
    return dataclasses.field(default=default, metadata={"required": True})


def missing_required(data, schema, path: str = "") -> list[str]:
    """Dotted paths of required fields absent from ``data`` (recursively into given sections)."""
    if not dataclasses.is_dataclass(schema):
        return []
    data = data if isinstance(data, dict) else {}
    hints = typing.get_type_hints(schema)
    out = []
    for f in dataclasses.fields(schema):
        where = f"{path}{f.name}"
        present = f.name in data
        if f.metadata.get("required") and not present:
            out.append(where)
            continue
        if present and dataclasses.is_dataclass(hints.get(f.name)):
            out += missing_required(data[f.name], hints[f.name], f"{where}.")
    return out


def check_required(data, schema, source: str, why: str, error: type[ConfigError] = ConfigError) -> None:
    missing = missing_required(data, schema)
    if missing:
        raise error(f"{source}: missing required field{'s' if len(missing) > 1 else ''} "
                    f"{', '.join(missing)} ({why})")


# ----------------------------------------------------------------------
# Overrides
# ----------------------------------------------------------------------
def split_override(item: str) -> tuple[list[str], str]:
    """``"a.b=VALUE"`` -> (["a", "b"], "VALUE"); ConfigError naming the item."""
    if not isinstance(item, str) or "=" not in item:
        raise ConfigError(f"--set {item}: expected KEY=VALUE with a dotted KEY, e.g. legs.stiffness_n_per_m=3e7")
    key, value = item.split("=", 1)
    parts = [p.strip() for p in key.strip().split(".")]
    if not key.strip() or any(not p for p in parts):
        raise ConfigError(f"--set {item}: KEY must be a dotted path of field names, e.g. legs.stiffness_n_per_m")
    if "\n" in value or "\r" in value:
        raise ConfigError(f"--set {item}: VALUE must be on one line")
    return parts, value.strip()


def override_text(item: str, schema, section: str = "") -> str:
    """The nested YAML document that sets one dotted key (validated against ``schema``).

    ``section``: the dotted path of ``schema`` in the whole document (e.g. ``controller``), so that a
    message names the key as the user wrote it (``--set controller.KEY=...``).
    """
    parts, value = split_override(item)
    outer = section.split(".") if section else []
    if section:
        item = f"{section}.{item}"
    t = schema
    for depth, name in enumerate(parts):
        names = field_names(t) if t is not None and is_struct(t) else []
        if name not in names:
            where = ".".join(outer + parts[: depth + 1])
            prefix = ".".join(outer + parts[:depth])
            close = difflib.get_close_matches(name, names, n=1)
            hint = f"; did you mean '{(prefix + '.') if prefix else ''}{close[0]}'?" if close else ""
            section = f"section '{prefix}'" if prefix else "the top level"
            accepts = f" ({section} accepts: {', '.join(names)})" if names else f" ('{prefix}' has no fields)"
            raise ConfigError(f"--set {item}: unknown key '{where}'{hint}{accepts}")
        nxt = field_types(t).get(name)
        alts = struct_alternatives(nxt)
        t = alts[0] if alts else None
    try:
        parse_yaml(f"v: {value}" if value else "v: ''", "VALUE")
    except ConfigError as e:
        raise ConfigError(f"--set {item}: {e}") from None
    lines = []
    for depth, name in enumerate(parts[:-1]):
        lines.append("  " * depth + f"{name}:")
    lines.append("  " * (len(parts) - 1) + f"{parts[-1]}: {value if value else chr(39) * 2}")
    return "\n".join(lines) + "\n"


def explain_yaml_error(e: Exception) -> str:
    """One line for an exception of ``yaml_load_typed``."""
    msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    if "were unknown to the schema" in msg:
        return f"{msg} (unknown keys are rejected)"
    if "could not convert" in msg or "invalid literal" in msg:
        return f"wrong type: {msg} (every numeric field takes a number in the unit its name ends in)"
    if msg.startswith("Expected a"):
        return f"wrong type: {msg}"
    if "expected a mapping node, but found scalar" in msg:
        return ("wrong type: a section was given a single value; a tag names a section's type and needs its "
                "fields after it, e.g. !CascadeControllerConfig {} for that type's defaults")
    if "object is not iterable" in msg:
        return f"wrong type: a list was expected where a single value was given ({msg})"
    return f"{type(e).__name__}: {msg}"


def load_typed(schema, text: str, source: str, defaults=None, error: type[ConfigError] = ConfigError):
    """``yaml_load_typed`` with its errors as one-line :class:`ConfigError` naming ``source``."""
    from pydrake.common.yaml import yaml_load_typed

    try:
        if defaults is None:
            return yaml_load_typed(schema=schema, data=text)
        return yaml_load_typed(schema=schema, data=text, defaults=defaults)
    except ConfigError:
        raise
    except Exception as e:  # yaml syntax, unknown keys, wrong types (RuntimeError, ValueError, TypeError)
        raise error(f"{source}: {explain_yaml_error(e)}") from None
