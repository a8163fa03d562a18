"""Follow the workflow of docs/ci.md on a scratch project, as a project that uses certify would.

Usage: python .ci/recipe.py docs/ci.md SCRATCH_DIR

SCRATCH_DIR holds systems/*.toml (and systems/failing/*.toml); this script makes it a git
repository with the certificates that `certify run` writes committed, then runs every
`run:` line of the workflow's YAML after the install step, in order, as GitHub's bash
does (-e -o pipefail).  It must pass there, and it must fail at the step that says so
on three broken copies: a tampered certificate, an edited spec, a certificate missing
from the commit.  Exit 0 when all four behave.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def steps(doc: Path) -> list[tuple[str, str]]:
    """(name, command) of every single-line `run:` step after the install step of the YAML block."""
    text = doc.read_text()
    block = re.search(r"```yaml\n(.*?)```", text, re.S).group(1)
    out, name = [], ""
    for line in block.splitlines():
        m = re.match(r"\s+- name: (.*)", line)
        if m:
            name = m.group(1)
        m = re.match(r"\s+run: (.*)", line)
        if m and "pip install" not in m.group(1):
            out.append((name, m.group(1)))
    if len(out) < 4:
        raise SystemExit(f"{doc}: expected the workflow's run: steps, found {out}")
    return out


def sh(command: str, cwd: Path, env: dict) -> int:
    return subprocess.run(["bash", "-e", "-o", "pipefail", "-c", command], cwd=cwd, env=env).returncode


def git(cwd: Path, *args: str) -> None:
    subprocess.run(["git", "-c", "user.name=ci", "-c", "user.email=ci@example.invalid", *args], cwd=cwd,
                   check=True, stdout=subprocess.DEVNULL)


def follow(project: Path, recipe: list[tuple[str, str]], env: dict) -> str | None:
    """Run the steps in order; the name of the first one that fails, or None."""
    for name, command in recipe:
        print(f"--- {project.name}: {name}: {command}", flush=True)
        if sh(command, project, env) != 0:
            return name
    return None


def main() -> int:
    doc, scratch = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
    recipe = steps(doc)
    names = [n for n, _ in recipe]
    check_step = next(n for n, c in recipe if c.startswith("certify check"))
    diff_step = next(n for n, c in recipe if "git diff --exit-code" in c)
    runner_temp = Path(tempfile.mkdtemp())
    env = dict(os.environ, RUNNER_TEMP=str(runner_temp))
    (scratch / ".gitignore").write_text("reports/\n")
    git(scratch, "init", "-q")
    if sh("certify run systems/*.toml > /dev/null", scratch, env) != 0:
        print("the scratch project's specs do not certify")
        return 1
    git(scratch, "add", "-A")
    git(scratch, "commit", "-q", "-m", "specs and their certificates")

    def copy(tag: str) -> Path:
        dest = scratch.parent / f"{scratch.name}-{tag}"
        shutil.copytree(scratch, dest)
        return dest

    tampered, edited, missing = copy("tampered"), copy("edited"), copy("missing")
    cert = sorted((tampered / "proofs").glob("*/navigation.boundary.json"))[0]
    cert.write_text(re.sub(r'"tree":\[(\d)', lambda m: '"tree":[' + str(1 - int(m.group(1))), cert.read_text(), 1))
    git(tampered, "commit", "-qam", "a certificate edited by hand")
    spec = sorted((edited / "systems").glob("*.toml"))[0]
    spec.write_text(spec.read_text() + "# a comment\n")
    git(edited, "commit", "-qam", "a spec edited, certificates not re-made")
    gone = sorted((missing / "proofs").glob("*/*.json"))[0]
    git(missing, "rm", "-q", str(gone.relative_to(missing)))
    git(missing, "commit", "-qm", "a certificate left out")

    want = {scratch: None, tampered: check_step, edited: check_step, missing: diff_step}
    ok = True
    for project, expected in want.items():
        got = follow(project, recipe, env)
        verdict = "as expected" if got == expected else "WRONG"
        print(f"=== {project.name}: first failing step {got!r}, want {expected!r}: {verdict}", flush=True)
        ok &= got == expected
    print(f"steps followed: {names}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
