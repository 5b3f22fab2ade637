"""Product variants: an overlay of the task spec plus node substitutions by path.

A variant file (`tasks/<task>/variants/<name>.yaml`) lets one tree serve another product:

    variant: brick_2x2          # optional, defaults to the file stem
    description: TEXT           # optional
    task:                       # deep-merged onto task.yaml; the result is validated whole
      objects: {brick: {prompt: yellow lego brick, mesh: ../meshes/brick_2x2.stl}}
    substitute:                 # node path pattern -> the node that replaces it
      "**/seat/guarded": {spiral_search: {...}}

Patterns match node paths as BehaviorTree.CPP's substitution rules do: `*` is any run of
characters within one path segment, `**` any number of whole segments (`main/insert/*`,
`**/learned_insert`). The first matching rule wins; a rule that matches no node of the tree
is an error, so a typo cannot silently leave the original skill in place. No pattern may match
the tree's root (`*`, `**`, `*/**`, its name), and the rules together may not replace every
child of the root (`*/*`): a variant replaces nodes inside a tree, never the tree itself.
A guard's condition stays a leaf: a rule that would put a composite, decorator or include
there is an error. The overlay may tighten the task's `safety:` envelope, never loosen
it (`check_tightens`; docs/safety.md). File names in the
overlay are relative to the variant file. Every problem is `file:line:col: message`.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from crux.problems import Problems, did_you_mean, echo
from crux.yaml_source import STR, compose_file, items, kind, to_python, walk
from skills.safety import SafetyLimits, loosened

VARIANTS_DIR = "variants"
VARIANT_KEYS = ("variant", "description", "task", "substitute")
SEGMENT = re.compile(r"^(\*\*|[A-Za-z0-9_.*-]+)$")


@dataclass(frozen=True)
class Rule:
    """One substitution: nodes whose path matches `pattern` become `node`."""

    pattern: str
    regex: re.Pattern[str]
    node: yaml.Node  # the replacement node, compiled where it lands
    mark: yaml.Mark  # the pattern's key in the variant file

    def matches(self, path: str) -> bool:
        return self.regex.fullmatch(path) is not None


@dataclass
class Variant:
    """A loaded, structurally checked variant file."""

    name: str
    file: str  # as shown in messages
    description: str = ""
    overlay: dict[str, Any] = field(default_factory=dict)
    overlay_node: yaml.Node | None = None
    rules: list[Rule] = field(default_factory=list)

    def rule_for(self, path: str, skip: frozenset[str] = frozenset()) -> Rule | None:
        """The first rule matching `path`, of those whose pattern is not in `skip` (None:
        the node stays)."""
        return next((r for r in self.rules if r.pattern not in skip and r.matches(path)), None)


def pattern_regex(pattern: str) -> re.Pattern[str]:
    """`main/*/grasp`, `**/insert` -> a regex over whole node paths."""
    return re.compile(_join(pattern.split("/")))


def _join(segments: list[str]) -> str:
    """Regex of path segments where `**` absorbs its own separator (zero segments allowed)."""
    out = ""
    for i, segment in enumerate(segments):
        last = i == len(segments) - 1
        if segment == "**" and last and i > 0:  # `a/**` is `a` and everything below it
            out = out.removesuffix("/") + r"(?:/[^/]+)*"
        elif segment == "**":
            out += r"(?:[^/]+(?:/[^/]+)*)?" if last else r"(?:[^/]+/)*"
        else:
            out += "[^/]*".join(re.escape(p) for p in segment.split("*"))
            out += "" if last else "/"
    return out


def variant_path(task_file: Path, name: str) -> Path:
    """`name` itself if it is a file or ends in .yaml, else <task dir>/variants/<name>.yaml."""
    path = Path(name)
    if path.is_file() or path.suffix in (".yaml", ".yml"):
        return path
    return task_file.parent / VARIANTS_DIR / f"{name}.yaml"


def known_variants(task_file: Path) -> list[str]:
    return sorted(p.stem for p in (task_file.parent / VARIANTS_DIR).glob("*.yaml"))


def load_variant(task_file: Path, name: str, problems: Problems) -> Variant | None:
    """The variant `name` of the task in `task_file`; None (with problems) when unusable."""
    path = variant_path(task_file, name)
    shown = str(path)
    if not path.is_file():
        hint = did_you_mean(name, known_variants(task_file))
        problems.at(shown, None, f"no variant '{name}' (looked for {shown})", hint=hint)
        return None
    node = compose_file(path, shown, problems)
    if node is None:
        return None
    if not isinstance(node, yaml.MappingNode):
        problems.at(shown, node.start_mark, f"a variant file is a mapping, found {kind(node)}")
        return None
    before = len(problems)
    variant = Variant(path.stem, shown)
    for key, knode, vnode in items(node):
        if key == "variant" or key == "description":
            if not (isinstance(vnode, yaml.ScalarNode) and vnode.tag == STR and vnode.value):
                problems.at(shown, vnode.start_mark, f"`{key}` must be a non-empty string")
            elif key == "variant":
                variant.name = vnode.value
            else:
                variant.description = vnode.value
        elif key == "task":
            if not isinstance(vnode, yaml.MappingNode):
                problems.at(
                    shown, vnode.start_mark, f"`task` must be a mapping, found {kind(vnode)}"
                )
                continue
            variant.overlay_node = vnode
            variant.overlay = to_python(vnode, lambda s: s.value)
            _absolute(variant.overlay, path.parent)
        elif key == "substitute":
            variant.rules = _rules(vnode, shown, problems)
        else:
            hint = did_you_mean(key, VARIANT_KEYS)
            problems.at(shown, knode.start_mark, f"unknown top-level key '{key}'", hint=hint)
    return variant if len(problems) == before else None


def _rules(node: yaml.Node, file: str, problems: Problems) -> list[Rule]:
    if not isinstance(node, yaml.MappingNode):
        problems.at(
            file,
            node.start_mark,
            f"`substitute` maps node path patterns to nodes, found {kind(node)}",
            hint='write "**/node_name": {skill: {param: value}}',
        )
        return []
    rules = []
    for pattern, knode, vnode in items(node):
        bad = [s for s in pattern.split("/") if not SEGMENT.match(s) or "**" in s and s != "**"]
        if bad:
            problems.at(
                file,
                knode.start_mark,
                f"bad path pattern {echo(pattern)}: segment {echo(bad[0])}",
                hint="segments are node names with * (within a segment) or ** (any segments)",
            )
            continue
        rules.append(Rule(pattern, pattern_regex(pattern), vnode, knode.start_mark))
    return rules


def _absolute(overlay: dict[str, Any], base: Path) -> None:
    """File names in an overlay are relative to the variant file; make them absolute."""
    objects = overlay.get("objects")
    if isinstance(objects, dict):
        for obj in objects.values():
            if isinstance(obj, dict) and isinstance(obj.get("mesh"), str):
                obj["mesh"] = str((base / obj["mesh"]).resolve())
    robot = overlay.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("description"), str):
        robot["description"] = str((base / robot["description"]).resolve())
    demo = overlay.get("demonstration")
    if isinstance(demo, dict) and isinstance(demo.get("dir"), str):
        demo["dir"] = str((base / demo["dir"]).resolve())


def in_overlay(
    variant: Variant, loc: tuple[str | int, ...], missing: bool, key: bool = False
) -> yaml.Node | None:
    """The overlay node at `loc` when the variant wrote it (None: the task file did); with
    `key`, the key node of its last step (where an unknown key is reported).

    A `missing` value is blamed on the deepest mapping the variant wrote on the way.
    """
    node = variant.overlay_node
    if node is None or not loc:
        return None
    steps = walk(node, loc)
    if len(steps) < len(loc):
        return steps[-1][1] if missing and steps else None
    key_node, node = steps[-1]
    return key_node if key and key_node is not None else node


def root_rules(variant: Variant, root: str, problems: Problems) -> frozenset[str]:
    """The patterns matching the tree's root `root` (`*`, `**`, its name): a variant replaces
    nodes inside a tree, never the tree itself (that is another tree file); each is a
    problem at the pattern, and such a rule replaces nothing."""
    refused = set()
    for rule in variant.rules:
        if rule.matches(root):
            problems.at(
                variant.file,
                rule.mark,
                f"substitution '{rule.pattern}' matches the tree's root {echo(root)}: a variant "
                "replaces nodes inside the tree, never the whole tree",
                hint=f"name nodes under the root, e.g. '{root}/...' or '**/NODE'",
            )
            refused.add(rule.pattern)
    return frozenset(refused)


def whole_tree(
    variant: Variant, paths: list[str], refused: frozenset[str], problems: Problems
) -> None:
    """A problem when the rules replace every child of the root (`*/*`, or one rule per
    child): what is left of the tree is its root's type, so that is another tree file."""
    if not paths or not variant.rules:
        return
    children = [p for p in paths if p.count("/") == 1 and p.startswith(paths[0] + "/")]
    rules = [variant.rule_for(p, refused) for p in children]
    if children and all(rules):
        first = next(r for r in variant.rules if r in rules)
        problems.at(
            variant.file,
            first.mark,
            f"the substitutions replace every child of the tree's root {echo(paths[0])}: a "
            "variant replaces nodes inside the tree, never the whole tree",
            hint="substitute the nodes that differ for this product, by name",
        )


def unmatched(variant: Variant, paths: list[str], used: set[str], problems: Problems) -> None:
    """A problem for each rule that replaced nothing in a tree with these node paths."""
    names = {p.rsplit("/", 1)[-1] for p in paths}
    for rule in variant.rules:
        if rule.pattern in used:
            continue
        head, _, last = rule.pattern.rpartition("/")
        close = difflib.get_close_matches(last, sorted(names), n=1, cutoff=0.6)
        if close and close[0] != last:  # a misspelt node name: offer the pattern fixed
            hint = f"did you mean '{head + '/' if head else ''}{close[0]}'?"
        else:
            hint = did_you_mean(rule.pattern, paths)
        problems.at(
            variant.file,
            rule.mark,
            f"substitution '{rule.pattern}' matches no node of this tree",
            hint=hint,
        )


def check_removals(
    variant: Variant, own: dict[str, Any], problems: Problems, at: tuple[str, ...] = ()
) -> None:
    """A variant changes the task's sections, never deletes one: `null` where the task file
    has a mapping (`scene: ~` would leave a task with no cell that validates) is a problem
    at the variant's null. Fields that take null (`seat_travel: null`) stay writable."""
    overlay: Any = variant.overlay
    for part in at:
        overlay = overlay.get(part) if isinstance(overlay, dict) else None
    for key, value in overlay.items() if isinstance(overlay, dict) else ():
        mine = own.get(key)
        if value is None and isinstance(mine, dict):
            node = in_overlay(variant, (*at, key), False)
            where = ".".join((*at, key))
            problems.at(
                variant.file,
                node.start_mark if node is not None else None,
                f"'{where}': null would delete the task's section: a variant may change "
                "its values, not remove it",
                hint="write the keys that differ for this product",
            )
        elif isinstance(value, dict) and isinstance(mine, dict):
            check_removals(variant, mine, problems, (*at, key))


def check_tightens(
    variant: Variant, own: SafetyLimits, merged: SafetyLimits, problems: Problems
) -> bool:
    """A variant may tighten its task's envelope, never loosen it: each limit stays at or
    under the task's own value (the task's `safety:`, or the defaults it runs under), and
    the task's value is itself within the FR3's bounds (`skills.hardware`). A problem at the
    variant's value for each limit it raised; True when there is none."""
    found = loosened(own, merged)
    for loc, why in found:
        node = None
        for depth in range(len(loc), -1, -1):  # the value, or the nearest mapping it is in
            node = in_overlay(variant, ("safety", *loc[:depth]), False)
            if node is not None:
                break
        where = ".".join(str(p) for p in ("safety", *loc))
        problems.at(
            variant.file,
            node.start_mark if node is not None else None,
            f"'{where}': {why}: a variant may tighten the task's safety envelope, never loosen it",
        )
    return not found
