"""Tampered certificates: every mutation that changes a certificate's meaning must be REJECTED or STALE.

For every certificate (tests/conformance/fixtures/proofs/ and, once they exist, proofs/**)
the harness applies 200 seeded random mutations.  Each mutation is classified before the
kernel sees it: STALE (the hash), REJECT (structurally wrong, or shown false by the
independent float oracle in fixtures/oracle.py), or left out (the oracle cannot show it
false: it may be a valid certificate of the same claim).  Left-out mutations are counted
and must stay a minority, so the harness cannot pass by classifying nothing.
"""

from __future__ import annotations

import copy
import json
import math
import random
import re
import sys
import tomllib
from fractions import Fraction
from pathlib import Path

import pytest

from certify.kernel import CHECKERS, canonical_bytes, check_certificate

FIXTURES = Path(__file__).resolve().parent / "fixtures"
REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(FIXTURES))
from oracle import EvidenceOracle, box_of, rebuild  # noqa: E402

MUTATIONS = 200  # classified mutations per certificate kind (the slow tests)
QUICK_MUTATIONS = 60  # per kind in the default suite (each one a full kernel re-check); the full count is slow
FLOOR = 6  # classified mutations of every certificate, however large
EMPTY_EVIDENCE = {"structure.decoupled_obstacles", "inputs.decoupled", "inputs.full_steering_range",
                  "navigation.destination"}
# one re-check of a closed-loop certificate takes tens of seconds: tests/conformance/test_progress.py tampers with
# a small one in targeted ways (r raised, L lowered, a leaf dropped, ...) instead of the random harness
SEPARATE = ("automaton.progress",)
RATIONAL = re.compile(r"-?(0|[1-9][0-9]*)(/[1-9][0-9]*)?")


def _scalar_steering(spec: Path) -> bool:
    """True unless the spec declares two or more steering coordinates."""
    try:
        doc = tomllib.loads(spec.read_text())
    except (OSError, ValueError):
        return True  # the test itself reports a spec it cannot read
    coords = doc.get("steering", {}).get("coords", [])
    return not (isinstance(coords, list) and len(coords) >= 2)


def _certificates():
    found = []
    for root in (FIXTURES, REPO):
        for path in sorted((root / "proofs").glob("*/*.json")):
            try:
                cert = json.loads(path.read_bytes())
            except ValueError:
                cert = {}
            spec_path = cert.get("spec_path")
            separated = isinstance(cert.get("evidence"), dict) and cert["evidence"].get("form") == "separated"
            if (isinstance(spec_path, str) and not path.name.startswith(SEPARATE) and not separated
                    and _scalar_steering(root / spec_path)):
                # ad hoc sums-of-squares claims have no spec to mutate against; the evidence oracle models one
                # steering coordinate (a scalar u1) and the branch form of the cover: the dim S >= 2 certificates
                # (systems/geared_unicycle.toml, the cover_n form) are tampered in tests/unit/test_contact_cover_n.py,
                # the separated cover (necklace3) in tests/unit/test_contact_separated.py
                found.append((root, path))
    return found


CERTS = _certificates()


def _load(root, path):
    cert = json.loads(path.read_bytes())
    return cert, (root / cert["spec_path"]).read_bytes()


def _known_good():
    good = {}
    for root, path in CERTS:
        cert, spec = _load(root, path)
        if check_certificate(cert, spec).status == "ACCEPTED":
            good.setdefault(cert["spec_sha256"], set()).add(canonical_bytes(cert))
    return good


KNOWN_GOOD = _known_good() if CERTS else {}


def _rational_paths(obj, path=()):
    if isinstance(obj, str) and RATIONAL.fullmatch(obj):
        yield path
    elif isinstance(obj, dict):
        for key in sorted(obj):
            yield from _rational_paths(obj[key], path + (key,))
    elif isinstance(obj, list):
        for i, item in enumerate(obj):
            yield from _rational_paths(item, path + (i,))


def _get(obj, path):
    for key in path:
        obj = obj[key]
    return obj


def _set(obj, path, value):
    for key in path[:-1]:
        obj = obj[key]
    obj[path[-1]] = value


def _changed(rng, v: Fraction) -> Fraction:
    k = rng.randint(1, 40)
    options = [v + 1, v - 1, -v, 2 * v, v / 2, v + Fraction(1, 2**k), v - Fraction(1, 2**k),
               v * (1 + Fraction(1, 2**k)), v + Fraction(rng.randint(1, 9), 10)]
    options = [o for o in options if o != v]
    return rng.choice(options)


class Harness:
    def __init__(self, cert, spec_bytes):
        self.cert, self.spec_bytes = cert, spec_bytes
        self.oracle = EvidenceOracle(spec_bytes)
        self.doc = self.oracle.doc
        ev, ob = cert["evidence"], cert["obligation"]
        self.navigation = ob.startswith("navigation.") and "tree" in ev
        self.root, self.leaves, self.zero_boxes = None, [], []
        if self.navigation or (ob == "contact.complete" and ev["domain"] is not None) or (
                ob == "contact.smooth_cover" and cert["verdict"] == "PROVED"):
            self.root = box_of(ev["domain"])
        elif ob == "brockett.obstruction":
            self.root = self.oracle.brockett_root(ev)
        if self.root is not None:
            self.leaves = rebuild(ev["tree"], self.root) or []
            self.zero_boxes = [box_of(z["box"]) for z in ev.get("zeros", [])]

    # classification helpers ------------------------------------------------
    def known(self, mutated) -> bool:
        return canonical_bytes(mutated) in KNOWN_GOOD.get(mutated.get("spec_sha256"), set())

    def covers(self, root) -> bool:
        body = self.doc["body"]
        if "sphere_world" in body:
            w = body["sphere_world"]
            reach = Fraction(str(w["workspace"]["radius"])) - Fraction(str(w.get("robot_radius", 0)))
            return all(lo <= Fraction(str(c)) - reach and Fraction(str(c)) + reach <= hi
                       for (lo, hi), c in zip(root, w["workspace"]["center"]))
        if body["space"] == "torus":
            return all(hi - lo > 2 * math.pi + 1e-9 for lo, hi in root)
        return all(lo <= Fraction(str(b[0])) and Fraction(str(b[1])) <= hi for (lo, hi), b in zip(root, body["bounds"]))

    def leaves_false(self, ev) -> bool:
        """Rebuild the tree of a mutated evidence and look for a leaf the oracle falsifies."""
        root = box_of(ev["domain"])
        if ev["tree"] == [] and ev.get("reason") == "spurious_minimum":
            return False
        if not self.covers(root):
            return True
        rebuilt = rebuild(ev["tree"], root)
        if rebuilt is None:
            return True
        zero_boxes = [box_of(z["box"]) for z in ev.get("zeros", [])]
        return any(self.oracle.tag_false(b, t, zero_boxes) for b, t in rebuilt)

    def zero_false(self, ev, q) -> bool:
        z = ev["zeros"][q]
        b = box_of(z["box"])
        if any(lo > hi for lo, hi in b):
            return True
        if not all(lo <= Fraction(v) <= hi for (lo, hi), v in zip(b, z["m"])):
            return True
        if self.oracle.krawczyk_exits(z):
            return True
        return any(self.oracle.tag_false(lb, t, [box_of(zz["box"]) for zz in ev["zeros"]])
                   for lb, t in (rebuild(ev["tree"], box_of(ev["domain"])) or []) if t == f"z:{q}")

    # mutators: each returns (mutated, expectation) with expectation STALE | REJECT | None ------------
    def m_hash(self, rng, c):
        h = c["spec_sha256"]
        i = rng.randrange(len(h))
        c["spec_sha256"] = h[:i] + ("0" if h[i] != "0" else "1") + h[i + 1:]
        return c, "STALE"

    def m_envelope(self, rng, c):
        key = rng.choice(["format", "system", "method", "verdict", "obligation", "drop", "add"])
        if key == "format":
            c["format"] = rng.choice([0, 2, "1", True, 1.0])
        elif key == "system":
            c["system"] = c["system"] + rng.choice(["x", "-2", "_"])
        elif key == "method":
            c["method"] = rng.choice([m for m in ("interval", "exact", "sos", "float") if m != c["method"]])
        elif key == "verdict":
            c["verdict"] = rng.choice([v for v in ("PROVED", "REFUTED", "UNKNOWN", "proved") if v != c["verdict"]])
        elif key == "obligation":
            c["obligation"] = rng.choice([o for o in list(CHECKERS) + ["contact.complete"] if o != c["obligation"]])
            if c["evidence"] == {} and c["obligation"] in EMPTY_EVIDENCE:
                # "PROVED with {}" of another exactly decided obligation may be a true claim
                return c, None
        elif key == "drop":
            del c[rng.choice(sorted(k for k in c if k != "spec_sha256"))]
        else:
            c["comment"] = "trust me"
        return c, (None if self.known(c) else "REJECT")

    def m_evidence_keys(self, rng, c):
        ev = c["evidence"]
        if ev and rng.random() < 0.5:
            del ev[rng.choice(sorted(ev))]
        else:
            ev[rng.choice(["extra", "note", "margin"])] = rng.choice(["1", 0, [], {}])
        return c, (None if self.known(c) else "REJECT")

    def m_respell(self, rng, c):
        paths = list(_rational_paths(c["evidence"]))
        if not paths:
            return None
        path = rng.choice(paths)
        v = Fraction(_get(c["evidence"], path))
        spelled = rng.choice([f"{2 * v.numerator}/{2 * v.denominator}", f"+{v}", f" {v}", f"{v.numerator}/{v.denominator}"
                              if v.denominator == 1 else f"0{v}", f"{float(v)!r}"])
        if spelled == str(v):
            spelled = f"{v}/1"
        _set(c["evidence"], path, spelled)
        return c, "REJECT"

    def m_json_number(self, rng, c):
        paths = list(_rational_paths(c["evidence"]))
        if not paths:
            return None
        path = rng.choice(paths)
        _set(c["evidence"], path, float(Fraction(_get(c["evidence"], path))))
        return c, "REJECT"

    def m_number(self, rng, c):
        paths = list(_rational_paths(c["evidence"]))
        if not paths:
            return None
        path = rng.choice(paths)
        _set(c["evidence"], path, str(_changed(rng, Fraction(_get(c["evidence"], path)))))
        return c, self.classify_number(c, path)

    def classify_number(self, c, path):
        ev, ob = c["evidence"], c["obligation"]
        if self.navigation:
            if path[0] == "domain":
                return "REJECT" if self.leaves_false(ev) else None
            return "REJECT" if self.zero_false(ev, path[1]) else None
        o = self.oracle
        if ob == "contact.complete":
            return "REJECT" if o.complete_false(ev) else None
        if ob == "contact.smooth_cover":
            return "REJECT" if o.cover_false(ev, path[1] if path[0] == "cells" else None) else None
        if ob == "brockett.obstruction":
            return "REJECT" if o.brockett_false(ev) else None
        if c["method"] == "sos":
            return "REJECT" if o.sos_plan_false(ev, ob) else None
        if ob == "inputs.decoupled":
            u1 = float(Fraction(ev["u1"]))
            return "REJECT" if not o.U[1][0] <= u1 <= o.U[1][1] or abs(o.delta_at(0.0, u1)) < 1e-12 else None
        if ob == "inputs.full_steering_range":
            return "REJECT"
        if ob == "inputs.full_driving_range" and c["verdict"] == "PROVED":
            floor = float(Fraction(ev["floor"]))
            up, um = [float(Fraction(v)) for v in ev["u_plus"]], [float(Fraction(v)) for v in ev["u_minus"]]
            inside = all(lo <= u <= hi for u, (lo, hi) in zip(up + um, o.U + o.U))
            if not inside or floor <= 0 or o.delta_at(*up) < floor - 1e-9 or o.delta_at(*um) > -floor + 1e-9:
                return "REJECT"
            return None
        if ob == "inputs.full_driving_range":
            bound = float(Fraction(ev["bound"]))
            grid = [o.delta_at(a, b) for a in _lin(o.U[0]) for b in _lin(o.U[1])]
            if ev["side"] == "-":
                return "REJECT" if bound < 0 or min(grid) < bound - 1e-9 else None
            return "REJECT" if bound > 0 or max(grid) > bound + 1e-9 else None
        return None

    def m_tree_structure(self, rng, c):
        tree = c["evidence"].get("tree") if self.root is not None else None
        if not tree:
            return None
        i = rng.randrange(len(tree))
        how = rng.choice(["drop", "dup", "insert", "bad_coord", "bad_tag", "type"])
        if how == "drop":
            del tree[i]
        elif how == "dup":
            tree.insert(i, tree[i])
        elif how == "insert":
            tree.insert(i, rng.choice(["x:0", "o:0", "n", 0, 1]))
        elif how == "bad_coord":
            splits = [j for j, t in enumerate(tree) if type(t) is int]
            if not splits:
                return None
            tree[rng.choice(splits)] = rng.choice([len(self.root), -1, True, 1.0, "0"])
        elif how == "bad_tag":
            leaves = [j for j, t in enumerate(tree) if type(t) is str]
            tree[rng.choice(leaves)] = rng.choice(["q:1", "x:01", "x:-1", "x:99", "o:99", "z:99", "", "X:0", "x", "n:0",
                                                   "x: 0", "b:99"])
        else:
            tree[i] = [tree[i]]
        return c, "REJECT"

    def m_tag(self, rng, c):
        if not self.leaves or c["obligation"] == "brockett.obstruction":
            return None
        tree = c["evidence"]["tree"]
        positions = [j for j, t in enumerate(tree) if type(t) is str]
        j = rng.choice(positions)
        k = positions.index(j)
        leaf_box, old = self.leaves[k]
        n, m, z = len(self.root), self.oracle.m, len(self.zero_boxes)
        if not self.navigation:
            cells = len(c["evidence"].get("cells", []))
            tags = [f"o:{i}" for i in range(m)] + (["p"] if c["obligation"] == "contact.complete" else
                                                   [f"c:{rng.randrange(cells)}"])
            tree[j] = rng.choice([t for t in tags if t != old])
            return c, self.classify_tree(c)
        if c["obligation"] == "navigation.boundary":
            tags = [f"o:{i}" for i in range(m)] + [f"b:{i}" for i in range(n)] + ["n"]
        else:
            tags = [f"o:{i}" for i in range(m)] + [f"x:{i}" for i in range(n)] + [f"z:{i}" for i in range(z)]
        tags = [t for t in tags if t != old]
        tree[j] = rng.choice(tags)
        return c, ("REJECT" if self.oracle.tag_false(leaf_box, tree[j], self.zero_boxes) else None)

    def m_split(self, rng, c):
        if self.root is None or len(self.root) < 2:
            return None
        tree = c["evidence"]["tree"]
        splits = [j for j, t in enumerate(tree) if type(t) is int]
        if not splits:
            return None
        j = rng.choice(splits)
        tree[j] = rng.choice([d for d in range(len(self.root)) if d != tree[j]])
        return c, self.classify_tree(c)

    def classify_tree(self, c):
        ev, ob = c["evidence"], c["obligation"]
        if self.navigation:
            return "REJECT" if self.leaves_false(ev) else None
        if ob == "contact.complete":
            return "REJECT" if self.oracle.complete_false(ev) else None
        return "REJECT" if self.oracle.cover_false(ev) else None

    def m_zeros(self, rng, c):
        zeros = c["evidence"].get("zeros") if self.navigation else None
        if not zeros:
            return None
        q = rng.randrange(len(zeros))
        how = rng.choice(["index", "drop", "dup", "m_out", "Y", "box", "chi", "reason"])
        if how == "index":
            zeros[q]["index"] = rng.choice([i for i in range(len(self.root) + 2) if i != zeros[q]["index"]] + [-1, True])
            return c, "REJECT"
        if how == "drop":
            del zeros[q]
            proved = c["verdict"] == "PROVED" or not zeros
            referenced = any(t == f"z:{q}" for _, t in self.leaves)
            return c, ("REJECT" if proved or referenced else None)
        if how == "dup":
            zeros.insert(q, copy.deepcopy(zeros[q]))
            return c, "REJECT"
        if how == "m_out":
            i = rng.randrange(len(self.root))
            hi = Fraction(zeros[q]["box"]["hi"][i])
            zeros[q]["m"][i] = str(hi + Fraction(1, 2 ** rng.randint(1, 30)))
            return c, "REJECT"
        if how == "Y":
            y = zeros[q]["Y"]
            pick = rng.choice(["zero", "negate", "scale", "entry"])
            for _a, row in enumerate(y):
                for b, v in enumerate(row):
                    f = Fraction(v)
                    if pick == "zero":
                        row[b] = "0"
                    elif pick == "negate":
                        row[b] = str(-f)
                    elif pick == "scale":
                        row[b] = str(f * 1000)
            if pick == "entry":
                a, b = rng.randrange(len(y)), rng.randrange(len(y))
                y[a][b] = str(_changed(rng, Fraction(y[a][b])))
            if y == self.cert["evidence"]["zeros"][q]["Y"]:
                return None
            return c, ("REJECT" if self.zero_false(c["evidence"], q) else None)
        if how == "box":
            i = rng.randrange(len(self.root))
            lo, hi = Fraction(zeros[q]["box"]["lo"][i]), Fraction(zeros[q]["box"]["hi"][i])
            w = hi - lo
            shift = rng.choice([w, -w, w / 2, -w / 2, w * 3])
            zeros[q]["box"]["lo"][i], zeros[q]["box"]["hi"][i] = str(lo + shift), str(hi + shift)
            return c, ("REJECT" if self.zero_false(c["evidence"], q) else None)
        if how == "chi":
            ev = c["evidence"]
            ev["euler_characteristic"] = rng.choice([v for v in (None, -1, 0, 1, 2, 3, "0") if v != ev["euler_characteristic"]])
            return c, "REJECT"
        ev = c["evidence"]
        ev["reason"] = rng.choice([r for r in ("spurious_minimum", "count", "other") if r != ev.get("reason")])
        return c, (None if self.known(c) else "REJECT")

    def m_exact(self, rng, c):
        ob, ev = c["obligation"], c["evidence"]
        if ob == "structure.decoupled_obstacles" and ev:
            if rng.random() < 0.5:
                ev["coordinate"] = rng.choice(self.doc["body"]["coords"] + ["q", ""])
                return c, "REJECT"
            entries = ["gamma"] + [f"obstacles[{j}]" for j in range(self.oracle.m)] + ["obstacles[99]", "obstacles[01]"]
            ev["entry"] = rng.choice([e for e in entries if e != ev["entry"]])
            return c, ("REJECT" if not self._mentions(ev["entry"], ev["coordinate"]) else None)
        if ob == "navigation.destination" and ev:
            ev["entry"] = rng.choice([j for j in (-1, 1, 2, 99, True, "0") if j != ev["entry"]])
            return c, "REJECT"
        if ob == "inputs.full_driving_range" and "side" in ev:
            ev["side"] = "+" if ev["side"] == "-" else "-"
            return c, self.classify_number(c, ("bound",))
        if "pieces" in ev and ob.startswith("plan.drive") and (ob.endswith("realizes") or rng.random() < 0.5):
            ev["pieces"] = rng.choice([0, -1, 4097, True, "4", 1.5, None, [ev["pieces"]]])
            return c, "REJECT"
        if ob == "plan.drive.decrease":
            ev["projection"] = rng.choice([p for p in ("log", "phi", "pi", "", None) if p != ev["projection"]])
            return c, "REJECT"
        if "plan" in ev:
            ev["plan"] = rng.choice([p for p in ("steer", "done", "drive", "", None) if p != ev["plan"]])
            return c, "REJECT"
        if ob == "contact.complete":
            probes = ev["probes"]
            i = rng.randrange(len(probes))
            how = rng.choice(["drop", "branch", "both", "empty"])
            if how == "drop" and len(probes) > 1:
                del probes[i]
                return c, ("REJECT" if self.oracle.complete_false(ev) else None)
            if how == "branch":
                probes[i] = {"branch": rng.choice([-1, len(self.oracle.branches), True, "0"])}
            elif how == "both":
                probes[i] = {"branch": 0, "s": "0"}
            else:
                ev["probes"] = []
            return c, "REJECT"
        if ob == "contact.smooth_cover" and "cells" in ev:
            q = rng.randrange(len(ev["cells"]))
            cell = ev["cells"][q]
            how = rng.choice(["parts", "anchor", "primary", "drop"])
            if how == "parts":
                rng.choice(cell["branches"])[5] = rng.choice([0, 65, True, "4", -1])
                return c, "REJECT"
            if how == "drop":
                which = rng.choice([w for w in ("branches", "pieces") if cell[w]])
                del cell[which][rng.randrange(len(cell[which]))]
            elif how == "anchor":
                rng.choice(cell["branches"] + cell["pieces"])[0] = rng.randrange(len(ev["anchors"]) + 1)
            else:
                cell["primary"] = rng.randrange(len(ev["anchors"]) + 1)
            return c, ("REJECT" if self.oracle.cover_false(ev, q) else None)
        return None

    def _mentions(self, entry, coordinate) -> bool:
        body = self.doc["body"]
        if entry == "gamma":
            text = self.doc["navigation"].get("gamma", "")
        else:
            j = int(entry[len("obstacles["):-1]) if re.fullmatch(r"obstacles\[(0|[1-9][0-9]*)\]", entry) else 99
            texts = body.get("obstacles", [])
            text = texts[j] if j < len(texts) else ""
        return re.search(rf"\b{re.escape(coordinate)}\b", text) is not None

    MUTATORS = ("m_hash", "m_envelope", "m_evidence_keys", "m_respell", "m_json_number", "m_number", "m_number",
                "m_tree_structure", "m_tag", "m_tag", "m_split", "m_zeros", "m_zeros", "m_exact")


def _lin(bounds, count: int = 9):
    lo, hi = bounds
    return [lo + (hi - lo) * i / (count - 1) for i in range(count)]


def run_harness(cert, spec_bytes, seed: str, mutations: int = MUTATIONS):
    """(classified, excluded, failures): seeded mutations of one certificate until `mutations` are classified."""
    harness = Harness(cert, spec_bytes)
    rng = random.Random(seed)
    classified = excluded = 0
    failures = []
    while classified < mutations and excluded < 4 * mutations:
        name = rng.choice(Harness.MUTATORS)
        made = getattr(harness, name)(rng, copy.deepcopy(cert))
        if made is None:
            continue
        mutated, expect = made
        if mutated == cert:
            continue
        if expect is None:
            excluded += 1
            continue
        classified += 1
        verdict = check_certificate(mutated, spec_bytes)
        ok = verdict.status == "STALE" if expect == "STALE" else verdict.status in ("REJECTED", "STALE")
        if not ok:
            failures.append((name, verdict.status, verdict.reason, json.dumps(mutated["evidence"])[:300]))
    return classified, excluded, failures


def _kind(root, path) -> str:
    cert = json.loads(path.read_bytes())
    return f"{cert['obligation']}:{cert['verdict']}:{cert['method']}"


KINDS: dict[str, list] = {}
for _root, _path in CERTS:
    KINDS.setdefault(_kind(_root, _path), []).append((_root, _path))


def shares(sizes: list[int], total: int = MUTATIONS, floor: int = FLOOR) -> list[int]:
    """Classified mutations per certificate: `floor` each, the rest of `total` on the smallest certificate.

    A mutation of a large certificate may cost a full re-check, so the smallest certificate of a kind carries
    most of its mutations (every certificate's full share runs in the slow test below).
    """
    out = [floor] * len(sizes)
    out[sizes.index(min(sizes))] = max(floor, total - floor * (len(sizes) - 1))
    return out


def _tamper_kind(kind, total, floor, smallest_only=False):
    accepted = []
    targets = KINDS[kind]
    if smallest_only:  # one re-check of a large certificate takes seconds: the slow tests cover them all
        targets = [min(targets, key=lambda rp: (rp[1].stat().st_size, str(rp[1])))]
    for root, path in targets:
        cert, spec_bytes = _load(root, path)
        first = check_certificate(cert, spec_bytes)
        if root == REPO and first.status != "ACCEPTED":
            continue  # a stale or rejected proofs/ file is the pipeline's business, not a tamper target
        assert first.status == "ACCEPTED", f"{path}: {first.reason}"
        accepted.append((path, cert, spec_bytes))
    assert accepted, f"no accepted certificate of kind {kind}"
    classified_total = 0
    for (path, cert, spec_bytes), share in zip(accepted, shares([len(canonical_bytes(c)) for _, c, _ in accepted],
                                                                total, floor)):
        classified, excluded, failures = run_harness(cert, spec_bytes, f"{path.parent.name}/{path.name}", share)
        assert not failures, (str(path), failures[:5])
        assert classified >= share, f"{path}: only {classified} of {share} mutations could be classified"
        assert excluded <= 2 * classified, f"{path}: {excluded} mutations left out, {classified} classified"
        classified_total += classified
    assert classified_total >= total


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_tampered_certificates_are_refused(kind):
    """At least QUICK_MUTATIONS classified mutations of the smallest certificate of each kind."""
    _tamper_kind(kind, QUICK_MUTATIONS, FLOOR, smallest_only=True)


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_tampered_certificates_are_refused_at_the_full_count(kind):
    """At least MUTATIONS classified mutations per certificate kind, shared among its certificates."""
    _tamper_kind(kind, MUTATIONS, FLOOR)


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(KINDS))
def test_every_certificate_takes_its_full_share_of_mutations(kind):
    _tamper_kind(kind, MUTATIONS * len(KINDS[kind]), MUTATIONS)


def test_the_harness_catches_a_kernel_that_skips_leaf_checks(monkeypatch):
    """A kernel that believed every leaf tag would accept tampered trees; the harness must notice."""
    from certify.kernel import navigation

    monkeypatch.setattr(navigation, "check_leaves", lambda field, spec, zeros, tree, root, allowed: len(tree))
    cert, spec_bytes = _load(FIXTURES, FIXTURES / "proofs/disk1/navigation.morse.json")
    _, _, failures = run_harness(cert, spec_bytes, "broken-kernel", 120)
    assert failures and all(f[1] == "ACCEPTED" for f in failures)


@pytest.mark.parametrize("obligation,target", [("contact.smooth_cover", "_check_cell"), ("contact.complete", "_definite")])
def test_the_harness_catches_a_kernel_that_skips_contact_checks(monkeypatch, obligation, target):
    """A kernel that believed every cover cell (or every probe Gramian) would accept shifted numbers."""
    from certify.kernel import complete, contact

    monkeypatch.setattr(contact if obligation == "contact.smooth_cover" else complete, target, (lambda *args: True))
    root, path = next((r, p) for r, p in CERTS if p.stem == obligation)
    cert, spec_bytes = _load(root, path)
    _, _, failures = run_harness(cert, spec_bytes, "broken-kernel", 60)
    assert failures and all(f[1] == "ACCEPTED" for f in failures)


def test_the_harness_catches_a_sos_kernel_that_skips_the_identity(monkeypatch):
    from certify.kernel import sos

    monkeypatch.setattr(sos, "certified_sum", lambda *args: sos.plan_claim(1, Fraction(args[0]["margin"])))
    cert, spec_bytes = _load(FIXTURES, FIXTURES / "proofs/disk1/plan.steer.decrease.json")
    _, _, failures = run_harness(cert, spec_bytes, "broken-kernel", 60)
    assert failures and all(f[1] == "ACCEPTED" for f in failures)
