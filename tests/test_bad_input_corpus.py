"""The bad-input corpus (bench/bad_input_corpus.py) builds its cases from the tests' builders, and its
judgement flags what it must: built here without running a case (the corpus is a program, not a test)."""

from collections import Counter
from pathlib import Path

import pytest

from bench.corpus.runner import Case, Outcome, changed, judge, snapshot


def test_every_class_builds_its_cases_with_unique_names():
    from bench.corpus import cli_and_signals, converters, editor_attacks, motion, stores_and_options, trees_and_datasets

    built = {
        "trees": trees_and_datasets.tree_cases(),
        "datasets": trees_and_datasets.dataset_cases(),
        "converters": converters.converter_cases(),
        "cli": cli_and_signals.cli_cases(),
        "signals": cli_and_signals.signal_cases(),
        "store": stores_and_options.store_cases(),
        "printed": stores_and_options.printed_cases(),
        "options": stores_and_options.option_cases(),
    }
    for cls, cases in built.items():
        assert cases and all(case.cls == cls for case in cases), cls
        repeated = [name for name, n in Counter(case.name for case in cases).items() if n > 1]
        assert not repeated, (cls, repeated)
    assert len(built["trees"]) > 80 and len(built["datasets"]) > 150 and len(built["converters"]) > 80
    assert len(motion.safety_cases()) > 300 and len(motion.driver_cases()) >= 5
    assert len(built["store"]) > 15 and len(built["printed"]) > 5 and len(built["options"]) > 40
    attacks = editor_attacks.attacks()
    assert len(attacks) > 60 and len({attack.name for attack in attacks}) == len(attacks)
    assert all(isinstance(attack.build(8765, "token"), bytes) for attack in attacks)


@pytest.mark.parametrize(
    ("status", "body", "seconds", "problems"),
    [
        (403, b'{"error": "a request from another origin"}', 0.01, []),
        (200, b'{"message": "renamed"}', 0.01, ["accepted", "unlocated"]),
        (400, b"", 0.01, ["unlocated"]),
        (500, b'{"error": "boom"}', 0.01, ["other"]),
        (None, b"", 1.0, ["hang"]),
        (400, b'{"error": "slow"}', 1.5, ["hang"]),
    ],
)
def test_the_editor_judgement_flags_each_kind_of_unclean_answer(status, body, seconds, problems):
    from bench.corpus.editor_attacks import _judge_answer

    outcome = Outcome("editor", "case", "request")
    _judge_answer(outcome, status, body, seconds)
    assert outcome.problems == problems, outcome.notes


@pytest.mark.parametrize(
    ("code", "stdout", "stderr", "expect", "problems"),
    [
        (2, "", "fcbt validate: /w/t.yaml:3 root: bad", "error", []),
        (0, "wrote it", "", "error", ["accepted"]),
        (4, "", "fcbt x: internal error (ValueError: boom)", "error", ["traceback", "unlocated"]),
        (1, "", "Traceback (most recent call last):\n  /w/t.yaml", "error", ["traceback"]),
        (2, "", "fcbt x: something is wrong", "error", ["unlocated"]),
        (-9, "", "", "any", ["traceback", "unlocated"]),
        (None, "", "", "error", ["hang"]),
        (1, "", "/w/t.yaml: interrupted", "interrupted", ["other"]),
    ],
)
def test_the_judgement_flags_each_kind_of_unclean_outcome(code, stdout, stderr, expect, problems):
    outcome = Outcome("x", "case", "fcbt x")
    judge(Case("x", "case", [], expect=expect, locate=("/w/t.yaml",)), outcome, code, stdout, stderr, Path("/w"))
    assert outcome.problems == problems, outcome.notes


def test_a_change_to_the_folder_is_found_but_under_an_allowed_output(tmp_path):
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / "a.png").write_bytes(b"a")
    before = snapshot(tmp_path)
    (tmp_path / "src" / "a.png").write_bytes(b"b")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "partial.parquet").write_bytes(b"")
    after = snapshot(tmp_path)
    assert changed(before, after, ()) == ["out", "out/partial.parquet", "src/a.png"]
    assert changed(before, after, ("out",)) == ["src/a.png"]
