"""The references, listed once: every citation in a docstring of hydromech.components uses a
key of hydromech.references.REFERENCES, every entry there is cited somewhere in src/, and the
free-prose citations the one style replaced ("thesis section 4", "Modelica's ElastoGap",
"Merritt, Hydraulic Control Systems, ch. 5", ...) do not come back."""
import importlib
import inspect
import pathlib
import pkgutil
import re
import sys

import pytest

import hydromech
import hydromech.components
from hydromech.references import CITATION, REFERENCES, citations, cited

SRC = pathlib.Path(hydromech.__file__).parent
DOCS_EXT = pathlib.Path(__file__).resolve().parents[1] / "docs" / "_ext"

#: the package hydromech.components and every module of it (fluid, adaptors, ... too, not
#: only the ones of its __all__)
MODULES = ["hydromech.components"] + sorted(
    f"hydromech.components.{m.name}" for m in pkgutil.iter_modules(hydromech.components.__path__))


def docstrings(module):
    """[(qualified name, docstring)] of the module, and of every class and function defined in
    it and every method, classmethod, staticmethod and property of those classes."""
    out = [(module.__name__, module.__doc__ or "")]
    for name, obj in vars(module).items():
        if getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj):
            out.append((f"{module.__name__}.{name}", obj.__doc__ or ""))
        elif inspect.isclass(obj):
            out.append((f"{module.__name__}.{name}", obj.__doc__ or ""))
            for attr, member in vars(obj).items():
                if isinstance(member, (classmethod, staticmethod)):
                    member = member.__func__
                elif isinstance(member, property):
                    member = member.fget
                if inspect.isfunction(member) and member.__doc__:
                    out.append((f"{module.__name__}.{name}.{attr}", member.__doc__))
    return out


def unknown_citations(named_docs):
    """['<name>: cites unknown key <key>'] for the (name, docstring) pairs given."""
    return [f"{name}: cites unknown key {key!r}" for name, doc in named_docs
            for key in cited(doc) if key not in REFERENCES]


#: every module of hydromech but the registry itself (its docstring shows the style with
#: placeholder keys) and the command-line entry point (importing it runs the CLI)
ALL_MODULES = ["hydromech"] + sorted(
    m.name for m in pkgutil.walk_packages(hydromech.__path__, "hydromech.")
    if m.name not in ("hydromech.references", "hydromech.__main__"))


def all_component_docstrings():
    out = []
    for name in MODULES:
        out += docstrings(importlib.import_module(name))
    return out


# -- the style ---------------------------------------------------------------------------------

def test_cited_reads_the_one_style_and_leaves_unit_brackets_alone():
    text = """Flow [m3/s] through the lands [@thesis §4.2.2; @RIG_SPEC
        §3], stiffness K [N/m] of [@MSL Modelica.Mechanics.Translational.Components.ElastoGap]
        and [@Merritt1967]; again [@thesis eq. 4.22]."""
    assert citations(text) == [("thesis", "§4.2.2"), ("RIG_SPEC", "§3"),
                               ("MSL", "Modelica.Mechanics.Translational.Components.ElastoGap"),
                               ("Merritt1967", ""), ("thesis", "eq. 4.22")]
    assert cited(text) == ["thesis", "RIG_SPEC", "MSL", "Merritt1967"]
    assert cited("no citation: [Pa], [N s/m], [(P_0 / P_2)^(1/n)], [, ar=-3]") == []


@pytest.mark.parametrize("bad", ["[@ thesis]", "[@thesis §4; RIG_SPEC §3]", "[@]", "[@4thesis]"])
def test_a_malformed_citation_is_an_error(bad):
    with pytest.raises(ValueError, match="malformed citation"):
        citations(f"text {bad} text")


def test_the_registry_keys_are_of_the_style_and_the_entries_are_full_citations():
    for key, full in REFERENCES.items():
        assert cited(f"[@{key}]") == [key]
        assert cited(f"[@{key} §1]") == [key]
        assert len(full) > 40 and full == full.strip(), key


# -- every citation in the components uses a registry key ---------------------------------------

@pytest.mark.parametrize("name", MODULES)
def test_every_citation_in_the_components_uses_a_registry_key(name):
    module = importlib.import_module(name)
    assert unknown_citations(docstrings(module)) == []


def test_an_unknown_key_fails_and_names_the_class():
    class Fake:
        """A valve [@Merritt1967 ch. 5] as in [@Karnopp1985]."""
    problems = unknown_citations([(Fake.__qualname__, Fake.__doc__)])
    assert problems == [f"{Fake.__qualname__}: cites unknown key 'Karnopp1985'"]
    assert "test_an_unknown_key_fails_and_names_the_class.<locals>.Fake" in problems[0]


def test_the_components_cite_in_the_style():
    """The component docstrings do cite (the checks above are not vacuous)."""
    keys = {key for _, doc in all_component_docstrings() for key in cited(doc)}
    assert {"thesis", "RIG_SPEC", "Merritt1967", "MSL"} <= keys


# -- every registry entry is cited somewhere in src/ ---------------------------------------------

def test_every_registry_entry_is_cited_somewhere_in_src():
    keys = set()
    for path in SRC.rglob("*.py"):
        if path.name == "references.py" and path.parent == SRC:
            continue  # the registry's own examples do not count
        keys |= set(cited(path.read_text(encoding="utf-8")))
    assert sorted(set(REFERENCES) - keys) == [], "listed in REFERENCES but cited nowhere"


# -- the old free-prose forms are gone ------------------------------------------------------------

#: the forms the one style replaced, looked for in a docstring with its citations removed
OLD_FORMS = [
    r"\bthesis section \d",
    r"\bRIG_SPEC section \d",
    r"\bsection \d",
    r"\bthesis eqs?\. ?\d",
    r"\beqs?\. ?\d",
    r"§",
    r"\bModelica's",
    r"\bSimscape's",
    r"\bMerritt\b",
    r"Hydraulic Control Systems",
    r"\bas in (Modelica|Simscape)\b",
    r"\((Modelica|Simscape)\b",
    r"\bRIG_SPEC \(?(section|§)",
]


def old_forms(doc):
    flat = re.sub(r"\s+", " ", CITATION.sub(" ", doc))
    return [m.group(0) for pattern in OLD_FORMS for m in re.finditer(pattern, flat)]


@pytest.mark.parametrize("old", [
    "dynamics and four sharp-edged turbulent lands (thesis section 4.2.2, RIG_SPEC section 3).",
    "l [m] with DOFs (w_1, theta_1, w_2, theta_2), RIG_SPEC section 3 (thesis eq. 4.1 with its",
    "openings are shifted by the lap of the spool (Merritt, Hydraulic Control Systems, ch. 5;",
    "gives instead Modelica's ElastoGap choice: the contact force is limited",
    "opens linearly with the pressure drop above the cracking pressure (Simscape's check valve):",
    "(section 4.1.3, eq. 4.10; RIG_SPEC section 3).",
    "the supply) passes the opening backwards, as in Simscape.",
    "(Modelica.Fluid's and Simscape's isothermal liquid libraries)",
])
def test_the_old_forms_are_recognised(old):
    assert old_forms(old)


def test_no_component_docstring_uses_an_old_free_prose_form():
    found = [f"{name}: {form!r}" for name, doc in all_component_docstrings()
             for form in old_forms(doc)]
    assert found == []


def test_every_docstring_of_hydromech_cites_in_the_one_style():
    """Beyond the components too (the compiler, the studies, the diagnosis): registry keys
    only, and none of the free-prose forms."""
    named = [pair for name in ALL_MODULES for pair in docstrings(importlib.import_module(name))]
    assert len(named) > 300            # the walk found the package, not one module
    found = unknown_citations(named) + [f"{name}: {form!r}" for name, doc in named
                                        for form in old_forms(doc)]
    assert found == []


# -- the component pages render the full citations ------------------------------------------------

def test_the_component_pages_render_the_full_citations_of_the_keys_cited():
    pytest.importorskip("sphinx")
    sys.path.insert(0, str(DOCS_EXT))
    try:
        import hm_components
    finally:
        sys.path.remove(str(DOCS_EXT))
    from hydromech.components.hydraulic import ServoValve4Way
    refs = hm_components._references(ServoValve4Way)
    assert [key for key, _, _ in refs] == ["thesis", "RIG_SPEC", "MSL", "Simscape"]
    assert refs[0] == ("thesis", REFERENCES["thesis"], ["§4.2.2", "eq. 4.22"])
    text = hm_components.page("hydraulic", ServoValve4Way)
    reference = text[text.index(".. rubric:: Reference"):]
    assert ":ref:`[@thesis] <ref-thesis>`" in reference and "Cited: §4.2.2; eq. 4.22." in reference
    assert "Development of a Virtual Testing Methodology" in reference
    listing = hm_components.references_list()
    for key in REFERENCES:
        assert listing.count(f".. _ref-{key}:") == 1
