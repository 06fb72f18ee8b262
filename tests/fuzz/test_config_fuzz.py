"""The config loader under random YAML and random mutations of the example file.

Whatever the file holds, ``load_config`` returns a ``Config`` or raises
``ConfigError`` with exit code 2 whose key is a real dotted path: a key present in
the document, or a field of the schema under a section that is present, or the
file itself (unreadable / YAML syntax) or ``<top>``. Never any other exception.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import re
import types
import typing
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import assume, given
from hypothesis import strategies as st

from navd.config import OUTPUT_TYPES, Config, load_config
from navd.errors import ConfigError
from navd.fusion.config import FusionConfig
from tests.fuzz.corpus import EXAMPLE_CONFIG, FUZZ

#: Known loader bugs (tests/fuzz/test_regressions.py, strict xfail). The generators keep
#: clear of their triggers until they are fixed; set True then to fuzz them as well.
KNOWN_BUGS_FIXED = True
MAX_DEPTH = 400 if KNOWN_BUGS_FIXED else 40  # PyYAML recursion (bug 3)
EXAMPLE = yaml.safe_load(EXAMPLE_CONFIG.read_text())


# --------------------------------------------------------------------------- key check

def _strip(tp: Any) -> list[Any]:
    """The non-None members of a hint (unions flattened)."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        return [a for a in typing.get_args(tp) if a is not type(None)]
    return [tp]


def _children(tp: Any, part: str | int) -> list[Any]:
    """Hints reachable from ``tp`` by one key or index."""
    out: list[Any] = []
    for t in _strip(tp):
        if isinstance(part, int) and typing.get_origin(t) in (tuple, list):
            args = [a for a in typing.get_args(t) if a is not Ellipsis]
            out += args[part : part + 1] if len(args) > 1 else args
        elif dataclasses.is_dataclass(t) and isinstance(part, str):
            hints = typing.get_type_hints(t)
            out += [hints[part]] if part in hints else []
    return out


def _schema_root() -> dict[str, Any]:
    hints = dict(typing.get_type_hints(Config))
    hints["fusion"] = FusionConfig
    hints["outputs"] = tuple[typing.Union[tuple(OUTPUT_TYPES.values())], ...]  # noqa: UP007
    return hints


def _join(key: str, sub: Any) -> str:
    """Dotted-key spelling: ``a.b``, ``a[0]`` (as the loader writes them)."""
    return f"{key}[{sub}]" if isinstance(sub, int) and not isinstance(sub, bool) else (
        f"{key}.{sub}" if key else str(sub))


def real_keys(doc: Any) -> set[str]:
    """Every dotted key naming a place in ``doc``, or a schema field under one."""
    out: set[str] = set()

    def walk(node: Any, key: str, tps: list[Any], top: bool) -> None:
        fields = set(_schema_root()) if top else {
            f.name for t in tps for t2 in _strip(t) if dataclasses.is_dataclass(t2)
            for f in dataclasses.fields(t2)}
        if key.startswith("outputs[") and key.count(".") == 0:
            fields.add("type")
        if key == "fusion":
            fields.add("mode")
        out.update(_join(key, f) for f in fields)
        if isinstance(node, dict):
            for k, v in node.items():
                sub = _join(key, k)
                out.add(sub)
                child = ([_schema_root()[k]] if k in _schema_root() else []) if top else [
                    c for t in tps for c in _children(t, str(k))]
                walk(v, sub, child, False)
        elif isinstance(node, list) and not top:
            for i, v in enumerate(node):
                out.add(_join(key, i))
                walk(v, _join(key, i), [c for t in tps for c in _children(t, i)], False)

    walk(doc, "", [], True)
    return out | SCHEMA_KEYS


def _schema_keys() -> set[str]:
    """Every dotted key the schema defines, through nested sections (required-key errors)."""
    out: set[str] = set()

    def walk(key: str, tp: Any) -> None:
        for t in _strip(tp):
            if dataclasses.is_dataclass(t):
                for name, hint in typing.get_type_hints(t).items():
                    out.add(_join(key, name))
                    walk(_join(key, name), hint)

    for name, hint in _schema_root().items():
        out.add(name)
        walk(name, hint)
    out.update(("fusion.mode", "origin.lat_deg", "origin.lon_deg"))
    return out


def key_is_real(key: str, doc: Any, path: Path) -> bool:
    """True if ``key`` is the file, ``<top>``, or one of :func:`real_keys`."""
    return key in ("<top>", str(path)) or key in real_keys(doc)


SCHEMA_KEYS = _schema_keys()


def known_bug_trigger(doc: Any) -> bool:
    """True for documents that hit a known, reported loader bug (skipped until fixed)."""
    if KNOWN_BUGS_FIXED or not isinstance(doc, dict):
        return False
    outputs = doc.get("outputs")
    return isinstance(outputs, list) and any(  # bug 5: unhashable outputs[i].type
        isinstance(o, dict) and isinstance(o.get("type"), list | dict) for o in outputs)


def check(text: str, tmp_path: Path) -> None:
    """The contract: a Config, or a ConfigError (exit 2) naming a real place."""
    path = tmp_path / "navd.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    error: ConfigError | None = None
    try:
        cfg = load_config(path)
    except ConfigError as exc:
        error = exc
    if error is not None:
        assert error.exit_code == 2
        try:
            doc = yaml.safe_load(text)
        except (yaml.YAMLError, ValueError, TypeError, RecursionError):
            doc = None
        assert key_is_real(error.key, doc, path), (error.key, error.reason)
        return
    assert isinstance(cfg, Config)
    for f in dataclasses.fields(cfg.fusion) if dataclasses.is_dataclass(cfg.fusion) else ():
        v = getattr(cfg.fusion, f.name)
        if isinstance(v, float) and KNOWN_BUGS_FIXED:
            assert math.isfinite(v), f.name  # bug 4: "1e999" is read as inf


# --------------------------------------------------------------------------- strategies

SCHEMA_WORDS = sorted({*EXAMPLE, *(k for v in EXAMPLE.values() if isinstance(v, dict) for k in v),
                       "imu", "dvl", "usbl", "rates", "beacon", "port", "type", "mode"})
_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 5e-324, 2**63, -(2**63), 0, -0.0]),
    st.text(max_size=12),
    st.sampled_from(["auto", "reverse", "relay", "nmea_udp", "json_udp", "paper", "enhanced",
                     "1e3", ".5", "-1e-3", "GGA", "info", "interval", "=2", "0<=4", "nan"]
                    + (["1e999", "9" * 5000] if KNOWN_BUGS_FIXED else [])))
_keys = st.sampled_from(SCHEMA_WORDS) | st.text(min_size=1, max_size=8)
values = st.recursive(_scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(_keys, inner, max_size=5), max_leaves=20)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


PATHS = _paths(EXAMPLE)


@st.composite
def mutated_example(draw: st.DrawFn) -> Any:
    """The example document with 1-4 random edits at random places."""
    doc = copy.deepcopy(EXAMPLE)
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(PATHS))
        parent: Any = doc
        for p in path[:-1]:
            try:
                parent = parent[p]
            except (KeyError, IndexError, TypeError):
                break
        else:
            if not path:
                continue
            last = path[-1]
            op = draw(st.integers(0, 5))
            try:
                if op == 0:
                    parent[last] = draw(values)  # wrong type / any value
                elif op == 1 and isinstance(parent, dict):
                    del parent[last]  # missing key
                elif op == 2 and isinstance(parent, dict):
                    parent[draw(_keys)] = draw(values)  # unknown key
                elif op == 3:
                    parent[last] = [parent[last]]  # wrapped in a list
                elif op == 4:
                    deep: Any = parent[last]
                    for _ in range(draw(st.integers(1, MAX_DEPTH))):
                        deep = draw(st.sampled_from([[deep], {"x": deep}]))
                    parent[last] = deep  # deep nesting
                else:
                    parent[last] = draw(st.sampled_from(
                        [math.nan, math.inf, -math.inf, 10**300, -(10**18), 1e-320, True]))
            except (KeyError, IndexError, TypeError):
                pass
    return doc


def dump(doc: Any) -> str:
    assume(not known_bug_trigger(doc))
    return yaml.safe_dump(doc, default_flow_style=None, sort_keys=False, width=10_000)


# --------------------------------------------------------------------------- properties

@pytest.fixture(scope="module")
def tmp(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cfg")


def test_example_config_loads(tmp: Path) -> None:
    assert isinstance(load_config(EXAMPLE_CONFIG), Config)


@FUZZ
@given(values)
def test_random_documents(tmp: Path, doc: Any) -> None:
    """Any YAML document at all: a Config or a ConfigError naming a real key."""
    check(dump(doc), tmp)


@FUZZ
@given(st.dictionaries(st.sampled_from(sorted(EXAMPLE)) | _keys, values, max_size=8))
def test_random_section_mappings(tmp: Path, doc: dict[str, Any]) -> None:
    """Mappings of (mostly) real section names to anything."""
    check(dump(doc), tmp)


@FUZZ
@given(mutated_example())
def test_mutations_of_the_example(tmp: Path, doc: Any) -> None:
    """The example with wrong types, missing/unknown keys, nesting, NaN, huge numbers."""
    check(dump(doc), tmp)


@FUZZ
@given(st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 20),
                          st.text(alphabet=":-[]{}#&*!|>'\"%@`,? \n\t.0123456789abc",
                                  max_size=6)), min_size=1, max_size=5))
def test_text_edits_of_the_example(tmp: Path, edits: list[tuple[int, int, str]]) -> None:
    """Character-level damage to the example file: YAML errors carry the file as key."""
    text = EXAMPLE_CONFIG.read_text()
    for pos, n, ins in edits:
        pos %= len(text) + 1
        text = text[:pos] + ins + text[pos + n :]
    if not KNOWN_BUGS_FIXED and re.search(r"!!|\?|\[[^\]\n]*\][^\n]*:|\{[^}\n]*[\[{]", text):
        return  # explicit tags, complex keys: bugs 1 and 2
    check(text, tmp)
