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


class _Loader(yaml.SafeLoader):
    """Safe YAML with YAML 1.2 floats: PyYAML (YAML 1.1) reads ``1e-3`` as a string, not 0.001."""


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
        doc = yaml.load(path.read_text(encoding="utf-8"), Loader=_Loader)
    except FileNotFoundError:
        problems.append(f"{src}: no such file")
        return {}, {}
    except (OSError, UnicodeDecodeError) as exc:
        problems.append(f"{src}: cannot read ({exc})")
        return {}, {}
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problems.append(f"{src}: {where}not valid YAML ({getattr(exc, 'problem', None) or exc})")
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
            target = (path.parent / ext)
            if not target.is_file():
                problems.append(f"{src}: extends: no such file {display(target)}")
            else:
                base, prov = read(target, (*chain, path.resolve()), problems)
    _merge(base, doc, prov, src, ())
    return base, prov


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
            base[key] = _copy(val)
            for p in [p for p in prov if p[: len(path)] == path]:
                del prov[p]
            prov[path] = src
            if isinstance(val, dict):
                for sub in _leaves(val, path):
                    prov[sub] = src


def _copy(val: Any) -> Any:
    if isinstance(val, dict):
        return {k: _copy(v) for k, v in val.items()}
    if isinstance(val, list):
        return [_copy(v) for v in val]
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
        try:
            value = yaml.load(text, Loader=_Loader) if text.strip() else None
        except yaml.YAMLError:
            problems.append(f"--set {key}: value {text!r} is not valid YAML")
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



__all__ = ["ScenarioError", "scenario_folder", "packaged_names", "resolve", "PACKAGE"]
