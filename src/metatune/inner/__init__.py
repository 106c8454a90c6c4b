"""Inner optimisers: (case, GAConfig, seed, deadline) -> InnerResult."""

from metatune.inner._base import GenerationCallback, InnerOptimizer
from metatune.inner.ga import GeneticAlgorithm

__all__ = ["GenerationCallback", "GeneticAlgorithm", "InnerOptimizer"]
