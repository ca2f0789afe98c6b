"""Sphinx configuration of the sparus-gym documentation (MyST Markdown pages, the Furo theme).

Build it with ``.venv/bin/sphinx-build -W --keep-going -b html docs docs/_build/html`` after
``.venv/bin/pip install -c constraints.txt -e ".[docs]"``.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
from typing import Any

from docutils.parsers.rst import directives
from sphinx.util.docutils import SphinxDirective

import sparus_gym

project = "sparus-gym"
author = "the sparus-gym authors"
copyright = "sparus-gym authors, MIT licence"
release = sparus_gym.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # the docstrings' ``Args:`` / ``Returns:`` sections
]
source_suffix = {".md": "markdown"}
root_doc = "index"
# The committed results and training runs under docs/ are data the pages cite, not pages.
exclude_patterns = ["_build", "results", "training", "ray", "profiles", "figures"]

myst_heading_anchors = 3  # `[text](page.md#a-heading)` links to headings down to ###

html_theme = "furo"
html_title = f"sparus-gym {release}"
html_static_path = ["_static"]

# The docstrings are written for `help()` and for a plain reader: a single backtick pair is code, as
# in Markdown, and the env card's Gymnasium-style "## Section" lines are headings.
default_role = "literal"
# The packages of the optional extras (train, render, ray) that a module imports at its top, mocked
# where they are not installed, so that `pip install -e ".[docs]"` alone builds every page.
autodoc_mock_imports = [m for m in ("stable_baselines3", "sb3_contrib", "torch", "ray", "optuna", "pygame",
                                    "matplotlib", "PIL", "moviepy", "tensorboard", "tqdm", "rich")
                        if importlib.util.find_spec(m) is None]
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "signature"
napoleon_google_docstring = True
napoleon_numpy_docstring = False

_HEADING = re.compile(r"^(\s*)#{2,4} (.+?)\s*$")
_CODE = re.compile(r"(``.+?``|`[^`]+`)")


def _plain_bars(line: str) -> str:
    """A docstring line with its ``|`` outside code escaped: the docstrings write ``|x|`` for an
    absolute value or a norm (the env card's ``|a_t - a_(t-1)|²``), which reStructuredText would read
    as a substitution reference; none uses substitutions or grid tables."""
    return "".join(part if i % 2 else part.replace("|", "\\|") for i, part in enumerate(_CODE.split(line)))


def _markdown_docstring(app: Any, what: str, name: str, obj: Any, options: Any, lines: list[str]) -> None:
    """Read a docstring as its Markdown-minded author wrote it: ``## Heading`` lines become rubrics
    (reStructuredText allows no section inside a docstring) and a bare ``|`` is text."""
    out: list[str] = []
    for line in lines:
        m = _HEADING.match(line)
        if m:
            out += [f"{m[1]}.. rubric:: {m[2]}", ""]
        else:
            out.append(_plain_bars(line))
    lines[:] = out


class Submodules(SphinxDirective):
    """``submodules PACKAGE`` (in a MyST page): a section per public module of the package, with its
    autodoc, found when the docs are built (so a module added to a layer is documented without editing
    a page)."""

    required_arguments = 1
    option_spec = {"exclude-members": directives.unchanged}  # noqa: RUF012  (docutils' own attribute)

    def run(self) -> list[Any]:
        package = importlib.import_module(self.arguments[0])
        names = sorted(m.name for m in pkgutil.iter_modules(package.__path__) if not m.name.startswith("_"))
        exclude = self.options.get("exclude-members")
        text = []  # MyST, the pages' own syntax (the text is parsed as the page is)
        for name in names:
            module = f"{package.__name__}.{name}"
            text += [f"## `{module}`", "", "```{eval-rst}", f".. automodule:: {module}"]
            text += [f"   :exclude-members: {exclude}"] if exclude else []
            text += ["```", ""]  # autodoc writes reStructuredText
        return self.parse_text_to_nodes("\n".join(text), allow_section_headings=True)


def setup(app: Any) -> None:
    app.connect("autodoc-process-docstring", _markdown_docstring)
    app.add_directive("submodules", Submodules)
