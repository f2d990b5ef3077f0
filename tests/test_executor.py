"""The executor interface and the resumable task record."""

import json

import pytest

from musclesim.executor import TaskRecord, get_executor


def square(x):
    return {"x": x, "y": x * x}


@pytest.mark.parametrize("workers", [1, 2])
def test_map_returns_every_result_once(workers):
    tasks = {f"t{i}": i for i in range(9)}
    with get_executor(workers=workers) as ex:
        out = dict(ex.map(square, tasks))
    assert out == {f"t{i}": {"x": i, "y": i * i} for i in range(9)}


def test_bad_executor_and_workers():
    with pytest.raises(ValueError, match="unknown executor 'slurm'; available: local"):
        get_executor("slurm")
    with pytest.raises(ValueError, match="--workers 0"):
        get_executor(workers=0)


def test_record_resumes_and_ignores_a_torn_line(tmp_path):
    path = tmp_path / "tasks.jsonl"
    with TaskRecord(path) as rec:
        rec.add("a", 1.5)
        rec.add("b", None)
        rec.add("a", 99)  # already recorded: kept as first written
    with path.open("a") as fh:
        fh.write('{"key": "c", "resu')  # killed mid-write
    rec = TaskRecord(path)
    assert rec.done == {"a": 1.5, "b": None}
    assert "c" not in rec and len(rec) == 2
    rec.add("c", [1, 2])
    rec.close()
    lines = [json.loads(l) for l in path.read_text().splitlines() if l.startswith('{"key":"')]
    assert [l["key"] for l in lines] == ["a", "b", "c"]
    assert TaskRecord(path).done["c"] == [1, 2]
