"""Meta-optimisers: ask / tell over GAConfig (fixed, rules, cascade, random, llm)."""

from metatune.meta._base import BudgetStatus, Context, MetaOptimizer

__all__ = ["BudgetStatus", "Context", "MetaOptimizer"]
