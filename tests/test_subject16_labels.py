"""Subject 16's label files and the study script that writes them
(studies/subject16_labels/)."""

from __future__ import annotations

import sys

import pytest
from conftest import ROOT, SUBJECT16, needs_shared

from mocapgeo.io.labels import read_labels, write_labels

sys.path.insert(0, str(ROOT / "studies" / "subject16_labels"))
from subject16_labels import GENERATED, describe, main, subject16_labels

LABELS = ROOT / "data" / "labels"


def test_describe():
    assert describe("run/jog, veer left") == ("run", "run-veer")
    assert describe("slow walk, stop") == ("walk", "walk-stop")
    assert describe("walk, 90-degree right turn") == ("walk", "walk-turn")
    assert describe("run") == ("run", "run-straight")
    assert describe("high jump") == ("jump", "jump")
    with pytest.raises(ValueError):
        describe("cartwheel")


def test_committed_label_files_are_consistent():
    coarse = read_labels((LABELS / "subject16.tsv").read_text())
    fine = read_labels((LABELS / "subject16_fine.tsv").read_text())
    assert sorted(coarse) == sorted(fine) == [f"16_{i:02d}" for i in range(1, 59)]
    counts = {lab: list(coarse.values()).count(lab) for lab in set(coarse.values())}
    assert counts == {"jump": 9, "run": 23, "walk": 26}  # the CMU index (shared README)
    for name, f in fine.items():  # fine labels refine the coarse ones
        assert f.split("-")[0] == coarse[name]
    assert len(set(fine.values())) == 9


@needs_shared
def test_committed_label_files_match_descriptions():
    text = (SUBJECT16 / "DESCRIPTIONS.tsv").read_text()
    coarse, fine = subject16_labels(text, "DESCRIPTIONS.tsv")
    assert write_labels(coarse, GENERATED) == (LABELS / "subject16.tsv").read_text()
    assert write_labels(fine, GENERATED) == (LABELS / "subject16_fine.tsv").read_text()


def test_script_writes_both_files_and_refuses_a_bad_description(tmp_path, capsys):
    src = tmp_path / "DESCRIPTIONS.tsv"
    src.write_text("trial\tdescription\n16_01\tjump\n16_02\trun/jog, veer left\n")
    assert main([str(src), str(tmp_path)]) == 0
    assert read_labels((tmp_path / "subject16.tsv").read_text()) == {"16_01": "jump",
                                                                     "16_02": "run"}
    assert read_labels((tmp_path / "subject16_fine.tsv").read_text())["16_02"] == "run-veer"
    src.write_text("16_03\tcartwheel\n")
    assert main([str(src), str(tmp_path / "other")]) == 1
    assert "16_03" in capsys.readouterr().err
    assert not (tmp_path / "other").exists()
