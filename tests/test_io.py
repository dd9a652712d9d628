"""File formats (MODEL.md §3): round trips and one-line errors."""

from __future__ import annotations

import json
import random

import pytest

from instances import (
    Instance,
    InstanceError,
    Result,
    Schedule,
    Status,
    read_instance,
    read_instances,
    read_schedule,
    write_instance,
    write_instances,
    write_schedule,
)
from instances.ascii import parse, render
from instances.io import (
    instance_from_json,
    instance_to_json,
    iter_instance_lines,
    schedule_from_dict,
    schedule_to_json,
)
from instances.verify import verify

try:  # run as the ``tests`` package or with tests/ on sys.path
    from tests.shapes import random_instance, special_instances
except ImportError:
    from shapes import random_instance, special_instances


def some_instances() -> list[Instance]:
    rng = random.Random(11)
    out = special_instances()
    out += [random_instance(rng.randint(1, 15), rng) for _ in range(25)]
    out.append(Instance(frozenset({(0, 0), (1, 0)}),
                        frozenset({(0, 0), (0, 1)}), (1, 0), "obst",
                        frozenset({(5, 5), (-1, 0)}),
                        {"generator": "hand", "seed": 3},
                        {"back": (1, 0), "front": (0, 0)}))
    return out


def one_line_error(fn, *args, match: str | None = None) -> str:
    with pytest.raises(InstanceError) as e:
        fn(*args)
    msg = str(e.value)
    assert msg and "\n" not in msg and "\r" not in msg, msg
    if match is not None:
        assert match in msg, msg
    return msg


# ------------------------------------------------------------ instances
def test_instance_json_round_trip():
    for inst in some_instances():
        text = instance_to_json(inst)
        assert "\n" not in text
        back = instance_from_json(text)
        assert back == inst
        assert back.to_dict() == inst.to_dict()
        assert hash(back) == hash(inst)


def test_instance_file_and_jsonl_round_trip(tmp_path):
    insts = some_instances()
    for k, inst in enumerate(insts[:5]):
        p = tmp_path / f"i{k}.json"
        write_instance(p, inst)
        assert read_instance(p) == inst
        assert read_instances(p) == [inst]
    p = tmp_path / "set.jsonl"
    write_instances(p, insts)
    assert read_instances(p) == insts
    assert len(p.read_text().splitlines()) == len(insts)
    one = tmp_path / "one.jsonl"
    write_instances(one, insts[:1])
    assert read_instance(one) == insts[0]
    one_line_error(read_instance, p, match="expected one instance")
    # Blank lines are skipped; no temporary files are left behind.
    text = "\n" + instance_to_json(insts[0]) + "\n\n"
    assert list(iter_instance_lines(text)) == [insts[0]]
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".tmp")]


def test_optional_fields_and_default_robot():
    inst = instance_from_json('{"start": [[0,0],[1,0]], '
                              '"target": [[0,3],[0,4]]}')
    assert inst.robot == (0, 0) and inst.name == "" and inst.meta == {}
    assert not inst.obstacles
    inst = instance_from_json('{"start": [[0,0],[1,0]], "target": [[0,0],'
                              '[0,1]], "robot": null, "name": null, '
                              '"meta": null, "obstacles": null}')
    assert inst.robot == (0, 0)


def test_n1_instances():
    same = instance_from_json('{"start": [[0,0]], "target": [[0,0]]}')
    assert same.n == 1 and same.feasible_trivially
    moved = instance_from_json('{"start": [[0,0]], "target": [[2,0]]}')
    assert moved.n == 1 and moved.robot == (0, 0)
    assert moved.feasible_trivially is False
    assert Instance(frozenset({(0, 0)}),
                    frozenset({(0, 1)})).feasible_trivially is False


BASE = {"start": [[0, 0], [1, 0]], "target": [[0, 3], [0, 4]],
        "robot": [0, 0]}


def variant(**kw) -> str:
    d = dict(BASE)
    for k, v in kw.items():
        if v is ...:
            d.pop(k)
        else:
            d[k] = v
    return json.dumps(d)


@pytest.mark.parametrize(("text", "match"), [
    ('{"start": [[0,0]', "malformed JSON"),
    ("", "malformed JSON"),
    ("[1, 2]", "JSON object"),
    ("5", "JSON object"),
    (variant(start=[[0, 0], [0, 0], [1, 0]]), "duplicate"),
    (variant(target=[[0, 3], [0, 4], [0, 3]]), "duplicate"),
    (variant(start=[[0.0, 0], [1, 0]]), "integers"),
    (variant(start=[[0, 0], [1.5, 0]]), "integers"),
    (variant(start=[[True, 0], [1, 0]]), "integers"),
    (variant(target=[[0, 3], [0, False]]), "integers"),
    (variant(start=[["0", 0], [1, 0]]), "integers"),
    (variant(start=[[0, 0], [1]]), "pair"),
    (variant(start=[[0, 0], [1, 0, 0]]), "pair"),
    (variant(start=[[0, 0], None]), "pair"),
    (variant(start=[[0, 0], [[1], 0]]), "integers"),
    (variant(start="00"), "list"),
    (variant(start={"a": 1}), "list"),
    (variant(start=[[0, 0], [2 ** 40, 0]]), "range"),
    (variant(start=[[0, 0], [2, 0]]), "start is not connected"),
    (variant(target=[[0, 3], [1, 4]]), "target is not connected"),
    (variant(target=[[0, 3], [0, 4], [0, 5]]), "2 tiles but target has 3"),
    (variant(start=[], target=[]), "empty"),
    (variant(robot=[5, 5]), "not on a start tile"),
    (variant(robot=[0.0, 0]), "integers"),
    (variant(robot="00"), "pair"),
    (variant(obstacles=[[1, 0]]), "start cell [1, 0] is an obstacle"),
    (variant(obstacles=[[0, 4]]), "target cell [0, 4] is an obstacle"),
    (variant(obstacles=[[7, 7], [7, 7]]), "duplicate"),
    (variant(colour="red"), "unknown instance field"),
    (variant(Start=[[0, 0]]), "unknown instance field"),
    (variant(start=...), "no 'start'"),
    (variant(target=...), "no 'target'"),
    (variant(name=7), "name"),
    (variant(name=0), "name"),
    (variant(meta=[]), "meta"),
    (variant(meta="x"), "meta"),
    (variant(bille={"back": [0, 0]}), "bille"),
    (variant(bille={"back": [0, 0], "front": [0, 1]}), "bille"),
    (variant(bille={"back": [0, 0], "front": [0, 0]}), "bille"),
])
def test_bad_instances_give_one_line_errors(text, match):
    one_line_error(instance_from_json, text, match=match)


def test_file_errors(tmp_path):
    one_line_error(read_instance, tmp_path / "nope.json",
                   match="no such file")
    bad = tmp_path / "bad.json"
    bad.write_bytes(b'{"start": "\xff\xfe"}')
    one_line_error(read_instance, bad, match="cannot read")
    lines = tmp_path / "set.jsonl"
    lines.write_text(variant() + "\n" + variant(robot=[9, 9]) + "\n")
    msg = one_line_error(read_instances, lines, match="set.jsonl:2")
    assert "not on a start tile" in msg
    empty = tmp_path / "empty.jsonl"
    empty.write_text("\n\n")
    one_line_error(read_instances, empty, match="no instances")
    multi = tmp_path / "multi.json"
    multi.write_text('{"start": [[0,0]],\n "target": [[0,0]],\n "x": 1}')
    one_line_error(read_instance, multi, match="unknown instance field")
    broken = tmp_path / "broken.json"
    broken.write_text('{"start": [[0,0]],\n "target": ')
    one_line_error(read_instance, broken, match="line 2")


# ------------------------------------------------------------ schedules
def _result(inst: Instance, ops, status=Status.FEASIBLE) -> Result:
    sched = Schedule(inst.robot, tuple(ops)) if ops is not None else None
    res = Result("ch2c", inst.name, status, sched, lower_bound=2.0,
                 runtime_s=0.0123456789, params={"seed": 3, "k": (1, 2)},
                 meta={"note": "x", "cells": {(0, 0)}})
    if sched is not None:
        v = verify(inst, sched)
        res.counters, res.cost = v.counters, v.cost
    return res


def test_schedule_round_trip(tmp_path):
    inst = Instance(frozenset({(0, 0), (1, 0)}),
                    frozenset({(0, 1), (0, 0)}), (0, 0), "boxy-0007")
    ops = [("pickup", 1, 0), ("dropoff", 0, 1), ("move", 0, 1)]
    res = _result(inst, ops)
    p = tmp_path / "s.json"
    write_schedule(p, res, inst)
    sched, rest = read_schedule(p)
    assert sched == res.schedule and sched.robot == (0, 0)
    assert verify(inst, sched).ok
    assert rest["status"] == "feasible" and rest["algorithm"] == "ch2c"
    assert rest["instance"] == "boxy-0007" and rest["lower_bound"] == 2.0
    assert rest["cost"] == {"move_empty": 1, "move_loaded": 0, "pickup": 1,
                            "dropoff": 1, "makespan": 3}
    assert rest["params"] == {"seed": 3, "k": [1, 2]}
    d = json.loads(p.read_text())
    assert d["operations"] == [list(o) for o in ops]
    assert d["robot"] == [0, 0]


def test_failed_result_round_trip(tmp_path):
    inst = Instance(frozenset({(0, 0), (1, 0)}),
                    frozenset({(0, 1), (0, 0)}), (1, 0), "x")
    res = _result(inst, None, Status.FAILED)
    res.meta["reason"] = "gave up"
    text = schedule_to_json(res, inst)
    sched, rest = schedule_from_dict(json.loads(text))
    assert sched == Schedule((1, 0), ())
    assert rest["status"] == "failed" and rest["cost"] is None
    assert rest["meta"]["reason"] == "gave up"


@pytest.mark.parametrize(("d", "match"), [
    ([], "JSON object"),
    ({"robot": [0, 0]}, "no 'operations'"),
    ({"robot": [0, 0], "operations": {}}, "must be a list"),
    ({"operations": []}, "no 'robot'"),
    ({"robot": [0], "operations": []}, "pair"),
    ({"robot": [0, 0], "operations": [["jump", 1, 0]]}, "unknown kind"),
    ({"robot": [0, 0], "operations": [["Move", 1, 0]]}, "unknown kind"),
    ({"robot": [0, 0], "operations": [[None, 1, 0]]}, "unknown kind"),
    ({"robot": [0, 0], "operations": [[["move"], 1, 0]]}, "unknown kind"),
    ({"robot": [0, 0], "operations": [["move", 1, 0], ["move", 1]]},
     "operation 1"),
    ({"robot": [0, 0], "operations": ["move"]}, "operation 0"),
    ({"robot": [0, 0], "operations": [["move", 1.0, 0]]}, "integers"),
    ({"robot": [0, 0], "operations": [["move", True, 0]]}, "integers"),
    ({"robot": [0, 0], "operations": [["move", "1", 0]]}, "integers"),
    ({"robot": [0, 0], "operations": [["move", 1, 2 ** 31]]}, "range"),
])
def test_bad_schedules_give_one_line_errors(d, match):
    one_line_error(schedule_from_dict, d, match=match)


def test_bad_schedule_files(tmp_path):
    p = tmp_path / "s.json"
    p.write_text('{"robot": [0, 0], "operations": [["move", 1, 0]')
    one_line_error(read_schedule, p, match="malformed JSON")
    p.write_text('{"robot": [0, 0],\n"operations": [["dance", 1, 0]]}')
    one_line_error(read_schedule, p, match="unknown kind")


# ------------------------------------------------------------ ASCII
def _translate(inst: Instance) -> Instance:
    cells = inst.start | inst.target | inst.obstacles
    x0 = min(x for x, _ in cells)
    y0 = min(y for _, y in cells)

    def sh(c):
        return (c[0] - x0, c[1] - y0)

    return Instance(frozenset(map(sh, inst.start)),
                    frozenset(map(sh, inst.target)), sh(inst.robot),
                    inst.name, frozenset(map(sh, inst.obstacles)))


def test_ascii_round_trip():
    for inst in some_instances():
        text = render(inst)
        back = parse(text, inst.name)
        assert back == _translate(inst), text
        assert render(back) == text


def test_ascii_robot_on_both_and_on_start_only():
    # R on a start-and-target cell: |S| = |T| makes R count as B.
    i = parse("TT\nRS\n")
    assert i.start == {(0, 0), (1, 0)}
    assert i.target == {(0, 1), (1, 1)} and i.robot == (0, 0)
    j = parse(".T\nRB\n")
    assert j.start == {(0, 0), (1, 0)} and j.target == {(1, 1), (1, 0)}
    both = parse("RB\n")
    assert both.start == both.target == {(0, 0), (1, 0)}
    assert both.robot == (0, 0)


def test_ascii_hand_map_and_default_robot():
    i = parse("""
        ..TT
        #...
        SS..
        """.replace(" ", ""))
    assert i.start == {(0, 0), (1, 0)} and i.target == {(2, 2), (3, 2)}
    assert i.obstacles == {(0, 1)}
    assert i.robot == (1, 0)  # nearest to the target
    assert render(i) == "..TT\n#...\nSR.."


@pytest.mark.parametrize(("text", "match"), [
    ("", "empty"),
    ("\n\n", "empty"),
    ("RR\nTT", "more than one robot"),
    ("SX\nTT", "unknown map character"),
    ("S T\nTT", "unknown map character"),
    ("S.S\nTT.", "start is not connected"),
    ("S.\nTT", "start has 1 tiles but target has 2"),
    ("RS\n..", "start has 2 tiles but target has 0"),
])
def test_ascii_errors(text, match):
    one_line_error(parse, text, match=match)
