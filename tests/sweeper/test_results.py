"""`sweeper results`: --where filters and --by-config means ± SEM over seeds, on a real SQLite
study written by the store with hand-made finished trials (no training)."""

import csv
import io
import json
import math
import statistics

import pytest

from sweeper import results
from sweeper.errors import SweeperError
from sweeper.study.store import load_study, open_storage
from tests.conftest import invoke_cli
from tests.helpers.made_study import made_study

SPEC = {
    "study": "made",
    "task": "pointing",
    "seeds": 3,
    "reward": {"bonus_weight": [0, 8], "effort_model": ["zero", "dc"], "effort_weight": 1},
}
FAILS = (0.0, "dc", 2)  # (bonus, effort model, seed) of the one failed training


def success(bonus: float, seed: int) -> float:
    return 0.2 + 0.05 * bonus + 0.1 * seed


def outcome(reward, seed):
    if (reward["bonus_weight"], reward["effort_model"], seed) == FAILS:
        return {"state": "fail"}
    s = success(reward["bonus_weight"], seed)
    metrics = {"success_rate": s, "completion_time": 3.0 - s}
    if seed == 0:
        metrics["only_seed_0"] = 1.0  # not every seed has it: no mean over seeds
    return {"metrics": metrics, "diagnostics": {"tremor": 100.0 * seed}}


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    url = made_study(tmp_path_factory.mktemp("results"), SPEC, outcome)
    return {"url": url, "study": load_study("made", open_storage(url))[0]}


def key(record):
    return (record["params"]["bonus_weight"], record["params"]["effort_model"], record["seed"])


WHERE = {
    "effort_model == 'dc' and success_rate > 0.5": lambda b, m, s: m == "dc" and b == 8,
    "bonus_weight in [0, 0.5] or seed == 2": lambda b, m, s: b == 0 or s == 2,
    "tremor >= 100 and completion_time - 2 * success_rate < 1": lambda b, m, s: b == 8 and s >= 1,
    "seed != 1 and -success_rate < -0.65": lambda b, m, s: b == 8 and s == 2,
    "not (state == 'COMPLETE')": lambda b, m, s: (b, m, s) == FAILS,
}


@pytest.mark.parametrize("expr", WHERE)
def test_where_filters_on_params_metrics_diagnostics_seed_and_state(store, expr):
    everything = {key(r) for r in results.trials(store["study"])}
    assert len(everything) == 12
    expected = {k for k in everything if WHERE[expr](*k)}
    assert expected and {key(r) for r in results.trials(store["study"], expr)} == expected


def test_a_metric_that_a_failed_trial_lacks_does_not_match_it(store):
    passed = results.trials(store["study"], "success_rate > 0")
    assert len(passed) == 11 and all(r["state"] == "COMPLETE" for r in passed)


@pytest.mark.parametrize(
    "expr, message",
    [
        ("__import__('os').system('true')", "Call is not allowed"),
        ("seed.__class__", "Attribute is not allowed"),
        ("success_rate[0]", "Subscript is not allowed"),
        ("[s for s in (1, 2)]", "ListComp is not allowed"),
        ("(seed := 1)", "NamedExpr is not allowed"),
        ("lambda: 1", "Lambda is not allowed"),
        ("seed ==", "not an expression"),
        ("sucess_rate > 0.5", "name 'sucess_rate' is not defined; names: bonus_weight, "),
    ],
)
def test_refused_expressions_name_what_is_refused(store, expr, message):
    with pytest.raises(SweeperError) as refused:
        results.trials(store["study"], expr)
    assert str(refused.value).startswith(f"--where {expr!r}: ") and message in str(refused.value)
    if "names:" in message:
        assert "success_rate" in str(refused.value) and "tremor" in str(refused.value)


def expected_configs():
    """Per (bonus, effort model): mean and SEM of the completed seeds' success rates."""
    out = {}
    for bonus in (0.0, 8.0):
        for model in ("zero", "dc"):
            values = [success(bonus, s) for s in range(3) if (bonus, model, s) != FAILS]
            sem = statistics.stdev(values) / math.sqrt(len(values))
            out[(bonus, model)] = (len(values), statistics.mean(values), sem)
    return out


def test_by_config_is_mean_and_sem_over_the_completed_seeds(store):
    configs = results.by_config(results.trials(store["study"]))
    expected = expected_configs()
    assert len(configs) == len(expected) == 4
    for c in configs:
        n, mean, sem = expected[(c["params"]["bonus_weight"], c["params"]["effort_model"])]
        m = c["metrics"]["success_rate"]
        assert c["n_seeds"] == n
        assert m["mean"] == pytest.approx(mean) and m["sem"] == pytest.approx(sem)
        assert "only_seed_0" not in c["metrics"]
    assert results.mean_sem([0.4]) == {"mean": 0.4, "sem": None}  # undefined for one seed


def test_csv_by_config_has_numeric_mean_and_sem_columns(store):
    args = ("results", "made", "--storage", store["url"], "--by-config")
    rows = list(
        csv.DictReader(io.StringIO(invoke_cli(*args, "--format", "csv", check=True).stdout))
    )
    assert len(rows) == 4
    assert {"success_rate_mean", "success_rate_sem", "completion_time_mean"} <= set(rows[0])
    expected = expected_configs()
    for r in rows:
        n, mean, sem = expected[(float(r["bonus_weight"]), r["effort_model"])]
        assert int(r["n_seeds"]) == n
        assert float(r["success_rate_mean"]) == pytest.approx(mean)
        assert float(r["success_rate_sem"]) == pytest.approx(sem)
        assert float(r["completion_time_mean"]) == pytest.approx(3.0 - mean)
    table = invoke_cli(*args, check=True).stdout  # the table: one "mean ± sem" per cell
    assert "0.700 ± 0.058" in table
    grouped = json.loads(invoke_cli(*args, "--format", "json", "--where", "seed < 2").stdout)
    assert [c["n_seeds"] for c in grouped["configs"]] == [2, 2, 2, 2]


def test_one_seed_has_no_standard_error_in_any_format(store):
    args = ("results", "made", "--storage", store["url"], "--by-config", "--where", "seed < 1")
    grouped = json.loads(invoke_cli(*args, "--format", "json", check=True).stdout)
    assert {c["n_seeds"] for c in grouped["configs"]} == {1}
    assert {c["metrics"]["success_rate"]["sem"] for c in grouped["configs"]} == {None}
    rows = list(
        csv.DictReader(io.StringIO(invoke_cli(*args, "--format", "csv", check=True).stdout))
    )
    assert rows and {r["success_rate_sem"] for r in rows} == {""}
    table = invoke_cli(*args, check=True).stdout
    assert "± —" in table and "± 0.000" not in table
