"""rliable-style aggregate metrics and stratified bootstrap intervals (pipeline/stats.py)."""

import numpy as np
import pytest
from scipy import stats as sps

from pipeline.stats import aggregate, iqm, mean, median, optimality_gap, stratified_bootstrap_ci


@pytest.mark.parametrize("n", [1, 3, 4, 5, 8, 13, 40])
def test_iqm_is_scipys_25_percent_trimmed_mean_of_all_runs_pooled(n):
    rng = np.random.default_rng(n)
    a, b = rng.uniform(0, 1, n), rng.uniform(0, 1, n + 2)
    assert iqm([a]) == pytest.approx(sps.trim_mean(a, 0.25))
    assert iqm([a, b]) == pytest.approx(sps.trim_mean(np.concatenate([a, b]), 0.25))


def test_metrics_golden_values():
    x = np.array([0.0, 0.2, 0.4, 0.6, 1.0])
    assert iqm([x]) == pytest.approx(0.4)  # int(5/4) = 1 cut each end: mean(0.2, 0.4, 0.6)
    assert iqm([np.array([0.0, 0.1, 0.5, 0.7, 0.9, 1.0, 1.0, 1.0])]) == pytest.approx(0.775)  # middle 4
    # mean and median are across tasks of each task's mean (rliable), not pooled over runs
    tasks = [np.array([0.0, 1.0]), np.array([0.5, 0.5, 0.5, 0.5]), np.array([0.9])]
    assert mean(tasks) == pytest.approx((0.5 + 0.5 + 0.9) / 3)
    assert median(tasks) == pytest.approx(0.5)
    assert median([x]) == pytest.approx(x.mean())  # one task: its mean
    assert optimality_gap([x]) == pytest.approx((1.0 + 0.8 + 0.6 + 0.4 + 0.0) / 5)
    assert optimality_gap([np.array([1.2, 0.5])]) == pytest.approx(0.25)  # above the target counts as reaching it
    batched = iqm([np.array([[0.0, 0.2, 0.4, 0.6, 1.0], [1, 1, 1, 1, 1]])])
    assert batched.shape == (2,) and batched[1] == 1.0


def test_interval_contains_the_estimate_and_narrows_with_more_runs():
    rng = np.random.default_rng(0)
    widths = []
    for n in (5, 20, 80):
        est, lo, hi = stratified_bootstrap_ci([rng.uniform(0.4, 0.9, n)], iqm, reps=2000, seed=1)
        assert lo <= est <= hi
        widths.append(hi - lo)
    assert widths[0] > widths[1] > widths[2]


def test_stratified_resampling_keeps_each_task_whole():
    # task A always scores 0, task B always 1: every stratified resample holds 3 zeros and 2 ones, so the
    # pooled mean is exactly 0.4 every time (an unstratified bootstrap over the 5 pooled scores would vary)
    pooled_mean = lambda tasks: np.concatenate(tasks, axis=-1).mean(axis=-1)  # noqa: E731
    est, lo, hi = stratified_bootstrap_ci([np.zeros(3), np.ones(2)], pooled_mean, reps=500)
    assert est == lo == hi == pytest.approx(0.4)


def test_same_seed_same_interval_and_bad_input_is_named():
    x = [np.array([0.1, 0.5, 0.7]), np.array([0.9, 0.2])]
    assert aggregate(x, reps=300, seed=3) == aggregate(x, reps=300, seed=3)
    assert set(aggregate(x, reps=10)) == {"iqm", "mean", "median", "optimality_gap"}
    with pytest.raises(ValueError, match="scores_by_task"):
        stratified_bootstrap_ci([np.array([])], iqm)
    with pytest.raises(ValueError, match="confidence"):
        stratified_bootstrap_ci(x, iqm, confidence=1.5)
    with pytest.raises(ValueError, match="reps"):
        stratified_bootstrap_ci(x, iqm, reps=0)
