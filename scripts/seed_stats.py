"""Mean and two-sided 95 % Student-t half-interval of a few values (training seeds, episodes), in plain
Python: shared by scripts/plot_results.py and scripts/frontier_table.py."""
import math

T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042]


def mean_ci(x):
    """(mean, t * s / sqrt(n)); (nan, 0) for no values, (mean, 0) for one."""
    x = [float(v) for v in x]
    n = len(x)
    if n == 0:
        return float("nan"), 0.0
    m = sum(x) / n
    if n < 2:
        return m, 0.0
    sd = math.sqrt(sum((v - m) ** 2 for v in x) / (n - 1))
    t = T975[n - 2] if n - 1 <= 30 else 1.96
    return m, t * sd / math.sqrt(n)
