"""The checker's rules, one module per family; importing this package registers them all."""

from shotlang.rules import (  # noqa: F401 - imported to register the rules
    camera,
    classes,
    composition,
    depth_of_field,
    references,
    safety,
    schema,
    syntax,
    units,
    weights,
)
from shotlang.rules.registry import BASE_SCRIPT, Rule, all_rules, get_rule, splice

__all__ = ['BASE_SCRIPT', 'Rule', 'all_rules', 'get_rule', 'splice']
