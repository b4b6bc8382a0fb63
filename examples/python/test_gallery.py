"""The gallery's claims, checked: every committed controller document is valid, scores the
K_total its README row says, and is clean under the audit; every design script still produces
a valid controller.

    pytest examples/python                  # everything
    pytest examples/python -m "not slow"    # the committed documents only
"""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

import gallery as g

# Every design script writes the document of its name: the committed results.
# An interrupted search's checkpoint (`*.partial.json`) is not a design.
DESIGNS = sorted(p.stem for p in g.HERE.glob("*.json") if not p.name.endswith(".partial.json"))
# The shortest run of each script that still does the whole design: a search's first
# generation (12 candidates) exercises every step of it.
SHORT_ARGUMENTS = {"tuned": ["--budget", "12"], "best": ["--budget", "12"], "windup": ["--budget", "12"]}


def readme_k_total() -> dict[str, float]:
    """K_total per document from the README's table (`| pid_notch.json | 165.336… |`)."""
    table = {}
    for line in (g.HERE / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) > 1 and re.fullmatch(r"`?[a-z_]+\.json`?", cells[0]):
            table[cells[0].strip("`")] = float(cells[1])
    return table


def test_the_readme_has_a_row_for_every_design_and_a_script_for_every_row():
    assert sorted(readme_k_total()) == sorted(f"{d}.json" for d in DESIGNS)
    for design in DESIGNS:
        assert (g.HERE / f"{design}.py").is_file(), design


@pytest.mark.parametrize("design", DESIGNS)
def test_committed_document_is_valid_scores_its_readme_row_and_passes_the_audit(design):
    path = g.HERE / f"{design}.json"
    doc = json.loads(path.read_text())
    assert doc["schema"] == "armbench-controller/v1"
    result = g.armbench.judge(g.load_controller(path), noise=True, margins=False, audit=True)
    assert result.valid, [r for r in result.requirements if not g.field(r, "passed")]
    assert abs(result.k_total - readme_k_total()[path.name]) <= 1e-9
    assert result.audit is not None and not result.audit["flagged"], result.audit


@pytest.mark.slow
@pytest.mark.parametrize("design", DESIGNS)
def test_design_script_still_produces_a_valid_controller(design, tmp_path):
    out = tmp_path / f"{design}.json"
    done = subprocess.run(
        [sys.executable, str(g.HERE / f"{design}.py"), "--out", str(out), *SHORT_ARGUMENTS.get(design, [])],
        capture_output=True, text=True, cwd=g.HERE,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    result = g.armbench.judge(g.load_controller(out), noise=True, margins=False)
    assert result.valid, [r for r in result.requirements if not g.field(r, "passed")]
