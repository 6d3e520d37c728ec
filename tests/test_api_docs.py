"""The API reference: its Examples run, and the built pages carry no raw Sphinx markup.

**Examples.** The main public functions and classes of the core modules carry a numpydoc
``Examples`` section; each is run here as a doctest (``NORMALIZE_WHITESPACE``, ``ELLIPSIS``), so
every value an example prints is the value the code computes. The list below is the set that must
have one: a missing or empty section fails.

**The built site.** ``mkdocs build --strict`` (autorefs fails on a cross-reference that does not
resolve) into a temporary folder; every module page under ``api/`` (the overview, which describes the
markup, aside) must show no reStructuredText role
(``:func:`` ``:class:`` ``:meth:`` ``:mod:`` ``:data:`` ``:attr:`` ``:exc:`` ``:obj:``) and no
literal-block marker ``::`` outside code, must render signatures with their annotations, and the
documented functions must show their Examples.
"""
from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: module → the public functions and classes whose docstring must hold a runnable Examples section
EXAMPLES = {
    "acs.robot": ["load", "Robot"],
    "acs.kinematics": ["fk", "jacobian", "analytical_jacobian", "zyz_from_rotation"],
    "acs.ik": ["ik"],
    "acs.dynamics": ["mass_matrix", "gravity", "coriolis_matrix", "inverse_dynamics"],
    "acs.sim": ["simulate", "Plant"],
    "acs.batch": ["simulate_batch"],
    "acs.linear": ["linearize"],
    "acs.control.joint": ["PD", "PDGravity", "InverseDynamics"],
    "acs.control.task": ["OperationalSpacePD", "OperationalSpaceInverseDynamics"],
    "acs.trajectory": ["quintic", "step", "line"],
}
#: examples whose first run imports a heavy dependency (python-control: about 5 s cold)
SLOW = {("acs.linear", "linearize")}
FLAGS = doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS
ROLE = re.compile(r":(?:py:)?(?:func|class|meth|mod|data|attr|exc|obj):")


def _examples(obj: object) -> str:
    doc = obj.__doc__ or ""
    _, found, rest = doc.partition("Examples\n")
    return rest if found else ""


@pytest.mark.parametrize(("module", "name"), [pytest.param(m, n, marks=[pytest.mark.slow] if (m, n) in SLOW else [])
                                             for m, names in EXAMPLES.items() for n in names])
def test_example_runs_and_prints_what_the_code_computes(module: str, name: str) -> None:
    mod = importlib.import_module(module)
    obj = getattr(mod, name)
    examples = _examples(obj)
    assert examples.count(">>> ") >= 2, f"{module}.{name}: no Examples section with >>> lines"
    test = doctest.DocTestParser().get_doctest(obj.__doc__, {}, f"{module}.{name}", module, 0)
    out: list[str] = []
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    result = runner.run(test, out=out.append)
    assert result.attempted >= 2
    assert result.failed == 0, "".join(out)


def test_the_doctest_runner_catches_a_wrong_value() -> None:
    """The check above fails on an example whose printed value is not what the code gives."""
    import acs.trajectory

    doc = acs.trajectory.quintic.__doc__
    assert doc is not None and "0.9375" in doc
    test = doctest.DocTestParser().get_doctest(doc.replace("0.9375", "0.9376"), {}, "wrong", "acs.trajectory", 0)
    result = doctest.DocTestRunner(optionflags=FLAGS).run(test, out=lambda _s: None)
    assert result.failed == 1


def raw_markup(html: str) -> list[str]:
    """The raw reStructuredText in a page's HTML: roles anywhere, ``::`` markers outside code."""
    found = [m.group(0) for m in ROLE.finditer(html)]
    prose = re.sub(r"<(code|pre)\b.*?</\1>", "", html, flags=re.S)
    prose = re.sub(r"<[^>]+>", " ", prose)  # tags (and their attributes) are not the text
    found += [prose[max(0, m.start() - 30):m.end()].strip() for m in re.finditer(r"::", prose)]
    return found


def test_raw_markup_finds_roles_and_literal_markers_but_not_code() -> None:
    assert raw_markup("<p>see :func:`acs.load`</p>") == [":func:"]
    assert raw_markup("<p>the loop obeys::</p><pre><code>x' = A x</code></pre>") == ["the loop obeys::"]
    assert raw_markup('<p>IPv6 <code>::1</code></p><a href="x" title="a::b">y</a>') == []


@pytest.mark.slow
def test_api_pages_have_no_raw_sphinx_markup(site: Path) -> None:
    pages = sorted((site / "api").glob("*/index.html"))
    assert len(pages) >= 20, pages
    bad = {p.parent.name: found[:5] for p in pages if (found := raw_markup(p.read_text()))}
    assert not bad, bad


@pytest.mark.slow
def test_api_pages_show_annotations_crossrefs_sections_and_examples(site: Path) -> None:
    robot = (site / "api" / "robot" / "index.html").read_text()
    # acs.robot.load's signature shows its annotations, the return type a link to Robot's entry
    load = robot.split('id="acs.robot.load"', 1)[1].split('class="doc doc-object doc-', 1)[0]
    assert "name_or_path" in load and "PathLike" in load and 'href="#acs.robot.Robot"' in load
    # the numpydoc Raises section is a table whose cross-references resolved to the errors page
    assert "Raises" in load and 'href="../errors/#acs.errors.URDFError"' in load
    pages = {"acs.robot": "robot", "acs.control.joint": "control", "acs.control.task": "control"}
    for module, names in EXAMPLES.items():
        page = pages.get(module, module.split(".")[-1])
        html = (site / "api" / page / "index.html").read_text()
        for name in names:
            part = html.split(f'id="{module}.{name}"', 1)[1].split('class="doc doc-object doc-', 1)[0]
            assert "Examples" in part and "&gt;&gt;&gt;" in part, f"{module}.{name}: no Examples on the page"
