"""certify.spec_from_dict: a spec as a dict is validated as the file is, with key paths for line numbers."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import pytest

import certify
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
INVALID = ROOT / "tests" / "specs" / "invalid"
SHIPPED = sorted((ROOT / "systems").rglob("*.toml"))


def _as_dict(path: Path):
    """What tomllib reads from the file, or None when it reads nothing (the file is no TOML a dict could be)."""
    try:
        return tomllib.loads(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
        return None


@pytest.mark.parametrize("path", sorted(INVALID.glob("*.toml")), ids=lambda p: p.stem)
def test_every_invalid_spec_as_a_dict_gets_the_cli_message(path, cli, tmp_path):
    run = cli("run", path, "--proofs", tmp_path / "proofs")
    assert run.exit_code == 2
    (line,) = run.stderr.strip().splitlines()
    cli_text = line.removeprefix("certify: ")
    data = _as_dict(path)
    if data is None:  # a file-level error: nothing a dict can carry
        assert cli_text.startswith(f"{path}:") and ("TOML" in cli_text or "UTF-8" in cli_text)
        return
    with pytest.raises(certify.SpecError) as info:
        certify.spec_from_dict(data, name=str(path))
    err = info.value
    # the CLI names file:line:, the dict names the file only; the rest is the same text
    _, _, rest = cli_text.partition(f"{path}:")
    if rest[:1].isdigit():
        rest = rest.split(":", 1)[1]
    assert str(err) == f"{path}:{rest}"
    assert err.file == str(path) and err.line is None
    assert err.key and f" {err.key}" in cli_text and err.message in cli_text


def test_most_invalid_specs_reach_the_dict_path():
    """The parametrised test above is no vacuous pass: all but the file-level cases are dicts."""
    files = sorted(INVALID.glob("*.toml"))
    not_dicts = [p.stem for p in files if _as_dict(p) is None]
    assert len(files) - len(not_dicts) >= 70
    assert set(not_dicts) == {"deep_toml_arrays", "duplicate_key", "invalid_toml", "non_utf8"}


def test_the_default_name_and_the_attributes():
    data = tomllib.loads((ROOT / "systems" / "unicycle.toml").read_text())
    data["navigation"]["k"] = 0
    with pytest.raises(certify.SpecError) as info:
        certify.spec_from_dict(data)
    err = info.value
    assert (err.key, err.value, err.message) == ("[navigation] k", 0, "must be an integer >= 1")
    assert str(err) == "<dict>: [navigation] k=0: must be an integer >= 1"


@pytest.mark.parametrize("data, key, fragment", [
    ([("system", {})], "", "expected a dict of tables, got list"),
    ({"navigation": {"k": None}}, "[navigation] k", "TOML has no null"),
    ({"task": {"destination": [0.5, object()]}}, "[task] destination[1]", "object cannot be written"),
])
def test_values_toml_cannot_hold_are_spec_errors_naming_the_key(data, key, fragment):
    with pytest.raises(certify.SpecError) as info:
        certify.spec_from_dict(data, name="layout")
    assert info.value.key == key and fragment in info.value.message
    assert str(info.value).startswith("layout:")


def test_a_list_inside_itself_is_one_clear_error():
    data = tomllib.loads((ROOT / "systems" / "unicycle.toml").read_text())
    loop: list = []
    loop.append(loop)
    data["task"]["nest"] = loop
    with pytest.raises(certify.SpecError) as info:
        certify.spec_from_dict(data)
    assert "nest too deeply" in info.value.message


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_specs_as_dicts_build_the_same_system(path):
    from_file = load_system(path)
    from_dict = certify.spec_from_dict(tomllib.loads(path.read_text()), name=path.name)
    assert from_dict.spec.values == from_file.spec.values
    assert (from_dict.obstacles, from_dict.c, from_dict.delta, from_dict.gamma, from_dict.k) == \
        (from_file.obstacles, from_file.c, from_file.delta, from_file.gamma, from_file.k)
    assert from_dict.spec_path == path.name  # no file yet: check_system writes one
    assert from_dict.spec_sha256 != from_file.spec_sha256  # the hash of the canonical text, not of the file
    assert tomllib.loads(from_dict.spec.text) == tomllib.loads(path.read_text())


def test_tuples_count_as_lists():
    data = tomllib.loads((ROOT / "systems" / "unicycle.toml").read_text())
    as_tuples = dict(data, task={"destination": (3.5, 0.0), "nest": (0.0,)})
    assert certify.spec_from_dict(as_tuples).destination == certify.spec_from_dict(data).destination


def _file_and_dict_errors(text: str, tmp_path: Path):
    """The SpecError of `text` as a file (certify run's loading) and as the dict tomllib reads from it."""
    path = tmp_path / "hostile.toml"
    path.write_text(text)
    with pytest.raises(certify.SpecError) as from_file:
        load_system(path)
    with pytest.raises(certify.SpecError) as from_dict:
        certify.spec_from_dict(tomllib.loads(text), name=str(path))
    return from_file.value, from_dict.value


def _adversarial():
    from tests.conformance import test_adversarial_loader as adversarial

    texts = [adversarial._spec(gamma=json.dumps(t)) for t in adversarial.INJECTIONS]
    for where in ("constants", "functions"):
        for name in ("sin", "pi", "x", "v", "s", "exp", "1a", "a-b", "a b", ""):
            body = f'"{name}" = 2' if where == "constants" else f'"{name}" = "x + 1"'
            texts.append(adversarial._spec(**{where: body}))
    return adversarial.MARKER, texts


def test_the_hostile_specs_of_the_conformance_suite_get_the_file_s_message(tmp_path, monkeypatch):
    """The refused expressions and names of tests/conformance/test_adversarial_loader.py, as dicts."""
    monkeypatch.chdir(tmp_path)
    marker, texts = _adversarial()
    assert len(texts) >= 50
    for text in texts:
        from_file, from_dict = _file_and_dict_errors(text, tmp_path)
        assert (from_dict.key, from_dict.value, from_dict.message) == (from_file.key, from_file.value,
                                                                      from_file.message), text
        assert from_dict.line is None
    assert not (tmp_path / marker).exists()
