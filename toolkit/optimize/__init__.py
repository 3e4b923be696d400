"""Tuning connection parameters to a weighted RMS objective (paper section 3.2), one concern a module:

- ``settings``: :class:`SearchSettings`, the one validated settings object, and the defaults;
- ``space``: the parameter box (``toolkit.ranges.ParameterRange``, shared with the model file);
- ``objective``: J = sum_d w_d rms(d), :class:`Problem` and batch evaluation;
- ``proposals``: Latin-hypercube, random and Gaussian-process proposals;
- ``search``: the loop and :func:`optimize`, :func:`random_search`, :func:`grid_search`;
- ``result``, ``storage``: the run and its HDF5 record; ``maps``: Figures 10 and 12;
- ``diagnostics``: optimum on a bound, and the objective's sensitivity at the best point.

The names below load on first use (PEP 562), so the CLI can read the settings without numpy.
"""

from importlib import import_module

_EXPORTS = {
    "SearchSettings": "settings", "DEFAULTS": "settings",
    "OptimizeError": "errors", "OptimizeWarning": "errors",
    "parse_param_spec": "space", "space_from_model": "space", "check_space": "space",
    "ObjectiveSpec": "objective", "Evaluation": "objective", "Problem": "objective", "evaluate": "objective",
    "evaluate_batch": "objective",
    "optimize": "search", "random_search": "search", "grid_search": "search",
    "OptimizationResult": "result",
    "save_optimization": "storage", "load_optimization": "storage", "list_optimizations": "storage",
    "ObjectiveMap": "maps", "objective_maps": "maps", "before_after": "maps", "settings_of": "maps",
    "BoundDiagnostics": "diagnostics", "bound_diagnostics": "diagnostics",
}  # fmt: skip

__all__ = sorted([*_EXPORTS, "ParameterRange"])


def __getattr__(name: str):
    if name == "ParameterRange":
        from toolkit.ranges import ParameterRange

        return ParameterRange
    if name not in _EXPORTS:
        raise AttributeError(f"module 'toolkit.optimize' has no attribute {name!r}")
    value = getattr(import_module(f"toolkit.optimize.{_EXPORTS[name]}"), name)
    globals()[name] = value
    return value
