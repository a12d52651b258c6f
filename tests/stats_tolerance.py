"""Shared statistical tolerances: every bound is z * standard error at a stated false-alarm rate."""

from scipy import stats

#: two-sided false-alarm rate of one statistical assertion
FALSE_ALARM = 1e-5
#: the matching normal quantile
Z = float(stats.norm.isf(FALSE_ALARM / 2))
