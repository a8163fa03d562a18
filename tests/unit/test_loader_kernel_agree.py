"""The loader refuses what the kernel's reader refuses: such a spec could never have a certificate checked, so it
is a spec error (exit 2, one message, nothing runs), not fifteen UNKNOWNs; and every spec the loader accepts in
the repository is read by the kernel."""

import glob
from pathlib import Path

import pytest

import certify.kernel.spec as kernel_spec
from certify.spec.errors import SpecError
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]


def test_a_kernel_refusal_is_a_spec_error_naming_the_file(monkeypatch):
    def refuse(data):
        raise kernel_spec.SpecError("[functions] f: expression grows beyond 20000 nodes")

    monkeypatch.setattr(kernel_spec, "read_spec", refuse)
    with pytest.raises(SpecError) as err:
        load_system(ROOT / "systems" / "unicycle.toml")
    text = str(err.value)
    assert "unicycle.toml" in text and "kernel's reader refuses" in text and "[functions] f" in text


def test_every_spec_the_loader_accepts_the_kernel_reads():
    accepted = 0
    for path in sorted(glob.glob(str(ROOT / "systems" / "**" / "*.toml"), recursive=True)
                       + glob.glob(str(ROOT / "tests" / "specs" / "**" / "*.toml"), recursive=True)):
        try:
            load_system(path)
        except SpecError as exc:
            assert "kernel's reader" not in str(exc), exc  # the loader's own rules found it first
            continue
        accepted += 1
    assert accepted >= 10


@pytest.mark.parametrize("header", ['["plans.drive"]', "['plans.drive']"])
def test_a_quoted_dotted_table_name_is_refused(tmp_path, header):
    """["plans.drive"] is one top-level table named with a dot (TOML), which the kernel reads as no [plans] drive at
    all while the loader took it for the sub-table: the two readers disagreed on the spec that ran.  Exit 2 naming the
    line and the fix, nothing run."""
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    assert "\n[plans.drive]" in text
    path = tmp_path / "quoted.toml"
    path.write_text(text.replace("\n[plans.drive]", "\n" + header, 1))
    line = path.read_text().splitlines().index(next(x for x in path.read_text().splitlines() if x.startswith(header))) + 1
    with pytest.raises(SpecError) as err:
        load_system(path)
    assert "without quotes" in str(err.value) and f":{line}:" in str(err.value)
