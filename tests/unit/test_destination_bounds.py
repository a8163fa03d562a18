"""navigation.destination with declared [body] bounds: B is the free space inside the box, so d must lie strictly
inside it.  The loader refuses such a spec (exit 2 naming task.destination) and the kernel never accepts a PROVED
certificate for it, though every e_j(d) > 0; bounds beside a sphere world (which has its own box) are refused."""

from pathlib import Path

import pytest

from certify.kernel.boxes import CertError
from certify.kernel.exact import check_destination
from certify.kernel.spec import read_spec
from certify.spec.errors import SpecError
from certify.system import load_system

FIXTURES = Path(__file__).resolve().parents[1] / "conformance" / "fixtures" / "systems"
BOUNDS = "bounds = [[-1.25, 1.25], [-1.25, 1.25]]"


def _variant(tmp_path: Path, old: str, new: str, source: str = "wrongchi.toml") -> Path:
    text = (FIXTURES / source).read_text()
    assert old in text
    path = tmp_path / "systems" / source
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize("bounds", ["[[-0.4, 1.25], [-1.25, 1.25]]", "[[-1.25, -0.5], [-1.25, 1.25]]"])
def test_a_destination_outside_or_on_the_bounds_is_a_spec_error_and_never_proved(tmp_path, bounds):
    path = _variant(tmp_path, BOUNDS, f"bounds = {bounds}")
    with pytest.raises(SpecError) as err:
        load_system(path)
    assert err.value.key == "[task] destination", err.value.render()
    spec = read_spec(path.read_bytes())
    assert all(v > 0 for v in _entries_at_d(spec))  # every entry is > 0 at d: only the box excludes it
    with pytest.raises(CertError, match="bounds"):
        check_destination({"verdict": "PROVED", "evidence": {}}, spec)


def test_a_destination_inside_the_bounds_is_proved():
    spec = read_spec((FIXTURES / "wrongchi.toml").read_bytes())
    assert check_destination({"verdict": "PROVED", "evidence": {}}, spec) == "every e_j(d) > 0"


def test_bounds_beside_a_sphere_world_are_refused(tmp_path):
    path = _variant(tmp_path, '[body.sphere_world]', 'bounds = [[-9.0, 9.0], [-9.0, 9.0]]\n\n[body.sphere_world]',
                    "../../../../systems/unicycle.toml")
    with pytest.raises(SpecError) as err:
        load_system(path)
    assert err.value.key == "[body] bounds", err.value.render()


def _entries_at_d(spec):
    from certify.kernel.balls import Tape, env

    return Tape(list(spec.entries), spec.body).run(env(spec.body, spec.destination))
