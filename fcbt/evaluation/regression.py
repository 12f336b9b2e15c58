"""Tree-level regression tests: a spec names a tree, a world and what must happen; checking it runs the tree.

A spec file (``*.fcbt.yaml``)::

    fcbt_spec: 1
    name: grasp at the default variation        # optional
    tree: ../tasks/grasp.yaml                   # relative to the spec
    world: {variation: default, seeds: [0, 1, 2]}   # or seeds: {start: 100, count: 5}; sensor: sr300 (default ideal)
                                                    # perturb: [slip] (default none; fcbt eval --perturb's names)
    expect:
      outcome: success                # every episode ends so (success, failure, max_ticks)
      success_rate: 1.0               # at least this share of the seeds succeed (default 1.0)
      max_ticks: 120                  # no episode takes more ticks
      final_alignment_mm: 3.0         # no episode ends its last alignment further off
      leaves_ran: [align (hover), lift]   # leaves that must have run in every episode
    max_ticks_per_episode: 400        # optional; default a run's tick limit (RunConfig.max_ticks)

Instead of ``world``, ``run_log: run.jsonl`` checks a recorded run (``fcbt run --log``) without
simulating. ``fcbt test`` and the pytest plugin (``*.fcbt.yaml`` files are collected as tests) both
use ``check_spec``; ``fcbt.evaluation.spec_file`` reads and checks the file.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from fcbt.evaluation.episode import run_episode
from fcbt.evaluation.evaluate import EvalConfig
from fcbt.evaluation.spec_file import Spec, SpecError, load_spec

__all__ = ["Spec", "SpecError", "SpecResult", "check_spec", "leaves_ran", "load_spec"]


@dataclass
class SpecResult:
    """What checking a spec found: the episodes and every expectation that failed, readably."""

    spec: Spec
    episodes: list[dict] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.failures

    def report(self) -> str:
        lines = [f"{self.spec.path}: {self.spec.name}: {'passed' if self.passed else 'FAILED'}"]
        lines += [f"  - {failure}" for failure in self.failures]
        return "\n".join(lines)


def leaves_ran(summary: dict) -> list[str]:
    """The display names of the leaves that ran, from a run summary that keys them by node id (with
    ``leaf_names``) or, in a log from before node ids, by display name."""
    names = summary.get("leaf_names", {})
    return sorted({names.get(key, key) for key in summary.get("leaf_ticks", {})})


def _summary_problem(summary: dict) -> str:
    """What makes a run log's end summary unusable for a spec ("" if nothing)."""
    alignment = summary.get("last_alignment", {})
    error = alignment.get("translation_mm") if isinstance(alignment, dict) else None
    if not isinstance(summary["outcome"], str):
        return f"its outcome is {summary['outcome']!r}, not a string"
    if isinstance(summary["ticks"], bool) or not isinstance(summary["ticks"], int):
        return f"its ticks are {summary['ticks']!r}, not a whole number"
    if not isinstance(alignment, dict) or not (error is None or isinstance(error, int | float)):
        return f"its last alignment is {alignment!r}, not an object with a translation_mm number"
    if not all(isinstance(summary.get(key, {}), dict) for key in ("leaf_ticks", "leaf_names")):
        return "its leaf_ticks or leaf_names are not objects"
    return ""


def _episodes_from_log(spec: Spec) -> list[dict]:
    """The recorded run of ``spec.run_log`` as one episode; SpecError if it is not a complete run log."""
    from fcbt.run.run_log import RunLogError, read_run_log

    path = spec.run_log
    try:
        entries = read_run_log(path)
    except OSError as error:
        raise SpecError(f"{spec.path}: cannot read its run log {path} ({error.strerror or error})") from None
    except RunLogError as error:
        raise SpecError(f"{spec.path}: its run log is not one: {error}") from None
    ends = [e for e in entries if e["event"] == "end"]
    if not ends:
        raise SpecError(f"{path}: the run log has no end line (the run was cut off)")
    summary = ends[-1]["summary"]
    problem = _summary_problem(summary)
    if problem:
        raise SpecError(f"{path}: the run log's end line is malformed: {problem}")
    return [
        {
            "seed": "recorded",
            "success": summary["outcome"] == "success" and summary.get("task_success") is not False,
            "outcome": summary["outcome"],
            "ticks": summary["ticks"],
            "final_alignment_mm": summary.get("last_alignment", {}).get("translation_mm"),
            "failure": summary.get("reason", ""),
            "leaves_ran": leaves_ran(summary),
        }
    ]


def check_spec(spec: Spec) -> SpecResult:
    """Run (or read) the spec's episodes and check every expectation."""
    from fcbt.tree.located import TreeValidationError

    result = SpecResult(spec)
    max_ticks = spec.max_ticks_per_episode or EvalConfig().max_ticks
    if spec.run_log is not None:
        result.episodes = _episodes_from_log(spec)
    else:
        try:
            for seed in spec.seeds:
                episode = run_episode(str(spec.tree), spec.variation, seed, max_ticks, spec.sensor, spec.perturb)
                episode["leaves_ran"] = leaves_ran(episode)
                del episode["leaf_ticks"], episode["leaf_names"]
                result.episodes.append(episode)
        except TreeValidationError as error:
            result.failures.append(f"the tree {spec.tree} does not validate:\n{error}")
            return result
    expect = spec.expect
    for episode in result.episodes:
        where = f"seed {episode['seed']}"
        why = f" ({episode['failure']})" if episode.get("failure") else ""
        if "outcome" in expect and episode["outcome"] != expect["outcome"]:
            result.failures.append(f"{where}: outcome {episode['outcome']}, expected {expect['outcome']}{why}")
        if "max_ticks" in expect and episode["ticks"] > expect["max_ticks"]:
            result.failures.append(f"{where}: took {episode['ticks']} ticks, at most {expect['max_ticks']} expected")
        error = episode.get("final_alignment_mm")
        if "final_alignment_mm" in expect and (error is None or error > expect["final_alignment_mm"]):
            shown = "no alignment" if error is None else f"{error:.2f} mm"
            result.failures.append(
                f"{where}: final alignment {shown}, at most {expect['final_alignment_mm']} mm expected{why}"
            )
        missing = [leaf for leaf in expect.get("leaves_ran", []) if leaf not in episode["leaves_ran"]]
        if missing:
            result.failures.append(f"{where}: leaves {missing} never ran{why}")
    rate = sum(e["success"] for e in result.episodes) / len(result.episodes)
    wanted = expect.get("success_rate", 1.0 if "outcome" not in expect else None)
    if wanted is not None and rate < wanted:
        failed = [f"seed {e['seed']}: {e['failure']}" for e in result.episodes if not e["success"]]
        result.failures.append(
            f"success rate {rate:.2f} < {wanted} over {len(result.episodes)} episodes; failed: " + "; ".join(failed)
        )
    return result
