"""contact.smooth_cover in the separated form (dim B = 3): the 3-bead necklace, the kernel, tampering."""

from __future__ import annotations

import copy
from fractions import Fraction
from pathlib import Path

import pytest

from certify import certificates
from certify.kernel import check_certificate
from certify.kernel.boxes import CertError, leaves
from certify.kernel.contact_separated import Separated, check_separated_cell
from certify.kernel.spec import read_spec
from certify.obligations import contact
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
NECKLACE3 = ROOT / "tests" / "specs" / "necklace3_contact.toml"


def kernel(system, evidence, claim="PROVED"):
    cert = certificates.envelope(system, "contact.smooth_cover", claim, "interval", evidence, ROOT)
    return check_certificate(cert, Path(system.spec_path).read_bytes())


def _searched(path):
    system = load_system(path)
    return system, contact.search_smooth_cover(system)


def _accepted(searched, claim: str) -> dict:
    """The search makes `claim` and the kernel accepts its certificate (returned)."""
    system, ev = searched
    assert ev.claim == claim, ev.reason
    verdict = kernel(system, ev.certificate, claim)
    assert verdict.status == "ACCEPTED", verdict.reason
    return ev.certificate


@pytest.fixture(scope="module")
def necklace3():
    return _searched(NECKLACE3)


def test_the_three_bead_necklace_is_proved_and_accepted(necklace3):
    system, ev = necklace3
    cert = _accepted(necklace3, "PROVED")
    assert cert["form"] == "separated" and len(cert["transform"]) == 3
    assert ev.detail["excluded"] == [] and ev.detail["level"] > 0.99  # xi(0) = 1 at every arc


def _cell_and_leaf(system, cert, which=0):
    """(cover, the cell, its leaf) of the certificate's which-th cell, as the kernel rebuilds them."""
    spec = read_spec(Path(system.spec_path).read_bytes())
    root = tuple((Fraction(a), Fraction(b)) for a, b in zip(cert["domain"]["lo"], cert["domain"]["hi"]))
    found = [leaf for leaf, text in leaves(cert["tree"], root) if text == f"c:{which}"]
    return Separated(spec, cert["anchors"], cert["transform"]), cert["cells"][which], found[0]


def test_a_cell_is_accepted_on_its_own_leaf(necklace3):
    system, ev = necklace3
    cover, cell, leaf = _cell_and_leaf(system, ev.certificate)
    check_separated_cell(cover, cell, 0, leaf)


def _mutations(cell):
    """(what, mutated cell) pairs, each of which breaks one claim of the cell."""
    out = []
    bad = copy.deepcopy(cell)
    bad["arcs"][0][4] = "1"  # m outside [lo, hi]
    out.append(("m", bad))
    bad = copy.deepcopy(cell)
    bad["arcs"][0][5] = "1"  # Y of the wrong sign: K leaves [lo, hi]
    out.append(("Y", bad))
    bad = copy.deepcopy(cell)
    bad["arcs"][0][1] = (bad["arcs"][0][1] + 1) % 3  # the arc claims another gripper
    out.append(("component", bad))
    bad = copy.deepcopy(cell)
    bad["arcs"][1][3] = "3"  # an arc reaching the next bead: another c_j is nonzero there
    out.append(("wide arc", bad))
    bad = copy.deepcopy(cell)
    bad["arcs"] = bad["arcs"][1:]  # one gripper without an arc
    out.append(("dropped arc", bad))
    bad = copy.deepcopy(cell)
    bad["pieces"] = bad["pieces"][1:]  # a hole in the cover of the circle
    out.append(("dropped piece", bad))
    bad = copy.deepcopy(cell)
    bad["pieces"].append([0, "-1/8", "1/8"])  # a piece over the peak of c_0
    out.append(("piece on a peak", bad))
    bad = copy.deepcopy(cell)
    bad["extra"] = 1
    out.append(("key", bad))
    return out


@pytest.mark.parametrize("index", range(8))
def test_every_tampered_cell_is_rejected(necklace3, index):
    system, ev = necklace3
    cover, cell, leaf = _cell_and_leaf(system, ev.certificate)
    what, bad = _mutations(cell)[index]
    with pytest.raises(CertError):
        check_separated_cell(cover, bad, 0, leaf)
    assert what


def test_a_cell_on_a_larger_leaf_is_rejected(necklace3):
    system, ev = necklace3
    cover, cell, leaf = _cell_and_leaf(system, ev.certificate)
    wide = tuple((lo - 1, hi + 1) for lo, hi in leaf)  # the offsets blur: beads may meet
    with pytest.raises(CertError):
        check_separated_cell(cover, cell, 0, wide)


def test_the_tree_and_the_envelope_are_checked(necklace3):
    system, ev = necklace3
    cert = ev.certificate
    tree = list(cert["tree"])
    tree[tree.index("c:0")] = "o:0"  # a leaf inside the free space claimed outside it
    assert kernel(system, dict(cert, tree=tree)).status == "REJECTED"
    assert kernel(system, dict(cert, tree=cert["tree"][:-1])).status == "REJECTED"
    assert kernel(system, dict(cert, form="direction")).status == "REJECTED"
    singular = [[1, 0, 0], [1, 0, 0], [1, 0, 1]]
    assert kernel(system, dict(cert, transform=singular)).status == "REJECTED"
    small = dict(cert, domain={"lo": cert["domain"]["lo"], "hi": ["6", "6", "6"]})
    assert kernel(system, small).status == "REJECTED"  # the root must hold a whole turn per side


# -- dim S = 2: the vertical refutation (gimbal lock) and the probe Gramian ----------------------

ROOM3D = ROOT / "systems" / "failing" / "room3d.toml"


@pytest.fixture(scope="module")
def room3d():
    return _searched(ROOM3D)


def test_yaw_pitch_heading_is_refuted_where_dphi_is_vertical(room3d):
    system, ev = room3d
    cert = _accepted(room3d, "REFUTED")
    assert cert["reason"] == "vertical" and cert["vertical"] == 2 and system.steer_coords[cert["yaw"]] == "yaw"
    assert ev.witness is not None and ev.witness.kind == "vertical_gradient"


def _vertical_mutations(cert):
    wide = {"lo": [str(Fraction(x) - 1) for x in cert["box"]["lo"]], "hi": [str(Fraction(x) + 1) for x in cert["box"]["hi"]]}
    zero_y = [["0", "0"], ["0", "0"]]
    return [
        dict(cert, yaw=1),  # c_z = sin(pitch) depends on the pitch
        dict(cert, vertical=0),  # c_x depends on the yaw
        dict(cert, height=str(Fraction(cert["height"]) + Fraction(1, 4))),  # no zero of (N_x, N_y) in the box there
        dict(cert, box=wide),  # K leaves a box this wide
        dict(cert, Y=zero_y),  # K = m + (X - m) is not inside the interior
        dict(cert, m=[str(Fraction(x) + 1) for x in cert["m"]]),  # m outside the box
        dict(cert, height="100"),  # outside B
    ]


@pytest.mark.parametrize("index", range(7))
def test_every_tampered_vertical_refutation_is_rejected(room3d, index):
    system, ev = room3d
    bad = _vertical_mutations(ev.certificate)[index]
    assert kernel(system, bad, "REFUTED").status == "REJECTED"


def test_the_vertical_refutation_needs_c_v_free_of_the_angle(room3d, tmp_path):
    system, ev = room3d
    text = ROOM3D.read_text().replace('"sin(pitch)"]', '"sin(pitch) + 0.1 * sin(yaw)"]')
    spec = tmp_path / "room3d.toml"
    spec.write_text(text)
    other = load_system(spec)
    assert kernel(other, ev.certificate, "REFUTED").status == "REJECTED"


def test_complete_with_two_steering_coordinates_and_its_tampering(room3d):
    system, _ = room3d
    ev = contact.search_complete(system)
    assert ev.claim == "PROVED", ev.reason
    cert = ev.certificate
    assert all(isinstance(p["s"], list) and len(p["s"]) == 2 for p in cert["probes"])
    ok = check_certificate(certificates.envelope(system, "contact.complete", "PROVED", "interval", cert, ROOT),
                           ROOM3D.read_bytes())
    assert ok.status == "ACCEPTED", ok.reason

    def status(evidence):
        env = certificates.envelope(system, "contact.complete", "PROVED", "interval", evidence, ROOT)
        return check_certificate(env, ROOM3D.read_bytes()).status

    assert status(dict(cert, probes=cert["probes"][:1])) == "REJECTED"  # one heading spans one direction
    assert status(dict(cert, probes=[{"s": "0"}] + cert["probes"][1:])) == "REJECTED"  # a point of S needs 2 angles
    flat = [{"s": [p["s"][0], "0"]} for p in cert["probes"]]  # pitch 0 only: c_z = 0 at every probe
    assert status(dict(cert, probes=flat)) == "REJECTED"


def test_complete_on_the_necklace_uses_the_difference_coordinates():
    system = load_system(NECKLACE3)
    ev = contact.search_complete(system)
    assert ev.claim == "PROVED", ev.reason
    cert = ev.certificate
    assert cert["transform"] == [[1, 0, 0], [1, 1, 0], [1, 0, 1]] and cert["probes"][0] == {"branch": 0}

    def status(evidence):
        env = certificates.envelope(system, "contact.complete", "PROVED", "interval", evidence, ROOT)
        return check_certificate(env, NECKLACE3.read_bytes()).status

    assert status(cert) == "ACCEPTED"
    assert status(dict(cert, transform=[[2, 0, 0], [1, 1, 0], [1, 0, 1]])) == "REJECTED"  # det 2: half the torus
    assert status(dict(cert, transform=None)) == "REJECTED"
    assert status({k: v for k, v in cert.items() if k != "transform"}) == "REJECTED"  # the y tree read as b
    tree = list(cert["tree"])
    tree[tree.index("p")] = "o:0"
    assert status(dict(cert, tree=tree)) == "REJECTED"


def test_a_flat_gripper_on_the_three_bead_necklace_is_refuted(tmp_path):
    """xi = bump((x / eps)^2) is flat at 0: the maximiser at a bead has D_r^2 pi = 0 (held out of the design)."""
    spec = tmp_path / "necklace3_flat.toml"
    spec.write_text(NECKLACE3.read_text().replace('xi = "bump(x / eps)"', 'xi = "bump((x / eps)^2)"'))
    system = load_system(spec)
    ev = contact.search_smooth_cover(system)
    assert ev.claim == "REFUTED" and ev.certificate["reason"] == "flat" and ev.certificate["order"] == 4
    assert kernel(system, ev.certificate, "REFUTED").status == "ACCEPTED"
