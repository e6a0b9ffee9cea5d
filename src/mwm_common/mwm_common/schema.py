"""One parameter schema: every parameter of a node written once, everything else derived.

Plain Python (no ROS import). A :class:`Param` carries key, type (from its default), default,
range or allowed values, unit, description, source and whether it is read-only at run time. A
:class:`Schema` is a node's ordered list of them. From it are derived:

- the node's ROS declarations (``mwm_common.ros_params.declare``: ``ParameterDescriptor`` with
  ranges, read-only flag and a description that names the unit and the allowed values);
- validation of a set of values (:meth:`Schema.validate`: integers accepted for doubles, ranges,
  choices; unknown keys named with the closest known key);
- the default parameter file (:meth:`Schema.to_yaml`) and the README table
  (:meth:`Schema.markdown_table`), which tests compare with the shipped files
  (:func:`replace_block` rewrites a marked block of a README);
- the ``--help`` text of the node (:meth:`Schema.help_text`).

:func:`find_section` is the one finder of a node's section in a ROS 2 parameter file;
:func:`flatten` turns its nested groups into dotted keys as ROS 2 does; :func:`load_section`
reads a file with errors naming the file and the line.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from .errors import UserError, unknown_keys_message

KINDS = ("float", "int", "bool", "str", "str_list")


class ParameterError(UserError, ValueError):
    """A parameter value, name or file is invalid; the message names the key (or file, line)."""


@dataclass(frozen=True)
class Param:
    """One parameter. ``default`` fixes the type: float, int, bool, str or a tuple of str
    (a string array: ``str_list``)."""

    key: str
    default: Any
    doc: str
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] = ()
    read_only: bool = False
    source: str = ""
    scale: float = 1.0
    """Factor from the unit of the key to SI (used by cores that pack values, e.g. the plant)."""

    def __post_init__(self) -> None:
        if isinstance(self.default, list):
            object.__setattr__(self, "default", tuple(self.default))
        if self.kind == "float":
            object.__setattr__(self, "default", float(self.default))
        if self.choices and self.default not in self.choices:
            raise ValueError(f"{self.key}: default {self.default!r} not in {self.choices}")

    @property
    def kind(self) -> str:
        d = self.default
        if isinstance(d, bool):
            return "bool"
        if isinstance(d, int):
            return "int"
        if isinstance(d, float):
            return "float"
        if isinstance(d, str):
            return "str"
        if isinstance(d, tuple) and all(isinstance(x, str) for x in d):
            return "str_list"
        raise TypeError(f"{self.key}: unsupported default {d!r}")

    def allowed(self) -> str:
        """What is allowed, for messages and descriptions: 'a number in [1, 1000]', ..."""
        if self.choices:
            return "one of " + ", ".join(c or "''" for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "a string"
        if self.kind == "str_list":
            return "a list of strings"
        noun = "a whole number" if self.kind == "int" else "a number"
        if self.lo is not None and self.hi is not None:
            return f"{noun} in [{self.lo:g}, {self.hi:g}]"
        if self.lo is not None:
            return f"{noun} >= {self.lo:g}"
        if self.hi is not None:
            return f"{noun} <= {self.hi:g}"
        return noun

    def description(self) -> str:
        """One line: the documentation, the unit, what is allowed, the source, read-only."""
        unit = f" [{self.unit}]" if self.unit else ""
        src = f" {self.source}" if self.source else ""
        ro = "; read-only at run time" if self.read_only else ""
        return f"{self.doc}{unit}; {self.allowed()}{src}{ro}"

    def check(self, value: Any, source: str = "") -> Any:
        """``value`` converted to this parameter's type, or ParameterError naming the key and
        what is allowed (integers are accepted for a float parameter)."""
        where = f"{source}: " if source else ""
        bad = ParameterError(f"{where}{self.key}: must be {self.allowed()}, got {value!r}")
        kind = self.kind
        if kind == "bool":
            if not isinstance(value, bool):
                raise bad
            return value
        if kind == "str_list":
            if not isinstance(value, list | tuple) or any(not isinstance(x, str) for x in value):
                raise bad
            return list(value)
        if kind == "str":
            if not isinstance(value, str):
                raise bad
            if self.choices and value not in self.choices:
                raise bad
            return value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise bad
        if kind == "int":
            if isinstance(value, float):
                if not value.is_integer():
                    raise bad
                value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise bad
        if (self.lo is not None and value < self.lo) or (self.hi is not None and value > self.hi):
            raise ParameterError(
                f"{where}{self.key}: {value!r} is out of range (allowed: {self.allowed()})"
            )
        return value


class Schema:
    """A node's parameters, in order (the order of its YAML file and README table)."""

    def __init__(self, node_name: str, params: Iterable[Param], title: str = "") -> None:
        self.node_name = node_name
        self.title = title
        self.params: tuple[Param, ...] = tuple(params)
        self._by_key = {p.key: p for p in self.params}
        if len(self._by_key) != len(self.params):
            seen: set[str] = set()
            dup = [p.key for p in self.params if p.key in seen or seen.add(p.key)]  # type: ignore[func-returns-value]
            raise ValueError(f"{node_name}: parameter declared twice: {dup}")

    def __iter__(self) -> Iterator[Param]:
        return iter(self.params)

    def __len__(self) -> int:
        return len(self.params)

    def __contains__(self, key: object) -> bool:
        return key in self._by_key

    def __getitem__(self, key: str) -> Param:
        return self._by_key[key]

    def keys(self) -> list[str]:
        return [p.key for p in self.params]

    def __add__(self, other: Schema) -> Schema:
        return Schema(self.node_name, (*self.params, *other.params), self.title or other.title)

    def subset(self, keys: Iterable[str]) -> Schema:
        wanted = set(keys)
        return Schema(self.node_name, (p for p in self.params if p.key in wanted), self.title)

    def with_defaults(self, values: Mapping[str, Any]) -> Schema:
        """The same schema with other defaults (e.g. those of a parameter file), checked."""
        return Schema(
            self.node_name,
            (
                replace(p, default=p.check(values[p.key])) if p.key in values else p
                for p in self.params
            ),
            self.title,
        )

    def defaults(self) -> dict[str, Any]:
        return {p.key: p.default for p in self.params}

    def unknown(self, keys: Iterable[str]) -> list[str]:
        return sorted(k for k in keys if k not in self._by_key)

    def validate(
        self,
        values: Mapping[str, Any],
        *,
        source: str = "",
        require_all: bool = False,
        base: Mapping[str, Any] | None = None,
    ) -> dict[str, Any]:
        """A complete, typed dict: ``base`` (default: the defaults) updated by ``values``.
        Unknown keys, wrong types, out-of-range values and (``require_all``) missing keys raise
        ParameterError naming them."""
        where = f"{source}: " if source else ""
        unknown = self.unknown(values)
        if unknown:
            raise ParameterError(where + unknown_keys_message("parameter", unknown, self.keys()))
        if require_all:
            missing = [k for k in self.keys() if k not in values]
            if missing:
                more = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
                raise ParameterError(f"{where}missing parameter '{missing[0]}'{more}")
        out = dict(base) if base is not None else self.defaults()
        for key, raw in values.items():
            out[key] = self._by_key[key].check(raw, source)
        return out

    # ------------------------------------------------------------------ derived documents
    def tree(self, values: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """Nested groups as in a ROS 2 parameter file (``engine: {max_power_kw: 75.0}``)."""
        vals = self.defaults() if values is None else values
        root: dict[str, Any] = {}
        for p in self.params:
            *groups, name = p.key.split(".")
            node = root
            for g in groups:
                node = node.setdefault(g, {})
            node[name] = vals[p.key]
        return root

    def to_yaml(
        self,
        values: Mapping[str, Any] | None = None,
        header: Sequence[str] = (),
        group_titles: Mapping[str, str] | None = None,
    ) -> str:
        """The node's parameter file: ``header`` comment lines, then ``<node>: ros__parameters:``
        with every key (nested groups) and its description as a trailing comment."""
        vals = self.defaults() if values is None else dict(values)
        titles = group_titles or {}
        lines = [f"# {h}".rstrip() for h in header]
        lines += [f"{self.node_name}:", "  ros__parameters:"]
        open_groups: list[str] = []
        for p in self.params:
            *groups, name = p.key.split(".")
            common = 0
            while (
                common < min(len(groups), len(open_groups))
                and groups[common] == open_groups[common]
            ):
                common += 1
            for depth in range(common, len(groups)):
                indent = "  " * (depth + 2)
                title = titles.get(".".join(groups[: depth + 1]))
                if title:
                    lines.append(f"{indent}# --- {title}")
                lines.append(f"{indent}{groups[depth]}:")
            open_groups = groups
            indent = "  " * (len(groups) + 2)
            lines.append(f"{indent}{name}: {_yaml_scalar(vals[p.key])}  # {p.description()}")
        return "\n".join(lines) + "\n"

    def markdown_table(self) -> str:
        """| parameter | default | unit | allowed | description | table of every parameter."""
        rows = [
            "| parameter | default | unit | allowed | description |",
            "|---|---|---|---|---|",
        ]
        for p in self.params:
            ro = " (read-only)" if p.read_only else ""
            src = f" {p.source}" if p.source else ""
            doc = (p.doc + src + ro).replace("|", "\\|")
            allowed = p.allowed().replace("|", "\\|")
            rows.append(
                f"| `{p.key}` | `{_yaml_scalar(p.default)}` | {p.unit} | {allowed} | {doc} |"
            )
        return "\n".join(rows) + "\n"

    def help_text(self, usage: str = "") -> str:
        """The ``--help`` text: usage, then one line per parameter."""
        lines = [usage or f"usage: ros2 run <package> {self.node_name} [--ros-args -p KEY:=VALUE]"]
        if self.title:
            lines.append(self.title)
        lines.append("")
        lines.append("parameters (key = default  [unit]  allowed; description):")
        width = max((len(p.key) for p in self.params), default=0)
        for p in self.params:
            unit = f"[{p.unit}] " if p.unit else ""
            ro = " (read-only)" if p.read_only else ""
            lines.append(
                f"  {p.key:<{width}} = {_yaml_scalar(p.default)}  {unit}{p.allowed()}; {p.doc}{ro}"
            )
        return "\n".join(lines) + "\n"


def _yaml_scalar(v: Any) -> str:
    if isinstance(v, tuple):
        v = list(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if v == "":
        return "''"
    dumped = yaml.safe_dump(v, default_flow_style=True, width=1 << 30).strip()
    return dumped.removesuffix("\n...").removesuffix("...").strip()


# ---------------------------------------------------------------------- parameter files
def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mappings -> dotted keys, as ROS 2 turns a parameter file into parameter names."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def find_section(doc: Any, node_name: str, source: str = "parameter file") -> Mapping[str, Any]:
    """The ``ros__parameters`` mapping of ``node_name`` in a parsed ROS 2 parameter file.

    Looked up as ROS 2 does: ``node_name``, ``/node_name``, a ``.../node_name`` with a namespace,
    or the wildcard ``/**``; a file that is a bare ``ros__parameters`` mapping, or a bare mapping
    of parameters, is accepted too (library files). ParameterError names the file."""
    if not isinstance(doc, Mapping):
        raise ParameterError(f"{source}: expected a mapping at the top level")
    section: Any = None
    for key in (node_name, "/" + node_name):
        if key in doc:
            section = doc[key]
            break
    else:
        matches = [k for k in doc if isinstance(k, str) and k.endswith("/" + node_name)]
        if matches:
            section = doc[matches[0]]
        elif "/**" in doc:
            section = doc["/**"]
        elif "ros__parameters" in doc:
            section = doc
        else:
            nodes = [k for k, v in doc.items() if isinstance(v, Mapping) and "ros__parameters" in v]
            if nodes:
                raise ParameterError(
                    f"{source}: no '{node_name}' section (sections: {', '.join(map(str, nodes))})"
                )
            return doc  # a bare mapping of parameters
    if not isinstance(section, Mapping) or "ros__parameters" not in section:
        raise ParameterError(f"{source}: '{node_name}' needs a 'ros__parameters' mapping")
    params = section["ros__parameters"]
    if not isinstance(params, Mapping):
        raise ParameterError(f"{source}: '{node_name}.ros__parameters' must be a mapping")
    return params


def parse_yaml(text: str, source: str) -> Any:
    """YAML text parsed, or ParameterError naming ``source`` and the line."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "context_mark", None) or getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}:" if mark is not None else ""
        problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise ParameterError(f"{source}:{where} not valid YAML ({problem})") from None


def load_section(path: str | Path, node_name: str) -> dict[str, Any]:
    """The dotted parameters of ``node_name`` in the file ``path`` (ParameterError on a missing,
    unreadable or malformed file, naming it)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ParameterError(f"{p}: cannot read the parameter file ({reason})") from None
    return flatten(find_section(parse_yaml(text, str(p)), node_name, str(p)))


# ---------------------------------------------------------------------- generated blocks
def block_markers(name: str) -> tuple[str, str]:
    return (f"<!-- generated: {name} -->", f"<!-- end generated: {name} -->")


def replace_block(text: str, name: str, content: str) -> str:
    """``text`` with the block between the markers of ``name`` replaced by ``content``
    (ValueError when the markers are missing)."""
    begin, end = block_markers(name)
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"markers {begin!r} ... {end!r} not found")
    return text[: i + len(begin)] + "\n" + content + text[j:]


def extract_block(text: str, name: str) -> str:
    """The content between the markers of ``name`` (ValueError when missing)."""
    begin, end = block_markers(name)
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"markers {begin!r} ... {end!r} not found")
    return text[i + len(begin) : j].lstrip("\n")
