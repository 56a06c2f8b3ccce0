"""Issue 14's property: any Unicode string as a name goes through every exporter without
changing what the generated code or document means. A name that a model file may carry
(printable: control characters are refused at load, with the file, field and character)
comes back from every export the same name; in derive's generated code it stays inside the
header's docstring or comment, and the code around it is the code of any other name."""

from __future__ import annotations

import ast
import dataclasses
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

import hydroarm as ha
from hydroarm import symbolic
from hydroarm.symbolic.export import _ident, _text
from hydroarm.urdf._convert import toml_value

# any code point (hypothesis draws no lone surrogates: a str from a file never holds one)
ANY = st.text(max_size=40)
# what a model file may name things: no control characters (Unicode's Cc, and the line and
# paragraph separators, which split a line as a newline does)
PRINTABLE = st.text(st.characters(exclude_categories=("Cc", "Cs", "Zl", "Zp")), min_size=1, max_size=30)
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
LANGS = ("python", "c", "octave", "latex")


@SETTINGS
@given(ANY)
def test_a_name_in_a_comment_or_docstring_is_one_line_of_ascii_that_reads_back(name):
    for lang in LANGS:
        t = _text(name, lang)
        assert t.isascii() and t.isprintable(), (lang, t)
    # Python: the docstring's value is the name itself
    assert ast.literal_eval('"""' + _text(name, "python") + '"""') == name
    # C: nothing that ends the comment or makes a trigraph
    c = _text(name, "c")
    assert "*/" not in c and "/*" not in c and "??" not in c
    # TeX: no ^^ escape
    assert "^^" not in _text(name, "latex")


@pytest.fixture(scope="module")
def dynamics():
    return symbolic.derive(ha.load("lin2010").with_fluid(None).without_payload())


def _export(dyn, lang: str) -> str:
    return {"python": symbolic.export.to_python, "c": symbolic.export.to_c,
            "octave": symbolic.export.to_octave, "latex": symbolic.export.to_latex}[lang](dyn)


def _without_docstring(tree: ast.Module) -> str:
    body = tree.body[1:] if ast.get_docstring(tree, clean=False) is not None else tree.body
    return ast.dump(ast.Module(body=body, type_ignores=[]))


@settings(SETTINGS, max_examples=40)
@given(ANY)
def test_derive_exports_mean_the_same_whatever_the_name(dynamics, name):
    # the functions' prefix is an identifier made of the name; the reference is the export
    # of a model named that identifier
    ident = _ident(name)
    assert re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", ident) and _ident(ident) == ident
    out = {lang: _export(dataclasses.replace(dynamics, name=name), lang) for lang in LANGS}
    ref = {lang: _export(dataclasses.replace(dynamics, name=ident), lang) for lang in LANGS}
    # Python: the same statements; the module's docstring holds the name as it is
    tree, ref_tree = ast.parse(out["python"]), ast.parse(ref["python"])
    assert _without_docstring(tree) == _without_docstring(ref_tree)
    assert name in ast.get_docstring(tree, clean=False)
    # C: the header comment ends where the reference's does, and everything after it is the
    # reference's text
    head, _, rest = out["c"].partition("*/")
    ref_head, _, ref_rest = ref["c"].partition("*/")
    assert rest == ref_rest and head.count("\n") == ref_head.count("\n")
    # Octave and LaTeX: the same lines, but for comment lines
    for lang in ("octave", "latex"):
        lines, ref_lines = out[lang].splitlines(), ref[lang].splitlines()
        assert len(lines) == len(ref_lines), lang
        for a, b in zip(lines, ref_lines):
            assert a == b or (a.lstrip().startswith("%") and b.lstrip().startswith("%")), (lang, a, b)


def _named(model: str, first: str, second: str) -> str:
    # (lin2010's links take their joints' names)
    text = ha.builtin_source("lin2010")
    text = text.replace('name = "lin2010"', f"name = {toml_value(model)}", 1)
    text = text.replace('name = "shoulder"', f"name = {toml_value(first)}", 1)
    return text.replace('name = "elbow"', f"name = {toml_value(second)}", 1)


@SETTINGS
@given(PRINTABLE, PRINTABLE, PRINTABLE)
def test_any_printable_name_round_trips_through_toml_urdf_and_mjcf(tmp_path, model, first, second):
    text = _named(model, first, second)
    try:
        arm = ha.loads(text, "named.toml")
    except ha.ModelError as e:
        # refused only for what a name may not be (a clash with another name, or one the
        # formats reserve), in one line naming the field
        msg = str(e)
        assert "\n" not in msg and "named.toml:" in msg and ".name" in msg, msg
        return
    assert arm.name == model and arm.joint_names[:2] == [first, second]
    # TOML: the model file again
    again = ha.loads(arm.to_toml(), "again.toml")
    assert (again.name, again.joint_names, again.link_names) == (arm.name, arm.joint_names, arm.link_names)
    # URDF: well-formed XML whose joint and link names are the model's, read back the same
    urdf = arm.to_urdf()
    root = etree.fromstring(urdf.encode())
    assert {first, second} <= {j.get("name") for j in root.iter("joint")}
    assert set(arm.link_names) <= {ln.get("name") for ln in root.iter("link")}
    path = tmp_path / "named.urdf"
    path.write_text(urdf, encoding="utf-8")
    back = ha.load(path)
    assert back.joint_names == arm.joint_names
    # MJCF: well-formed, the joints named as the model's
    mjcf = etree.fromstring(arm.to_mjcf().encode())
    assert {first, second} <= {j.get("name") for j in mjcf.iter("joint")}
