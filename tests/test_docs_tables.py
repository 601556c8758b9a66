"""The docs' generated tables and numbers match the shipped artefacts and the committed
measurements, every relative link in README.md and docs/*.md resolves, and the checks
catch what they are for: an artefact changed without its table."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from pushlab.docs_tables import check, pages, render_pages
from pushlab.docs_tables.markdown import MAX_WIDTH, table
from pushlab.docs_tables.sources import CHEAP, Sources, run_measurement

ROOT = Path(__file__).resolve().parents[1]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def test_committed_docs_match_their_sources():
    assert check(ROOT) == []


@pytest.mark.parametrize("name", CHEAP)
def test_cheap_measurements_are_what_the_code_gives_now(name):
    """The model table and the LIPM bounds take a second to compute, so they are compared
    with a fresh run (a code change that moves them fails here, not silently)."""
    fresh = run_measurement(name, ROOT)
    assert fresh["output"] == Sources(ROOT).output(name)


def _copy(tmp_path: Path) -> Path:
    for rel in ("README.md", "docs", "policies", "configs"):
        src = ROOT / rel
        (shutil.copytree if src.is_dir() else shutil.copy)(src, tmp_path / rel)
    return tmp_path


def test_a_changed_artefact_makes_its_tables_and_measurements_stale(tmp_path):
    root = _copy(tmp_path)
    path = root / "policies/domains.json"
    domains = json.loads(path.read_text())
    domains["points"]["hip"][0]["max_impulse_kgms"] += 5.0
    path.write_text(json.dumps(domains, indent=1))
    stale = check(root)
    assert any("table 'domains'" in s for s in stale), stale
    assert any(s.startswith("docs/results/table1.json: measured before policies/domains.json changed")
               for s in stale), stale
    render_pages(root, write=True)  # regenerating the tables fixes those, not the measurements
    after = check(root)
    assert not any("table 'domains'" in s for s in after)
    assert any("docs/results/table1.json" in s for s in after)


def test_report_docs_check_exits_1_naming_the_stale_block_and_2_on_bad_input(tmp_path, run_cli):
    root = _copy(tmp_path)
    path = root / "policies/single-step.json"
    table = json.loads(path.read_text())
    table["samples"][0]["controls_rad"][0] += 0.1
    path.write_text(json.dumps(table))
    code, err = run_cli("report", "docs", "--check", "--root", str(root))
    assert code == 1
    assert "docs/stepping.md" in err and "'single_step_samples'" in err
    assert "docs/results/table1.json: measured before policies/single-step.json changed" in err
    assert run_cli("report", "measure", "nope")[0] == 2
    assert run_cli("report", "docs", "--root", str(tmp_path / "nowhere"))[0] == 2


def test_a_hand_edited_number_in_a_generated_block_is_stale(tmp_path):
    root = _copy(tmp_path)
    readme = root / "README.md"
    text = readme.read_text()
    start = text.index("<!-- table: table1 -->")
    body = text[start:text.index("<!-- /table -->", start)]
    edited = body.replace(f"{Sources(ROOT).output('table1')[0]['robust_max_impulse_kgms']:.2f}", "99.99", 1)
    assert edited != body
    readme.write_text(text.replace(body, edited))
    assert any(s.startswith("README.md:") and "table 'table1'" in s for s in check(root))


def test_a_measurement_with_another_command_is_stale(tmp_path):
    root = _copy(tmp_path)
    path = root / "docs/results/table1.json"
    rec = json.loads(path.read_text())
    rec["command"] = "pushlab table1 --config other.yaml --json"
    path.write_text(json.dumps(rec))
    assert any("made with `pushlab table1 --config other.yaml --json`" in s for s in check(root))


def test_generated_tables_fit_the_width_or_refuse():
    assert max(len(line) for line in table(["a", "b"], [["1", "2"]]).splitlines()) <= MAX_WIDTH
    with pytest.raises(ValueError, match="characters wide"):
        table(["x" * 60, "y" * 60], [["1", "2"]])
    for page in pages(ROOT):
        for block in re.findall(r"<!-- table: [\w.-]+ -->\n(.*?)<!-- /table -->", page.read_text(), re.S):
            assert all(len(line) <= MAX_WIDTH for line in block.splitlines() if line.startswith("|"))


def _anchors(page: Path) -> set[str]:
    """GitHub's anchors of a page's headings: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-")
            for h in re.findall(r"^#+ (.*)$", text, flags=re.M)}


def test_every_relative_link_in_the_docs_resolves():
    """Every relative link in README.md and docs/*.md names a file that exists, and a
    heading of it where it names one."""
    broken = []
    for page in pages(ROOT):
        for target in LINK.findall(page.read_text()):
            if re.match(r"[a-z]+:", target):
                continue
            rel, _, anchor = target.partition("#")
            path = page.parent / rel if rel else page
            if not path.exists() or (anchor and path.suffix == ".md" and anchor not in _anchors(path)):
                broken.append(f"{page.relative_to(ROOT)}: {target}")
    assert broken == []


def test_the_docs_point_nowhere_outside_the_repository():
    """The project's docs restate what they rely on; none cites a design file or a folder
    outside the repository."""
    outside = re.compile(r"/work/|\.\./shared|DESIGN\.md")
    texts = [*pages(ROOT), *(ROOT / "configs").rglob("*.yaml"), ROOT / "policies/ppo/CARD.md"]
    assert [str(p.relative_to(ROOT)) for p in texts if outside.search(p.read_text())] == []


def test_every_module_path_the_reference_pages_name_exists():
    """A file path (``pushlab/x/y.py``) or a dotted name (``pushlab.x.y.NAME``, ``x`` a
    subpackage or module of pushlab; ``pushlab.outcome`` is an MCAP metadata name) in the
    README and the reference pages names something that exists (the lab notes are history
    and may name modules that have since moved)."""
    missing = []
    for page in pages(ROOT):
        if page.name == "lab-notes.md":
            continue
        text = page.read_text()
        for rel in set(re.findall(r"\bpushlab/[\w/]+\.py\b", text)):
            if not (ROOT / rel).is_file():
                missing.append(f"{page.name}: {rel}")
        for dotted in set(re.findall(r"`(pushlab(?:\.[a-z_]\w*)+(?:\.\w+)*)", text)):
            top = ROOT / "pushlab" / dotted.split(".")[1]
            if (top.is_dir() or top.with_suffix(".py").is_file()) and not _resolves(dotted):
                missing.append(f"{page.name}: {dotted}")
    assert missing == []


def _resolves(dotted: str) -> bool:
    """``pushlab.a.b`` is a module, or a module followed by attributes."""
    import importlib

    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        try:
            for name in parts[k:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return True
    return False


def test_the_design_page_documents_every_field_of_the_trial_record():
    from pushlab.sim.push import PushSpec
    from pushlab.trials.run import run_trial
    from pushlab.trials.spec import TrialSpec

    text = (ROOT / "docs/design.md").read_text()
    section = text[text.index("**Trial record**"):text.index("**MCAP**")]
    documented = {name for row in section.splitlines() if row.startswith("| `")
                  for name in re.findall(r"`(\w+)`", row.split("|")[1])}
    record = run_trial(TrialSpec("stance", PushSpec(0.0, 25.0), settle_s=0.2)).record
    assert documented == set(record)
