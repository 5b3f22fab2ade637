"""Explicit dataflow: the blackboard keys a node reads and writes (BT.CPP 4's ports).

A leaf declares its ports as data on the class (`ports = (Input(...), Output(...))`); a
port's default key is a template over the leaf's params (`/objects/{object}/pose`), so the
keys the leaves have always used are the defaults and existing trees run unchanged. A tree
may remap a port to another key (`ports: {pose: "{target_pose}"}`); `bind` is the one place
that turns a leaf's ports, its params and the remapping into the keys it reads and writes.

The contract of an `Output` is that its key is written by the time the leaf succeeds; an
`Input` with `required` is one the leaf fails without. `crux validate` checks, with the
constructs' `Flow`s, that every required input is written before it is read on every path.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from pydantic import BaseModel

Direction = Literal["input", "output"]
_FIELD = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}")
ANY = "*"  # a key segment that stands for every name (a leaf writing one key per object)


@dataclass(frozen=True)
class Port:
    """One declared port: `key` is its default blackboard key, `{param}` fields filled from
    the leaf's params; a `*` segment stands for any name (such a port cannot be remapped)."""

    name: str
    key: str
    direction: Direction
    description: str = ""
    required: bool = True  # inputs only: the leaf fails when the key is not set
    remappable: bool = True
    proven: bool = True  # inputs only: the leaf succeeds only with the key set

    @property
    def set_on_success(self) -> bool:
        """Once the node succeeded, this port's key is set (written, or read and found)."""
        return self.direction == "output" or self.required or self.proven


def Input(  # noqa: N802
    name: str, key: str, description: str = "", *, required: bool = True, proven: bool = False
) -> Port:
    """A port the leaf reads (BT.CPP's InputPort); one it can do without is not `required`,
    and `proven` when the leaf still cannot succeed without it (`check` asking if it is set)."""
    remappable = ANY not in key.split("/")
    return Port(name, key, "input", description, required, remappable, required or proven)


def Output(name: str, key: str, description: str = "") -> Port:  # noqa: N802
    """A port the leaf writes by the time it succeeds (BT.CPP's OutputPort)."""
    return Port(name, key, "output", description, True, ANY not in key.split("/"))


@dataclass(frozen=True)
class Bound:
    """A port with its key resolved: `key` is what the node reads or writes, `default` what
    it would without the tree's remapping."""

    port: Port
    key: str
    default: str

    @property
    def remapped(self) -> bool:
        return self.key != self.default


def absolute(key: str) -> str:
    """py_trees' name of `key` (a key without a leading '/' lives under '/')."""
    return key if key.startswith("/") else f"/{key}"


def fill(template: str, config: BaseModel) -> str:
    """The key `template` names for a leaf with `config` (`{object}` -> its `object`)."""
    return absolute(_FIELD.sub(lambda m: str(getattr(config, m[1])), template))


def template_fields(template: str) -> list[str]:
    """The params a key template is filled from."""
    return _FIELD.findall(template)


def bind(ports: Sequence[Port], config: BaseModel, remap: Mapping[str, str]) -> tuple[Bound, ...]:
    """The node's ports with their keys: the default from the params unless `remap` (port
    name -> key, already checked against the ports) gives one."""
    found = []
    for port in ports:
        default = fill(port.key, config)
        found.append(Bound(port, absolute(remap.get(port.name, default)), default))
    return tuple(found)


def matches(pattern: str, key: str) -> bool:
    """`key` is `pattern`, a `*` segment of the pattern standing for any one segment."""
    want, have = pattern.split("/"), key.split("/")
    return len(want) == len(have) and all(w in (ANY, h) for w, h in zip(want, have, strict=True))


def writer_pattern(template: str) -> str:
    """A key template as a pattern of the keys it can produce (each `{param}` any name)."""
    return absolute(_FIELD.sub(ANY, template))


# -- how a construct passes keys between its children (used by `crux validate`) -------------

Written = frozenset[str]  # keys (or `*` patterns) written for sure at some point of a run


@dataclass(frozen=True)
class Outcome:
    """The keys written for sure when a node returns SUCCESS, and when it returns FAILURE."""

    success: Written
    failure: Written

    def either(self) -> Written:
        """Written whichever way the node ended."""
        return self.success & self.failure


# Analyse child i entered with the keys given; its outcome (its read problems are recorded).
Visit = Callable[[int, Written], Outcome]
# A construct's rule: (its config, its number of children, visit, keys written on entry).
Flow = Callable[[Any, int, Visit, Written], Outcome]


def _all(sets: Sequence[Written], start: Written) -> Written:
    """What every one of `sets` holds (`start` when there are none)."""
    out = None
    for s in sets:
        out = s if out is None else out & s
    return start if out is None else out


def sequence(_cfg: Any, n: int, visit: Visit, written: Written) -> Outcome:
    """Children in order, each after the earlier ones succeeded; any may fail it."""
    failed = []
    for i in range(n):
        out = visit(i, written)
        failed.append(out.failure)
        written = out.success
    return Outcome(written, _all(failed, written))


def fallback(_cfg: Any, n: int, visit: Visit, written: Written) -> Outcome:
    """Children in order, each after the earlier ones failed; any may succeed it."""
    succeeded = []
    for i in range(n):
        out = visit(i, written)
        succeeded.append(out.success)
        written = out.failure
    return Outcome(_all(succeeded, written), written)


def concurrent(all_succeed: Callable[[Any, int], bool], all_finish: bool = False) -> Flow:
    """Children side by side, none relying on another's writes. On success: the writes of
    all if `all_succeed(cfg, n)` (every child must have succeeded), else what every child
    writes on success (one did), and with `all_finish` what each writes however it ends."""

    def flow(cfg: Any, n: int, visit: Visit, written: Written) -> Outcome:
        outs = [visit(i, written) for i in range(n)]
        if all_succeed(cfg, n):
            success = written.union(*(o.success for o in outs))
        else:
            success = _all([o.success for o in outs], written)
            if all_finish:
                success = success.union(*(o.either() for o in outs))
        return Outcome(success, _all([o.either() for o in outs], written))

    return flow


def branches(_cfg: Any, n: int, visit: Visit, written: Written) -> Outcome:
    """if_then_else / while_do_else: the second child after the first succeeded, the third
    (or FAILURE without one) after it failed."""
    cond = visit(0, written)
    then = visit(1, cond.success)
    other = visit(2, cond.failure) if n > 2 else Outcome(cond.failure, cond.failure)
    if n == 2:
        return Outcome(then.success, then.failure & cond.failure)
    return Outcome(then.success & other.success, then.failure & other.failure)


def alternatives(_cfg: Any, n: int, visit: Visit, written: Written) -> Outcome:
    """One of the children, chosen by a value (switch)."""
    outs = [visit(i, written) for i in range(n)]
    return Outcome(
        _all([o.success for o in outs], written), _all([o.failure for o in outs], written)
    )


def try_catch(_cfg: Any, n: int, visit: Visit, written: Written) -> Outcome:
    """All but the last child as a sequence; after a failure the last, then FAILURE."""
    tried = sequence(None, n - 1, visit, written)
    catch = visit(n - 1, tried.failure)
    return Outcome(tried.success, catch.either())


def passes(_cfg: Any, _n: int, visit: Visit, written: Written) -> Outcome:
    """One child whose status passes through (retry, repeat, delay, record, subtree)."""
    return visit(0, written)


def swaps(_cfg: Any, _n: int, visit: Visit, written: Written) -> Outcome:
    """One child whose SUCCESS and FAILURE are swapped (inverter)."""
    out = visit(0, written)
    return Outcome(out.failure, out.success)


def ends_either(_cfg: Any, _n: int, visit: Visit, written: Written) -> Outcome:
    """One child whose end does not decide the status (force_*, run_once, keep_running)."""
    done = visit(0, written).either()
    return Outcome(done, done)


def may_cut(_cfg: Any, _n: int, visit: Visit, written: Written) -> Outcome:
    """One child that may be stopped before it finishes: FAILURE without its writes."""
    return Outcome(visit(0, written).success, written)


def guarded(_cfg: Any, _n: int, visit: Visit, written: Written) -> Outcome:
    """The condition every tick before the child: the child runs after it succeeded."""
    cond = visit(0, written)
    child = visit(1, cond.success)
    return Outcome(child.success, child.failure & cond.failure)


def unless(skip_succeeds: Callable[[Any], bool]) -> Flow:
    """One child run only when a condition holds; otherwise SUCCESS or FAILURE at once."""

    def flow(cfg: Any, _n: int, visit: Visit, written: Written) -> Outcome:
        out = visit(0, written)
        if skip_succeeds(cfg):
            return Outcome(written, out.failure)
        return Outcome(out.success, written)

    return flow
