"""Tree-level regression tests: a spec names a tree, a world and what must happen; checking it runs the tree.

A spec file (``*.fcbt.yaml``)::

    fcbt_spec: 1
    name: grasp at the default variation        # optional
    tree: ../tasks/grasp.yaml                   # relative to the spec
    world: {variation: default, seeds: [0, 1, 2]}   # or seeds: {start: 100, count: 5}
    expect:
      outcome: success                # every episode ends so (success, failure, max_ticks)
      success_rate: 1.0               # at least this share of the seeds succeed (default 1.0)
      max_ticks: 120                  # no episode takes more ticks
      final_alignment_mm: 3.0         # no episode ends its last alignment further off
      leaves_ran: [align (hover), lift]   # leaves that must have run in every episode
    max_ticks_per_episode: 400        # optional; default a run's tick limit (RunConfig.max_ticks)

Instead of ``world``, ``run_log: run.jsonl`` checks a recorded run (``fcbt run --log``) without
simulating. ``fcbt test`` and the pytest plugin (``*.fcbt.yaml`` files are collected as tests) both
use ``check_spec``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from fcbt.errors import FcbtError
from fcbt.evaluation.evaluate import VARIATIONS, EvalConfig, run_episode

SPEC_KEYS = ("fcbt_spec", "name", "tree", "world", "run_log", "expect", "max_ticks_per_episode")
EXPECT_KEYS = ("outcome", "success_rate", "max_ticks", "final_alignment_mm", "leaves_ran")


class SpecError(FcbtError, ValueError):
    """A spec file is malformed; the message names the file and the problem."""


@dataclass(frozen=True)
class Spec:
    """A parsed spec."""

    path: Path
    name: str
    tree: Path | None
    variation: str
    seeds: tuple[int, ...]
    run_log: Path | None
    expect: dict
    max_ticks_per_episode: int | None = None  # None: a run's, RunConfig.max_ticks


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


def _seeds(value, path: Path) -> tuple[int, ...]:
    if isinstance(value, list) and value and all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        return tuple(value)
    if isinstance(value, dict) and set(value) == {"start", "count"}:
        start, count = value["start"], value["count"]
        if isinstance(start, int) and isinstance(count, int) and count >= 1:
            return tuple(range(start, start + count))
    raise SpecError(f"{path}: world.seeds must be a list of integers or {{start: N, count: M}}, got {value!r}")


def load_spec(path: str | Path) -> Spec:
    """Parse and check a spec file (not the tree it names: running it validates that)."""
    path = Path(path)
    default_name = path.name.removesuffix(".fcbt.yaml").removesuffix(".yaml")
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise SpecError(f"{path}: cannot read the spec ({error})") from error
    if not isinstance(data, dict):
        raise SpecError(f"{path}: a spec is a mapping with fcbt_spec, tree, world and expect")
    unknown = [key for key in data if key not in SPEC_KEYS]
    if unknown:
        raise SpecError(f"{path}: unknown keys {unknown}; a spec has {', '.join(SPEC_KEYS)}")
    if data.get("fcbt_spec") != 1:
        raise SpecError(f"{path}: needs 'fcbt_spec: 1' (got {data.get('fcbt_spec')!r})")
    expect = data.get("expect")
    if not isinstance(expect, dict) or not expect:
        raise SpecError(f"{path}: needs 'expect' with at least one of {', '.join(EXPECT_KEYS)}")
    unknown = [key for key in expect if key not in EXPECT_KEYS]
    if unknown:
        raise SpecError(f"{path}: unknown expectations {unknown}; expectations: {', '.join(EXPECT_KEYS)}")
    run_log = data.get("run_log")
    if run_log is not None:
        if "world" in data:
            raise SpecError(f"{path}: give either world (to run) or run_log (to check a recorded run), not both")
        return Spec(path, str(data.get("name", default_name)), None, "", (), path.parent / run_log, expect)
    if not isinstance(data.get("tree"), str):
        raise SpecError(f"{path}: needs 'tree' (a tree file, relative to the spec)")
    world = data.get("world")
    if not isinstance(world, dict) or "seeds" not in world:
        raise SpecError(f"{path}: needs 'world: {{variation: NAME, seeds: [...]}}' (or run_log)")
    variation = world.get("variation", "default")
    if variation not in VARIATIONS:
        raise SpecError(f"{path}: unknown variation {variation!r}; variations: {', '.join(VARIATIONS)}")
    max_ticks = data.get("max_ticks_per_episode")
    return Spec(
        path,
        str(data.get("name", default_name)),
        path.parent / data["tree"],
        variation,
        _seeds(world["seeds"], path),
        None,
        expect,
        None if max_ticks is None else int(max_ticks),
    )


def leaves_ran(summary: dict) -> list[str]:
    """The display names of the leaves that ran, from a run summary that keys them by node id (with
    ``leaf_names``) or, in a log from before node ids, by display name."""
    names = summary.get("leaf_names", {})
    return sorted({names.get(key, key) for key in summary.get("leaf_ticks", {})})


def _episodes_from_log(path: Path) -> list[dict]:
    try:
        entries = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    except (OSError, json.JSONDecodeError) as error:
        raise SpecError(f"{path}: cannot read the run log ({error})") from error
    ends = [e for e in entries if e.get("event") == "end"]
    if not ends:
        raise SpecError(f"{path}: the run log has no end line (the run was cut off)")
    summary = ends[-1]["summary"]
    alignment = summary.get("last_alignment", {})
    return [
        {
            "seed": "recorded",
            "success": summary["outcome"] == "success" and summary.get("task_success") is not False,
            "outcome": summary["outcome"],
            "ticks": summary["ticks"],
            "final_alignment_mm": alignment.get("translation_mm"),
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
        result.episodes = _episodes_from_log(spec.run_log)
    else:
        try:
            for seed in spec.seeds:
                episode = run_episode(str(spec.tree), spec.variation, seed, max_ticks)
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
