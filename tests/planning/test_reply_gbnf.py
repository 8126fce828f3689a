"""The reply GBNF: verbatim whole-word quotes, openings, and grammars llama.cpp compiles."""

from __future__ import annotations

import re

import pytest

from covillm.catalog import load_catalog
from covillm.planning.llm import reply_gbnf as rg
from covillm.planning.prompt import reply_schema


def spelled(words: str) -> set[str]:
    """Every string the quote rules spell (expanded by hand from the rule text)."""
    rules, starts = rg.quote_rules(words)
    body = {r.split(" ::= ")[0]: r.split(" ::= ")[1] for r in rules}

    def expand(name: str) -> set[str]:
        m = re.fullmatch(r'"((?:[^"\\]|\\.)*)"(?: \("((?:[^"\\]|\\.)*)" (q-\d+-\d+)\)\?)?',
                         body[name])
        assert m, body[name]
        word = m.group(1)
        out = {word}
        if m.group(3):
            out |= {word + m.group(2) + rest for rest in expand(m.group(3))}
        return out

    return {s for name in starts for s in expand(name)}


def test_quotes_are_verbatim_whole_words() -> None:
    words = "the big gear first, then the pin at the far left"
    got = spelled(words)
    assert {"the big gear first", "big gear", "gear", "the pin at the far left", "far"} <= got
    assert "gear first, then the pin" in got  # a quote may run across a comma and "then"
    assert words in got
    assert "ig gear" not in got and "the bi" not in got  # whole words only
    for q in got:
        assert q in words


def test_quote_rules_skip_characters_json_would_escape() -> None:
    got = spelled('put the "red" cog in')
    assert "the" in got and "red" in got and not any('"' in q for q in got)
    assert rg.quote_rules("") == ([], [])


def test_openings_follow_the_schema() -> None:
    catalog = load_catalog()
    places = {1: ["id 1", "leftmost"], 2: ["id 2", "rightmost"]}
    schema = reply_schema([1, 2], catalog)
    assert rg.allowed_openings(schema, places, "the gear") == ["ask", "bare", "plan"]
    assert rg.allowed_openings(schema, {}, "the gear") == ["ask", "bare"]
    assert rg.allowed_openings(reply_schema([], catalog), {}, "x") == ["ask"]


def test_grammar_names_every_piece() -> None:
    catalog = load_catalog()
    places = {3: ["id 3", "top-left corner"], 5: ["id 5", "right of #3"]}
    schema = reply_schema([3, 5], catalog)
    g = rg.reply_gbnf(schema, places, "the small gear, then the pin", "plan", '{"parts": [')
    root = g.splitlines()[0]
    assert root.startswith('root ::= "{\\"said\\": \\"" quote')
    assert '"right of #3\\", \\"detection_id\\": 5"' in g
    assert "(\", \" part){0,1}" in g and "(\", \" step){0,1}" in g
    for name in catalog.names():
        assert rg.lit(name) in g
    with pytest.raises(ValueError):
        rg.reply_gbnf(schema, places, "x", "ask", '{"parts"')
    with pytest.raises(ValueError):
        rg.reply_gbnf(schema, {}, "x", "plan")


def test_llama_cpp_compiles_every_opening() -> None:
    llama_cpp = pytest.importorskip("llama_cpp")
    from covillm.planning.llm.base import LLMError
    from covillm.planning.llm.embedded import default_model_path
    from covillm.planning.llm.gguf_ft import compile_grammar

    vocab = llama_cpp.Llama(model_path=str(default_model_path()), vocab_only=True, verbose=False)
    catalog = load_catalog()
    places = {1: ["id 1", "leftmost", "2nd from top"], 4: ["id 4", "below #1"]}
    schema = reply_schema([1, 4], catalog)
    words = 'first the large gear at the left; after that the "peg" below it'
    for opening in rg.allowed_openings(schema, places, words):
        head = rg.OPENINGS[opening]
        for written in ("", head[: len(head) // 2], head):
            assert compile_grammar(vocab, rg.reply_gbnf(schema, places, words, opening, written))
    with pytest.raises(LLMError, match="does not parse"):
        compile_grammar(vocab, "root ::= undefined-rule")
