"""Scenario files and their composition: packaged names, ``extends``, ``--set`` overrides, provenance.

A scenario may extend a base file (``extends``, relative to the extending file); mappings merge
key by key, the extending file winning, and a key set to ``null`` is removed (back to the
default). ``--set key=value`` overrides apply last, values parsed as YAML. Every key remembers
the file (or ``--set``) that set it, so that an error names where to fix it
(`platoon.schema`). YAML is read with YAML 1.2 floats (``1e-3`` is a number).
"""

from __future__ import annotations

import os
import re
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

PACKAGE = "platoon.paper_scenarios"


#: Largest scenario file read [bytes]: a scenario is a page of keys; 1 MB is a thousand pages.
MAX_FILE_BYTES = 2**20
#: Most aliases (``*name``) in one YAML document: a scenario needs a few; a "billion laughs"
#: document needs many to multiply its size.
MAX_ALIASES = 100
#: Most nodes of one document with its aliases expanded (what `_merge` and the schema walk):
#: aliases nested a few levels deep multiply the size long before they reach `MAX_ALIASES`.
MAX_NODES = 100_000


class _Loader(yaml.SafeLoader):
    """Safe YAML with YAML 1.2 floats (PyYAML, YAML 1.1, reads ``1e-3`` as a string, not 0.001),
    and bounded aliases: at most `MAX_ALIASES` aliases and `MAX_NODES` nodes once they are expanded,
    else a ``yaml.composer.ComposerError`` marked at the offending line (refused quickly, before
    any expansion)."""

    def compose_node(self, parent, index):  # type: ignore[override]
        if self.check_event(yaml.AliasEvent):
            self._n_aliases = getattr(self, "_n_aliases", 0) + 1
            if self._n_aliases > MAX_ALIASES:
                event = self.peek_event()
                raise yaml.composer.ComposerError(
                    None, None, f"more than {MAX_ALIASES} aliases (a YAML alias bomb?); write the values out",
                    event.start_mark)
        return super().compose_node(parent, index)

    def compose_document(self):  # type: ignore[override]
        node = super().compose_document()
        if node is not None:
            _check_expanded_size(node)
        return node


def _check_expanded_size(root: yaml.Node) -> None:
    """ComposerError if the node graph, aliases expanded, has more than MAX_NODES nodes."""
    sizes: dict[int, int] = {}
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        if id(node) in sizes:
            continue
        if isinstance(node, yaml.ScalarNode):
            sizes[id(node)] = 1
            continue
        children = ([c for kv in node.value for c in kv] if isinstance(node, yaml.MappingNode) else list(node.value))
        if not done:
            stack.append((node, True))
            stack.extend((c, False) for c in children if id(c) not in sizes)
            continue
        total = 1 + sum(sizes.get(id(c), 1) for c in children)
        if total > MAX_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"expands to more than {MAX_NODES:,} values through its aliases (a YAML alias bomb?)",
                node.start_mark)
        sizes[id(node)] = total


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789"))
class ScenarioError(ValueError):
    """A scenario file or override is invalid; ``problems`` holds one line per problem."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


def scenario_folder() -> Path:
    """Folder of the paper's scenario files.

    Installed, they ship as the data package `platoon.paper_scenarios` (pyproject.toml maps it to
    ``scenarios/``); imported straight from a source checkout (``python -m pytest`` in the clone,
    where the top-level folder shadows the installed package) they are ``scenarios/`` beside it.
    """
    try:
        return Path(str(resources.files(PACKAGE)))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parent.parent / "scenarios"


def packaged_names() -> list[str]:
    """Names of the packaged scenarios (``fig05``, ...), without the base file."""
    folder = scenario_folder()
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml") and p.name != "base.yaml")


def display(path: Path) -> str:
    try:
        rel = os.path.relpath(path)
    except ValueError:
        return str(path)
    return rel if not rel.startswith("..") else str(path)


def resolve(path_or_name: str | os.PathLike) -> Path:
    """The file of a scenario given by path, or by packaged name (``fig14`` or ``fig14.yaml``)."""
    if not isinstance(path_or_name, (str, os.PathLike)) or "\0" in str(path_or_name) or not str(path_or_name).strip():
        raise ScenarioError([f"scenario: expected a YAML file path or a packaged name "
                             f"({', '.join(packaged_names())}), got {path_or_name!r}"])
    p = Path(path_or_name)
    if p.is_file():
        return p
    text = str(path_or_name)
    stem = text[:-5] if text.endswith(".yaml") else text
    if os.sep not in text and "/" not in text:
        packaged = scenario_folder() / f"{stem}.yaml"
        if packaged.is_file():
            return Path(str(packaged))
    raise ScenarioError([f"{text}: no such scenario file, and no packaged scenario of that name "
                         f"(packaged: {', '.join(packaged_names())})"])


def read(path: Path, chain: tuple[Path, ...], problems: list[str]) -> tuple[dict, dict]:
    """(merged mapping, provenance {key path: source}) of a file and the files it extends."""
    src = display(path)
    if path.resolve() in chain:
        problems.append(f"{src}: extends: circular ({' -> '.join(display(c) for c in (*chain, path.resolve()))})")
        return {}, {}
    try:
        doc = load_yaml(path, src)
    except ScenarioError as exc:
        problems.extend(exc.problems)
        return {}, {}
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        problems.append(f"{src}: must be a mapping of keys (description, profile, platoon, simulation), "
                        f"got {type(doc).__name__}")
        return {}, {}
    base, prov = {}, {}
    ext = doc.pop("extends", None)
    if ext is not None:
        if not isinstance(ext, str):
            problems.append(f"{src}: extends: must be a file name, got {ext!r}")
        else:
            target = _base_file(path, ext)
            if target is None:
                problems.append(f"{src}: extends: no such file {display(path.parent / ext)}, and no packaged "
                                f"scenario of that name (packaged: base, {', '.join(packaged_names())})")
            else:
                base, prov = read(target, (*chain, path.resolve()), problems)
    _merge(base, doc, prov, src, ())
    return base, prov


def _base_file(path: Path, ext: str) -> Path | None:
    """The file an ``extends`` names: beside the extending file if there is one (a local file
    wins), else the packaged scenario of that name (``base``, ``base.yaml``, ``fig16`` ...), so
    that a user's scenario anywhere can build on the paper's."""
    for name in (ext,) if ext.endswith(".yaml") else (ext, f"{ext}.yaml"):
        local = path.parent / name
        if local.is_file():
            return local
    if "/" in ext or os.sep in ext:
        return None
    packaged = scenario_folder() / (ext if ext.endswith(".yaml") else f"{ext}.yaml")
    return Path(str(packaged)) if packaged.is_file() else None


def load_yaml(path: Path, src: str) -> Any:
    """The YAML document of a file, read as every toolkit input file is (scenarios, sweeps).

    `_read_text`'s checks first (size, UTF-8, no NUL), then the bounded safe loader (`_Loader`:
    YAML 1.2 floats, bounded aliases). Any problem raises `ScenarioError` with one line naming
    `src` (the file as shown to the user) and, for a YAML error, the line.
    """
    text = _read_text(path, src)
    try:
        return yaml.load(text, Loader=_Loader)
    except RecursionError:
        raise ScenarioError([f"{src}: not valid YAML (nested too deeply)"]) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise ScenarioError([f"{src}: {where}not valid YAML ({getattr(exc, 'problem', None) or exc})"]) from None


def _read_text(path: Path, src: str) -> str:
    """The UTF-8 text of a scenario file (BOM dropped), or ScenarioError naming the file.

    Refused before reading: a missing file, a folder, a file over `MAX_FILE_BYTES`; after: bytes
    that are not UTF-8 (the first bad byte and its offset named), NUL bytes.
    """
    try:
        st = path.stat()
    except FileNotFoundError:
        raise ScenarioError([f"{src}: no such file"]) from None
    except OSError as exc:
        raise ScenarioError([f"{src}: cannot read ({exc.strerror or exc})"]) from None
    if path.is_dir():
        raise ScenarioError([f"{src}: is a folder, expected a scenario YAML file"])
    if not path.is_file():
        raise ScenarioError([f"{src}: not a regular file, expected a scenario YAML file"])
    if st.st_size > MAX_FILE_BYTES:
        raise ScenarioError([f"{src}: {st.st_size:,} bytes, over the {MAX_FILE_BYTES:,}-byte budget of a scenario "
                             "file (platoon.composition.MAX_FILE_BYTES)"])
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError([f"{src}: cannot read ({exc.strerror or exc})"]) from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ScenarioError([f"{src}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})"]) from None
    if "\x00" in text:
        line = text[: text.index("\x00")].count("\n") + 1
        raise ScenarioError([f"{src}: line {line}: not text (NUL byte)"])
    return text


def _merge(base: dict, over: dict, prov: dict, src: str, prefix: tuple) -> None:
    """Merge `over` into `base` in place; a None value removes the key."""
    for key, val in over.items():
        path = (*prefix, key)
        if val is None:
            base.pop(key, None)
            for p in [p for p in prov if p[: len(path)] == path]:
                del prov[p]
            continue
        if isinstance(val, dict) and isinstance(base.get(key), dict):
            _merge(base[key], val, prov, src, path)
        else:
            base[key] = copy_config(val)
            for p in [p for p in prov if p[: len(path)] == path]:
                del prov[p]
            prov[path] = src
            if isinstance(val, dict):
                for sub in _leaves(val, path):
                    prov[sub] = src


def copy_config(val: Any) -> Any:
    """A copy of a configuration's nested mappings and lists (the leaves, YAML scalars, are shared)."""
    if isinstance(val, dict):
        return {k: copy_config(v) for k, v in val.items()}
    if isinstance(val, list):
        return [copy_config(v) for v in val]
    return val


def _leaves(d: dict, prefix: tuple) -> list[tuple]:
    out = []
    for k, v in d.items():
        out.append((*prefix, k))
        if isinstance(v, dict):
            out += _leaves(v, (*prefix, k))
    return out


def apply_overrides(cfg: dict, prov: dict, overrides: list[str], problems: list[str]) -> None:
    for item in overrides:
        if not isinstance(item, str) or "=" not in item:
            problems.append(f"--set {item}: expected key=value, e.g. platoon.controller.headway=0.6")
            continue
        key, text = item.split("=", 1)
        parts = tuple(p for p in key.strip().split("."))
        if not all(parts):
            problems.append(f"--set {item}: key must be dotted names, e.g. platoon.vehicles")
            continue
        if len(text) > 10_000:
            problems.append(f"--set {key}: value of {len(text):,} characters, over the 10,000 budget of one value")
            continue
        try:
            value = yaml.load(text, Loader=_Loader) if text.strip() else None
        except yaml.YAMLError as exc:
            why = getattr(exc, "problem", None)
            problems.append(f"--set {key}: value {text[:60]!r} is not valid YAML" + (f" ({why})" if why else ""))
            continue
        except RecursionError:
            problems.append(f"--set {key}: value nested too deeply")
            continue
        node = cfg
        for k, p in enumerate(parts[:-1]):
            nxt = node.get(p)
            if not isinstance(nxt, dict):
                nxt = {}
                node[p] = nxt
                prov[parts[: k + 1]] = "--set"
            node = nxt
        _merge(node, {parts[-1]: value}, prov, "--set", parts[:-1])



__all__ = ["ScenarioError", "scenario_folder", "packaged_names", "resolve", "load_yaml", "copy_config", "PACKAGE"]
