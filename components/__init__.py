"""Pure physics: the five co-simulation components, their models (:mod:`components.models`),
the one contract they share (:mod:`components.contract`) and the component registry.
"""
