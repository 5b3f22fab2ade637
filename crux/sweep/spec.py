"""Sweep specs: a grid of axes over one collect -> train -> eval pipeline, in safe YAML.

Read like trees and task specs (`crux.yaml_source`: composed, never constructed) and
validated with pydantic; every problem is `file:line:col: message`, all found in one pass,
including what the stages would only find later (an unknown task, a tree that does not
compile with the cell's params, a learner setting `TrainConfig` refuses).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import ConfigDict, Field, ValidationError, model_validator

from crux.compiler import validate_tree
from crux.problems import Problems, did_you_mean, validation_message
from crux.task import load_task
from crux.yaml_source import compose_file, deep_merge, locate, to_python
from skills.learning.config import TrainConfig
from skills.user_model import UserModel

Sensing = Literal["ft", "camera", "both"]
AXES = ("p", "seed", "episodes", "noise_mm", "sensing", "steps")
POLICY_TO_BE = "sweep-policy-not-trained-yet"  # the eval tree's policy param at validation


class _Strict(UserModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class CollectStage(_Strict):
    """`crux collect TREE --episodes N -p p=P` on the task (axes: p, episodes, seed)."""

    tree: str
    episodes: int = Field(gt=0)
    p: float = Field(0.8, ge=0.0, le=1.0, description="the tree's random-action probability")
    params: dict[str, Any] = Field(default_factory=dict, description="other tree params")
    workers: int = Field(1, ge=1, le=64, description="simulated cells inside the stage")
    noise_param: str | None = Field(
        None, description="tree param set to the cell's noise_mm / 1000 (m): collect under the "
        "estimate error the evaluation sees; None: the tree's own value",
    )  # fmt: skip
    seed_stride: int = Field(1_000_000, gt=0, description="first episode seed = seed * this")


class TrainStage(_Strict):
    """`crux train DATASET --steps S --seed SEED` (axes: steps, sensing, seed)."""

    steps: int = Field(gt=0)
    sensing: Sensing = Field("ft", description="ft: state only; camera: crop, no F/T; both")
    config: dict[str, Any] = Field(default_factory=dict, description="TrainConfig fields")


class EvalStage(_Strict):
    """`crux eval TREE --trials N --seed S [--noise MM,DEG] -p policy=...` (axis: noise_mm)."""

    tree: str
    trials: int = Field(gt=0)
    seed: int = Field(0, ge=0, description="trial i uses seed + i, the same in every cell")
    noise_mm: float | None = Field(None, ge=0.0, description="oracle pose noise; None: task's")
    noise_deg: float | None = Field(None, ge=0.0, description="default: equal to noise_mm")
    noise_dist: Literal["gaussian", "uniform"] = "gaussian"
    noise_axes: Literal["all", "planar"] = Field(
        "all", description="planar: x, y and yaw only, as `crux eval --noise-axes planar`"
    )
    max_ticks: int = Field(1800, gt=0)
    params: dict[str, Any] = Field(default_factory=dict, description="tree params but policy")
    workers: int = Field(1, ge=1, le=64)


class Grid(_Strict):
    """The axes; every combination is one cell. Absent axes take the stage's value."""

    p: list[float] | None = Field(None, min_length=1)
    seed: list[int] | None = Field(None, min_length=1)
    episodes: list[int] | None = Field(None, min_length=1)
    noise_mm: list[float] | None = Field(None, min_length=1)
    sensing: list[Sensing] | None = Field(None, min_length=1)
    steps: list[int] | None = Field(None, min_length=1)

    @model_validator(mode="after")
    def _values_in_range(self) -> Grid:
        checks = {
            "p": lambda v: 0.0 <= v <= 1.0,
            "seed": lambda v: v >= 0,
            "episodes": lambda v: v > 0,
            "noise_mm": lambda v: v >= 0.0,
            "steps": lambda v: v > 0,
        }
        for axis, ok in checks.items():
            bad = [v for v in getattr(self, axis) or [] if not ok(v)]
            if bad:
                raise ValueError(f"{axis}: value {bad[0]!r} out of range")
        for axis in AXES:
            values = getattr(self, axis) or []
            if len(set(values)) != len(values):
                raise ValueError(f"{axis}: repeated values")
        return self

    def axes(self) -> dict[str, list[Any]]:
        """The axes given, in `AXES` order (so cell names do not depend on the file's order)."""
        return {a: list(getattr(self, a)) for a in AXES if getattr(self, a) is not None}


class SweepSpec(_Strict):
    """One sweep file: the task, the three stages' base settings and the grid over them."""

    sweep: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    task: str
    collect: CollectStage
    train: TrainStage
    eval: EvalStage
    grid: Grid
    seed: int = Field(0, ge=0, description="the seed of every cell when there is no seed axis")


def _fields(loc: tuple[str | int, ...]) -> list[str]:
    model: Any = SweepSpec
    for part in loc:
        field = getattr(model, "model_fields", {}).get(str(part))
        if field is None or not hasattr(field.annotation, "model_fields"):
            return []
        model = field.annotation
    return list(getattr(model, "model_fields", {}))


def _report(err: ValidationError, root: yaml.Node, shown: str, problems: Problems) -> None:
    for e in err.errors(include_url=False):
        loc = tuple(e["loc"])
        hint = ""
        if e["type"] == "extra_forbidden":
            hint = did_you_mean(str(loc[-1]), _fields(loc[:-1]))
        problems.at(shown, locate(root, loc, key=True), validation_message(e), hint=hint)


def load_sweep(path: Path) -> SweepSpec:
    """The validated spec of `path`; TreeInvalid with every problem otherwise."""
    problems = Problems()
    shown = str(path)
    node = compose_file(path, shown, problems)
    if node is None:
        problems.raise_if_any()
    assert node is not None
    if not isinstance(node, yaml.MappingNode):
        problems.at(shown, node.start_mark, "a sweep spec must be a mapping")
        problems.raise_if_any()
    try:
        spec = SweepSpec.model_validate(to_python(node, lambda s: s.value))
    except ValidationError as err:
        _report(err, node, shown, problems)
        problems.raise_if_any()
        raise AssertionError("unreachable") from None
    problems.raise_if_any()  # forbidden tags found while composing
    _check_stages(spec, node, shown, problems)
    problems.raise_if_any()
    return spec


def train_config(stage: TrainStage, sensing: Sensing) -> TrainConfig:
    """The learner's config of a cell: the stage's fields plus what `sensing` means (camera:
    the crop and every state key but F/T; ft: the state alone; both: all of it)."""
    fields: dict[str, Any] = {**stage.config, "use_image": sensing != "ft"}
    if sensing == "camera":
        fields["observations"] = ("ctrl_error", "ee_velocity", "prev_action")
    return TrainConfig(**fields)


def collect_params(stage: CollectStage, values: dict[str, Any], noise_mm: float | None) -> dict:
    """The collection tree's params of a cell: the stage's, p, and the estimate error."""
    params = {**stage.params, "p": values.get("p", stage.p)}
    if stage.noise_param is not None and noise_mm is not None:
        params[stage.noise_param] = noise_mm / 1000.0
    return params


def _noise_values(spec: SweepSpec) -> list[float | None]:
    if spec.grid.noise_mm:
        return list(spec.grid.noise_mm)
    return [spec.eval.noise_mm]


def noise_overrides(stage: EvalStage, noise_mm: float | None) -> dict[str, Any]:
    """Task overrides that make the trials perceive through the oracle with this noise."""
    if noise_mm is None:
        return {}
    deg = stage.noise_deg if stage.noise_deg is not None else noise_mm
    noise: dict[str, Any] = {"distribution": stage.noise_dist, "trans_mm": noise_mm, "rot_deg": deg}
    if stage.noise_axes != "all":  # absent when "all", so the keys of older sweeps still hold
        noise["axes"] = stage.noise_axes
    return {"perception": {"adapter": "oracle", "noise": noise}}


def _check_stages(spec: SweepSpec, root: yaml.Node, shown: str, problems: Problems) -> None:
    """What the stages would refuse, found now: task, trees with their params, learner."""
    task, task_file = load_task(spec.task, problems)
    if task is None:
        return
    checks = [("collect", collect_params(spec.collect, {}, n)) for n in _noise_values(spec)]
    checks.append(("eval", {**spec.eval.params, "policy": POLICY_TO_BE}))
    for stage, params in checks:
        tree = getattr(spec, stage).tree
        if not Path(tree).is_file():
            problems.at(shown, locate(root, (stage, "tree"), key=True), f"no tree file {tree}")
            continue
        overrides = noise_overrides(spec.eval, spec.eval.noise_mm) if stage == "eval" else {}
        found = validate_tree(  # flow=False: the stages run a tree with a dataflow finding
            tree, task=deep_merge(task, overrides), task_file=task_file, params=params, flow=False
        )
        # The policy is what the train stage will make: its file is checked when eval runs.
        problems.extend(p for p in found if POLICY_TO_BE not in p.message)
    for sensing in spec.grid.sensing or [spec.train.sensing]:
        try:
            train_config(spec.train, sensing)
        except ValidationError as err:
            for e in err.errors(include_url=False):
                loc = ("train", "config", *e["loc"])
                problems.at(shown, locate(root, loc, key=True), f"train.config: {e['msg']}")
            break
