"""Sphinx configuration of the convoy-driveability documentation site.

Build (warnings are errors)::

    pip install '.[docs]'
    sphinx-build -W --keep-going -b html docs docs/_build/html
"""

from __future__ import annotations

import ast
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
# docs/_ext: the gallery's scraper, named by its import path so that the configuration pickles
sys.path.insert(0, str(ROOT / "docs" / "_ext"))
# The gallery and autodoc import the library: render figures off-screen, and keep the convoy
# simulator to one thread per process (the docs build may run beside other jobs).
os.environ.setdefault("MPLBACKEND", "Agg")

import profiles  # noqa: E402  (after sys.path)

project = "convoy-driveability"
author = "convoy-driveability contributors"
copyright = "2026, convoy-driveability contributors (Apache-2.0)"
release = profiles.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "examples", "sg_execution_times.rst"]
root_doc = "index"
# The docstrings write `name` (single backticks) for a Python name: resolve it like :py:obj:,
# quietly when it is not a documented object (a parameter, a module attribute left undocumented).
default_role = "code-or-ref"
nitpicky = False

# --- autodoc / napoleon -------------------------------------------------------------------------
autodoc_default_options = {
    "members": True,
    "undoc-members": False,
    "show-inheritance": True,
    "member-order": "bysource",
    # A module's __all__ lists the names it re-exports (profiles.analytic re-exports
    # InfeasibleProfileError): document each object once, in the module that defines it.
    "ignore-module-all": True,
}
# The signatures carry the type hints; the numpy-style "Parameters" sections carry the units.
autodoc_typehints = "signature"
# The packages re-export their modules' names (``platoon.Platoon`` is ``platoon.model.Platoon``):
# each object is documented where it is defined, and the package page documents only the
# package docstring (api/*.rst use :no-members: on the packages), so no description is duplicated.
autodoc_inherit_docstrings = True
autoclass_content = "class"

napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
# Types as text: "array (n,)" must not become links to every attribute called n.
napoleon_use_param = False
napoleon_use_keyword = False
napoleon_use_ivar = True
napoleon_preprocess_types = False
napoleon_attr_annotations = True


def _underlined_headings() -> list[str]:
    """Every numpy-style heading (a line underlined by dashes) in the library's docstrings.

    Napoleon turns the sections it knows (Parameters, Returns, ...) into field lists and leaves
    the others as rst section titles, which docutils refuses inside a docstring ("Unexpected
    section title"). The library's modules use their own headings ("Modules", "Design notes",
    ...); registering each one as a napoleon custom section renders it as a rubric with its
    text, keeping the docstrings as they are.
    """
    known = {"args", "arguments", "attention", "attributes", "caution", "danger", "error", "example",
             "examples", "hint", "important", "keyword args", "keyword arguments", "methods", "note",
             "notes", "other parameters", "parameters", "receive", "receives", "return", "returns",
             "raise", "raises", "references", "see also", "tip", "todo", "warning", "warnings", "warn",
             "warns", "yield", "yields"}
    found: set[str] = set()
    for pkg in ("profiles", "platoon", "evaluation"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            try:
                tree = ast.parse(path.read_text(encoding="utf-8"))
            except (SyntaxError, UnicodeDecodeError):  # another file mid-edit: its page will say so
                continue
            for node in ast.walk(tree):
                if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                    doc = ast.get_docstring(node)
                    if not doc:
                        continue
                    lines = doc.splitlines()
                    for title, under in zip(lines, lines[1:]):
                        title, under = title.strip(), under.strip()
                        if (title and re.fullmatch(r"-{3,}", under) and len(under) >= len(title) - 1
                                and title.lower() not in known):
                            found.add(title)
    return sorted(found)


napoleon_custom_sections = _underlined_headings()

# --- HTML ---------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"convoy-driveability {release}"
html_static_path: list[str] = []
html_theme_options = {"navigation_with_keys": True}

# --- MyST (docs/vocabulary.md) ------------------------------------------------------------------
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

# --- sphinx-gallery -----------------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib", "docs_scrapers.library_figures"),
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "min_reported_time": 1,
    # An example that raises fails the build (the examples are part of what -W checks).
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
}


# --- the docstrings' plain-text conventions ------------------------------------------------------
# The library writes absolute values and norms as |a| and sup|Gamma(jw)| in running text. In rst,
# |a| is a substitution reference ("Undefined substitution referenced"); the docstrings never mean
# one, so every bar outside literals, tables and literal blocks is escaped before docutils reads it.
_LITERAL_SPAN = re.compile(r"(``.+?``|:[\w:.+-]+:`[^`]*`|`[^`]*`_?)")


def _escape_bars(text: str) -> str:
    parts = _LITERAL_SPAN.split(text)
    return "".join(p if i % 2 else re.sub(r"(?<!\\)\|", r"\\|", p) for i, p in enumerate(parts))


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def escape_absolute_values(app, what, name, obj, options, lines) -> None:  # noqa: ARG001 (Sphinx API)
    literal_above = None  # indentation of the paragraph that opened a literal block (``::``)
    opens_literal = False
    for k, line in enumerate(lines):
        stripped = line.strip()
        if literal_above is not None:
            if not stripped or _indent(line) > literal_above:
                continue
            literal_above = None
        if opens_literal and stripped:
            # the first line after "::" (and a blank line) starts the literal block when indented
            literal_above = None
        if stripped.endswith("::") or stripped.startswith(".. "):
            literal_above = _indent(line)
            continue
        if not stripped or stripped[0] in "+|=" and re.fullmatch(r"[+|=\- ]+.*", stripped) and (
                stripped.startswith(("+-", "+=", "==")) or stripped.endswith("|")):
            continue  # a grid or simple table: its bars are its structure
        lines[k] = _escape_bars(line)


# `name` in a docstring is the library's way to name a Python object (default_role): link it when
# it names one (dotted, or a public name of a package), else set it as code. A bare word such as
# `n` or `dt` is a parameter, and linking it would pick an arbitrary attribute of that name.
def _public_names() -> set[str]:
    import evaluation
    import platoon
    import platoon.design
    names: set[str] = set()
    for mod in (profiles, platoon, platoon.design, evaluation):
        names |= set(getattr(mod, "__all__", ()))
    return names


def _code_or_ref(name, rawtext, text, lineno, inliner, options=None, content=()):
    from docutils import nodes
    from sphinx.domains.python import PyXRefRole

    target = text.strip()
    bare = target.rstrip("()")
    if "." in bare.strip(".") or bare in _PUBLIC:
        return PyXRefRole()("py:obj", rawtext, text, lineno, inliner, options or {}, content)
    return [nodes.literal(rawtext, text)], []


_PUBLIC: set[str] = set()


def _napoleon_sections_only(app) -> None:
    """Napoleon reads a one-line attribute docstring as "type: text", so the library's
    ``#: The scenario ... (paper: 5 vehicles, ...)`` came out with a type "The scenario ... (paper".
    The library's attribute and constant comments are prose: napoleon is kept to the docstrings
    of modules, classes, functions and methods, where its sections are."""
    from sphinx.ext import napoleon

    listeners = app.events.listeners["autodoc-process-docstring"]
    for listener in list(listeners):
        if listener.handler is napoleon._process_docstring:
            app.disconnect(listener.id)

            def process(app, what, name, obj, options, lines):
                if what not in ("attribute", "data", "property"):
                    napoleon._process_docstring(app, what, name, obj, options, lines)

            app.connect("autodoc-process-docstring", process, priority=listener.priority)


def _reexported(app, env, node, contnode):
    """Resolve a re-exported name (`platoon.Platoon`, `VelocityProfile` in the ``profiles`` package
    docstring) to the object where it is documented: the module that defines it."""
    if node.get("refdomain") != "py":
        return None
    import importlib

    target = node["reftarget"].lstrip("~.")
    modname = node.get("py:module") or ""
    candidates = [target] if "." in target else [f"{modname}.{target}"] if modname else []
    candidates += [f"{pkg}.{target}" for pkg in ("profiles", "platoon", "platoon.design", "evaluation")
                   if target in _PUBLIC]
    for dotted in candidates:
        head, _, name = dotted.rpartition(".")
        try:
            obj = getattr(importlib.import_module(head), name)
        except (ImportError, AttributeError, ValueError):
            continue
        where = getattr(obj, "__module__", None)
        qual = getattr(obj, "__qualname__", None)
        if isinstance(obj, type(importlib)):
            where, qual = obj.__name__, None
        if not where:
            continue
        full = f"{where}.{qual}" if qual else where
        if full == dotted:
            continue
        ref = env.domains["py"].resolve_xref(env, node["refdoc"], app.builder, "obj", full, node, contnode)
        if ref is not None:
            return ref
    return None


def setup(app):
    _PUBLIC.update(_public_names())
    from docutils.parsers.rst import roles
    roles.register_local_role("code-or-ref", _code_or_ref)
    app.connect("autodoc-process-docstring", escape_absolute_values)
    _napoleon_sections_only(app)
    app.connect("missing-reference", _reexported)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
