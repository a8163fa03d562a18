"""SOS proofs of plan.done.decrease and plan.steer.decrease, re-checked from the spec."""

from fractions import Fraction as F
from pathlib import Path

import pytest

from certify.kernel.sos import check, plan_claim
from certify.kernel.spec import read_spec
from certify.obligations.plan_sos import decrease_polynomials, search_done_decrease_sos, search_steer_decrease_sos
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]


def test_engine_and_kernel_derive_the_same_claim():
    rate, vanishing = decrease_polynomials(F(3))
    m = F(1, 2)
    from certify.kernel import poly as P
    assert P.sub(rate, P.scale(vanishing, m)) == plan_claim(F(3), m)


@pytest.mark.parametrize("name", ["unicycle", "beads"])
@pytest.mark.parametrize("fn,obligation", [(search_done_decrease_sos, "plan.done.decrease"),
                                           (search_steer_decrease_sos, "plan.steer.decrease")])
def test_plans_are_proved_and_rechecked(name, fn, obligation):
    path = ROOT / "systems" / f"{name}.toml"
    ev = fn(load_system(path))
    assert ev.method == "sos" and ev.claim == "PROVED", ev.reason
    cert = {"obligation": obligation, "verdict": "PROVED", "method": "sos", "evidence": ev.certificate}
    ok, msg = check(cert, read_spec(path.read_bytes()))
    assert ok, msg


def test_certificate_is_rederived_from_the_spec_gain():
    path = ROOT / "systems" / "unicycle.toml"
    ev = search_done_decrease_sos(load_system(path))
    cert = {"obligation": "plan.done.decrease", "verdict": "PROVED", "evidence": ev.certificate}
    other = path.read_text().replace("nest_gain = 4.0", "nest_gain = 2.0")
    ok, msg = check(cert, read_spec(other.encode()))
    assert not ok and "identity" in msg
    assert not check(cert, None)[0]


def test_margin_above_the_rate_is_rejected():
    path = ROOT / "systems" / "unicycle.toml"
    ev = search_done_decrease_sos(load_system(path))
    evidence = dict(ev.certificate, margin="5")       # gain 4: the best rate is 4
    cert = {"obligation": "plan.done.decrease", "verdict": "PROVED", "evidence": evidence}
    assert not check(cert, read_spec(path.read_bytes()))[0]
