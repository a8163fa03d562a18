"""Meta-tests over the schema: every table refuses unknown keys; documented exit codes match the CLI."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from certify.spec import SpecError, load_spec
from certify.spec.schema import SPHERE_WORLD_KEYS, TABLES

ROOT = Path(__file__).resolve().parents[2]
UNICYCLE = (ROOT / "systems" / "unicycle.toml").read_text()


def _with_key(text: str, table: str, line: str) -> str:
    header = f"[{table}]"
    lines = text.splitlines()
    for i, existing in enumerate(lines):
        if existing.split("#")[0].strip() == header:
            return "\n".join(lines[:i + 1] + [line] + lines[i + 1:]) + "\n"
    return text + f"\n{header}\n{line}\n"


@pytest.mark.parametrize("table", sorted(TABLES) + ["body.sphere_world"])
def test_every_table_refuses_an_unknown_key(table, tmp_path):
    keys = SPHERE_WORLD_KEYS if table == "body.sphere_world" else tuple(TABLES[table])
    typo = keys[0] + "x"  # close to a real key, so the message suggests it
    path = tmp_path / "typo.toml"
    path.write_text(_with_key(UNICYCLE, table, f"{typo} = 1"))
    with pytest.raises(SpecError) as info:
        load_spec(path)
    err = info.value
    assert err.key == f"[{table}] {typo}"
    assert "unknown key" in err.message
    assert f"did you mean {keys[0]!r}" in err.message
    assert err.line is not None and path.read_text().splitlines()[err.line - 1].startswith(typo)


def test_the_same_edit_with_a_known_key_loads(tmp_path):
    """The meta-test's edit itself is sound: adding a valid key in the same way is accepted."""
    path = tmp_path / "ok.toml"
    path.write_text(_with_key(UNICYCLE, "plans", 'projection = "phi"'))
    assert load_spec(path)["plans"]["projection"] == "phi"


def test_unknown_top_level_table_is_refused(tmp_path):
    path = tmp_path / "extra.toml"
    path.write_text(UNICYCLE + "\n[simulations]\nruns = 3\n")
    with pytest.raises(SpecError, match="did you mean 'simulation'"):
        load_spec(path)


def _readme_exit_codes() -> dict[int, str]:
    text = (ROOT / "README.md").read_text()
    rows = re.findall(r"^\|\s*(\d)\s*\|\s*([^|]+?)\s*\|\s*$", text, flags=re.M)
    return {int(code): meaning for code, meaning in rows}


def test_readme_exit_codes_match_the_cli_constants():
    from certify import cli

    table = _readme_exit_codes()
    assert len(table) == 5, table
    by_word = {"everything PROVED": cli.EXIT_OK, "something REFUTED": cli.EXIT_REFUTED,
               "usage or spec error": cli.EXIT_USAGE, "something UNKNOWN": cli.EXIT_UNKNOWN,
               "internal error": cli.EXIT_INTERNAL}
    for code, meaning in table.items():
        matches = [value for word, value in by_word.items() if meaning.startswith(word)]
        assert matches == [code], (code, meaning)
    assert sorted(by_word.values()) == sorted(table)


def test_the_cli_docstring_agrees_with_its_constants():
    from certify import cli

    doc = " ".join(cli.__doc__.split())
    for code, word in ((cli.EXIT_OK, "everything PROVED"), (cli.EXIT_REFUTED, "something REFUTED"),
                       (cli.EXIT_USAGE, "usage or spec error"), (cli.EXIT_UNKNOWN, "something UNKNOWN"),
                       (cli.EXIT_INTERNAL, "internal error")):
        assert f"{code} {word}" in doc
