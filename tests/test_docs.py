"""The documents stand on their own and cannot go stale: links and anchors resolve, every test
they name exists, the figures a make target measured are the ones in its results file (each with
the firmware revision it was measured at), the deterministic ones are what the simulator gives
now, and nothing points at a document outside the repository."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest
from lsvd.tools import docblock, paper, results, revision, sizes

ROOT = Path(__file__).resolve().parents[1]
DOCS = [*sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md"]


def _tracked() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        pytest.skip("not a git checkout (an unpacked source archive): nothing is tracked")
    return [ROOT / p for p in out.stdout.splitlines() if (ROOT / p).is_file()]


def _anchors(path: Path) -> set[str]:
    """Explicit `<a id>` anchors and GitHub's slugs of the headings."""
    text = path.read_text()
    ids = set(re.findall(r'<a id="([^"]+)">', text))
    for heading in re.findall(r"^#+ (.+)$", text, re.M):
        slug = re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")
        ids.add(slug)
    return ids


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_links_resolve(doc: Path):
    for target in re.findall(r"\]\(([^)\s]+)\)", doc.read_text()):
        if re.match(r"[a-z]+://", target):
            continue
        path, _, anchor = target.partition("#")
        dest = (doc.parent / path).resolve() if path else doc
        assert dest.exists(), f"{doc.name}: link to missing {target}"
        if anchor:
            assert anchor in _anchors(dest), f"{doc.name}: no anchor #{anchor} in {path}"


def test_errata_references_resolve():
    """Every `errata.md#eN` in the code, tests and docs names a correction that is written."""
    anchors = _anchors(ROOT / "docs" / "errata.md")
    seen = 0
    for path in _tracked():
        if path.suffix not in {".c", ".h", ".py", ".md", ".cpp", ".hpp"}:
            continue
        for anchor in re.findall(r"errata(?:\.md)?#(e\d+)", path.read_text(errors="replace")):
            assert anchor in anchors, f"{path.relative_to(ROOT)}: errata #{anchor} is not written"
            seen += 1
    assert seen >= 6


def test_named_tests_exist():
    """`test_x.py::test_name` (or `test_x::test_prefix…`) in the docs names a real test."""
    pattern = re.compile(r"(?:tests/)?(test_\w+)(?:\.py)?::(test_\w+)(…|\.\.\.)?")
    found = 0
    for doc in DOCS:
        for module, name, ellipsis in pattern.findall(doc.read_text()):
            source = (ROOT / "tests" / f"{module}.py").read_text()
            defined = re.findall(r"^\s*def (test_\w+)", source, re.M)
            ok = any(d.startswith(name) for d in defined) if ellipsis else name in defined
            assert ok, f"{doc.name}: {module}::{name} does not exist"
            found += 1
    assert found >= 10


def test_no_reference_outside_the_repository():
    """The brief the project was written from is not part of it: nothing cites it."""
    word = "S" + "PEC"
    for path in _tracked():
        if path.suffix in {".png", ".elf", ".bin"}:
            continue
        text = path.read_text(errors="replace")
        hits = [ln for ln in text.splitlines() if re.search(rf"\b{word}(\b|_)", ln, re.I)]
        assert not hits, f"{path.relative_to(ROOT)}: {hits[:2]}"
        assert "../" + "shared" not in text, path


@pytest.mark.parametrize(
    ("doc", "name", "kind"),
    [(doc, name, kind) for doc, name, kind, _ in results.BLOCKS],
    ids=[name for _, name, _, _ in results.BLOCKS],
)
def test_the_measured_blocks_are_their_results_files(doc: str, name: str, kind: str):
    """Timings, instruction counts and code sizes cannot be measured again here: each block that
    prints them is what its committed results file renders (bench/*.json), the firmware
    revision it was measured at included."""
    block = docblock.extract(ROOT / doc, name)
    assert block == results.blocks(ROOT, {kind})[(ROOT / doc, name)], f"{doc}: block {name}"
    assert revision.describe(results.load(kind)["revision"]) in block


@pytest.mark.parametrize("kind", sorted(results.FILES))
def test_every_results_file_records_its_revision(kind: str):
    rev = results.load(kind)["revision"]
    assert re.fullmatch(r"[0-9a-f]{12}", rev["firmware"]), kind
    assert re.fullmatch(r"[0-9a-f]{7,40}", rev["commit"] or ""), kind
    if rev["commit"] and not rev.get("changed"):
        # the firmware of that commit is the one recorded (where the history is there)
        at_commit = revision.firmware_sha(ROOT, rev["commit"])
        assert at_commit in (None, rev["firmware"]), kind


def test_the_firmware_revision_follows_the_sources(tmp_path: Path):
    """The revision is a hash of the firmware's sources: the same for the same files, another
    for any change of one, and git's commit gives the committed tree's."""
    for pattern in revision.PATTERNS:
        for src in ROOT.glob(pattern):
            dest = tmp_path / src.relative_to(ROOT)
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_bytes(src.read_bytes())
    assert revision.firmware_sha(tmp_path) == revision.firmware_sha(ROOT)
    (tmp_path / "firmware" / "src" / "lsvd.c").write_text("/* another kernel */\n")
    assert revision.firmware_sha(tmp_path) != revision.firmware_sha(ROOT)
    head = revision.firmware_revision(ROOT)
    assert head["firmware"] == revision.firmware_sha(ROOT)
    if head["commit"] is not None:
        same = revision.firmware_sha(ROOT, str(head["commit"])) == head["firmware"]
        assert head["changed"] is (not same)
    assert revision.describe(None) == "firmware revision not recorded"
    text = revision.describe({"firmware": "0123456789ab", "commit": "fedcba987654"})
    assert text == "firmware 0123456789ab of commit fedcba987654"


def test_the_paper_figures_are_what_the_simulator_gives(tmp_path: Path):
    """The Section 3 and Zebra-0 figures of docs/simulator.md come from runs on the simulated
    clock, which are deterministic: run again, they render the block `make paper` wrote."""
    sim = ROOT / "build" / "lsvd-sim"
    assert docblock.extract(ROOT / "docs" / "simulator.md", "paper") == paper.deterministic(
        sim, tmp_path
    )


def test_the_sizes_are_the_builds():
    """docs/api.md's sizes are sizeof in the package's builds (on a host with 64-bit pointers,
    as the block says; elsewhere alignment may differ)."""
    measured = sizes.sizes()
    if {row["pointer"] for row in measured.values()} != {8}:
        pytest.skip("the block gives the sizes of a host with 64-bit pointers")
    assert docblock.extract(ROOT / "docs" / "api.md", "sizes") == sizes.markdown(measured)


def test_the_pointers_of_the_code_to_the_docs_resolve():
    """A comment of the firmware, its tools or the simulator that needs a figure points to the
    doc that holds it (docs/FILE.md#anchor): each such pointer names a document and an anchor
    that exist."""
    pattern = re.compile(r"docs/([\w-]+\.md)(?:#([\w-]+))?")
    code = [*ROOT.glob("firmware/**/*.[ch]"), *ROOT.glob("firmware/**/*.[ch]pp")]
    seen = 0
    for path in [*code, *ROOT.glob("sim/*.[ch]")]:
        for doc, anchor in pattern.findall(path.read_text()):
            dest = ROOT / "docs" / doc
            assert dest.exists(), f"{path.relative_to(ROOT)}: docs/{doc} does not exist"
            assert not anchor or anchor in _anchors(dest), f"{path.name}: no #{anchor} in {doc}"
            seen += 1
    assert seen >= 20


def test_docblock_replaces_only_its_block(tmp_path: Path):
    doc = tmp_path / "d.md"
    doc.write_text(
        "a\n<!-- begin x: written by `make x`, do not edit -->\nold\n<!-- end x -->\nb\n"
        "<!-- begin y: written by `make y`, do not edit -->\nkeep\n<!-- end y -->\n"
    )
    assert docblock.replace(doc, "x", "new")
    assert docblock.extract(doc, "x") == "new\n"
    assert docblock.extract(doc, "y") == "keep\n"
    assert doc.read_text().startswith("a\n") and "\nb\n" in doc.read_text()
    assert not docblock.replace(doc, "z", "nothing")
    assert not docblock.replace(tmp_path / "missing.md", "x", "nothing")
    with pytest.raises(ValueError):
        docblock.extract(doc, "z")


def test_readme_is_short_and_points_to_every_document():
    readme = (ROOT / "README.md").read_text()
    assert 100 <= len(readme.splitlines()) <= 220
    for doc in (ROOT / "docs").glob("*.md"):
        assert f"docs/{doc.name}" in readme, doc.name


def test_the_readme_first_session_is_what_make_run_prints(root, tmp_path):
    """README's transcript is `lsvd-run --sync --docs`'s (written by `make docs`): a fresh
    SYNC-driven run prints the same, but for its timings (execution times, lateness, and the
    counts of frames received and sent that include the heartbeats, the node's and the host's,
    one per 100 ms of wall time)."""
    import re
    import subprocess
    import sys

    from lsvd.tools import docblock

    def steady(text: str) -> list[str]:
        text = re.sub(r"\d+(\.\d+)? us", "# us", text)
        text = re.sub(r"\d+ late", "# late", text)
        text = re.sub(r"received \d+", "received #", text)
        text = re.sub(r"frames sent \d+", "frames sent #", text)
        text = re.sub(r"\d+ frames in", "# frames in", text)
        text = re.sub(r"\d+ out$", "# out", text, flags=re.M)
        return [ln for ln in text.splitlines() if not ln.startswith("lsvd-run: wrote")]

    block = docblock.extract(root / "README.md", "readme-run")
    committed = block.split("```\n", 1)[1].rsplit("```", 1)[0]
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "lsvd.run",
            "--sim",
            str(root / "build" / "lsvd-sim"),
            "--out",
            str(tmp_path),
            "--sync",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=root,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert steady(r.stdout) == steady(committed)


def test_the_cortex_m4f_figures_are_of_this_firmware(root):
    """The Cortex-M4F figures (code size, stack, instructions per call: exact for one build,
    so not timings) are of the firmware as it is: bench/cross.json and bench/m4.json record the
    firmware revision they were measured at, and it is today's. After a change to firmware/,
    `make cross DOCS=1` and `make m4-test DOCS=1` write them again."""
    import json

    from lsvd.tools import revision

    today = revision.firmware_sha(root)
    for name in ("cross.json", "m4.json"):
        rec = json.loads((root / "bench" / name).read_text())["revision"]
        assert rec["firmware"] == today, (
            f"bench/{name} was measured at firmware {rec['firmware']}, the firmware is now "
            f"{today}: run `make {'cross' if name == 'cross.json' else 'm4-test'} DOCS=1`"
        )


def test_the_cortex_m4f_figures_hold_the_imported_arms():
    """bench/m4.json, which docs/platforms.md's block renders, holds a run of every imported arm
    that `make m4-test` compiles in (lsvd.tools.arm.FILES) beside the closest preset's, each
    trajectory within the check's bound, and the comparison the tools make today (the preset,
    why it, the ratios of the counts it records)."""
    from lsvd.tools import arm

    r = results.load("m4")
    assert list(r["arms"]) == list(arm.FILES)
    for name in (arm.CLOSEST, *arm.FILES):
        assert r["trajectories"][name]["checked_difference_rad"] <= r["trajectory_bound_rad"]
    near = r["instructions"][arm.CLOSEST]
    for name, a in r["arms"].items():
        assert (a["closest"], a["closest_why"]) == (arm.CLOSEST, arm.CLOSEST_WHY)
        mine = r["instructions"][name]
        assert a["median_ratio"] == mine["median_instructions"] / near["median_instructions"]
        assert a["worst_ratio"] == mine["worst_instructions"] / near["worst_instructions"]


def test_every_documented_socketcand_connection_is_tuned():
    """Every line of the docs that opens a socketcand bus (python-can's tools and lsvd's with
    `-i socketcand`, `network.connect`, `can.Bus`) passes tcp_tune: without it a SYNC round trip
    waits for TCP's delayed acknowledgement (docs/can.md, "Latency")."""
    untuned = [
        f"{doc.relative_to(ROOT)}: {line.strip()}"
        for doc in DOCS
        for line in doc.read_text().splitlines()
        if re.search(r"-i socketcand|interface=\"socketcand\"", line) and "tcp_tune" not in line
    ]
    assert not untuned, untuned


def test_the_documented_replay_plays_the_log_onto_the_bus(tmp_path):
    """docs/can.md's `can.player` line, run as written (its port a bus's, its log a small one
    written by python-can as the host's --can-log writes it): a client on the bus receives every
    frame of the log, in order."""
    import sys
    import time

    import can
    from lsvd.simulator import BusServer

    line = next(
        ln for ln in (ROOT / "docs" / "can.md").read_text().splitlines() if "can.player" in ln
    )
    log = tmp_path / "run.log"
    frames = [
        can.Message(arbitration_id=0x181 + k % 4 * 0x100, data=bytes([k] * 8), is_extended_id=False)
        for k in range(20)
    ]
    with can.Logger(str(log)) as writer:
        for k, m in enumerate(frames):
            m.timestamp = 1000.0 + k * 0.001
            writer.on_message_received(m)
    from cansim import BUS

    with BusServer(exe=BUS) as server:
        with can.Bus(**server.bus_config()) as watch:
            command = line.replace(".venv/bin/python", sys.executable)
            command = command.replace("port=29536", f"port={server.port}")
            command = command.replace("out/run.log", str(log))
            r = subprocess.run(command.split(), capture_output=True, text=True, timeout=60)
            got: list[can.Message] = []
            end = time.monotonic() + 5
            while len(got) < len(frames) and time.monotonic() < end:
                m = watch.recv(0.1)
                if m is not None:
                    got.append(m)
        server.stop()
    assert r.returncode == 0, r.stdout + r.stderr
    assert [(m.arbitration_id, bytes(m.data)) for m in got] == [
        (m.arbitration_id, bytes(m.data)) for m in frames
    ]
